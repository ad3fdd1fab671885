"""The bench cases in LAMMPS (Debian's package), for a side-by-side throughput comparison.

Mapping of the model, written out because the two codes define it differently:

- 2D disks of unit thickness: ``dimension 2``, ``atom_style sphere``, ``fix enforce2d``,
  ``fix nve/sphere disc`` (I = m r^2 / 2, not the sphere's 0.4 m r^2), masses set after
  ``read_data`` with ``set ... density/disc 2500`` (m = rho pi r^2, rho in kg/m^3 x 1 m).
- Contact stiffness: LAMMPS takes the pair's stiffness; crushsim puts the two bodies' springs in
  series. Disks of kn = ks = 1e8 N/m give Kn = Kt = 5e7 N/m for a disk pair, and with walls of
  1e9 N/m, 9.0909e7 N/m for a disk-wall contact (``fix wall/gran hooke/history``).
- Friction xmu = 0.7; no viscous damping (gamma_n = gamma_t = 0). crushsim's local damping has
  no LAMMPS counterpart: crushsim runs with it (alpha = 0.7), which only adds to its own cost.
- Same timestep, same skin (``neighbor SKIN bin``, or ``multi`` with one collection per size
  class for the crushed bed), lists checked every step as crushsim does
  (``neigh_modify delay 0 every 1 check yes``).
- MPI ranks split the box along x (``processors * 1 1``): the bed fills the bottom of a tall box.
- Time: the log's "Loop time" (set-up and the first neighbour build excluded), so
  particle-steps/s = N x steps / loop time.
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

DECK = """units si
dimension 2
processors * 1 1
atom_style sphere
boundary f f p
comm_modify vel yes
read_data {data}
set group all density/disc {density}
pair_style gran/hooke/history {kn_pair} {kt_pair} 0.0 0.0 {mu} 0
pair_coeff * *
neighbor {skin} {style}
neigh_modify delay 0 every 1 check yes {collections}
fix 1 all nve/sphere disc
fix 2 all enforce2d
fix 3 all gravity {g} vector 0 -1 0
fix 4 all wall/gran hooke/history {kn_wall} {kn_wall} 0.0 0.0 {mu} 0 yplane 0.0 NULL
fix 5 all wall/gran hooke/history {kn_wall} {kn_wall} 0.0 0.0 {mu} 0 xplane 0.0 {width}
timestep {dt}
thermo {steps}
run {steps}
"""

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def available() -> bool:
    return shutil.which("lmp") is not None and shutil.which("mpirun") is not None


def write_data(path: Path, x, y, r, vx, vy, spin, width: float, density: float) -> None:
    """A LAMMPS data file of the disks (atom_style sphere) with their velocities."""
    n = len(r)
    top = float((y + r).max()) * 2.0 + 0.05
    lines = ["crushsim bench bed", "", f"{n} atoms", "1 atom types", "",
             f"0.0 {width} xlo xhi", f"{-0.01} {top} ylo yhi", "-0.005 0.005 zlo zhi", "",
             "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {2 * float(r[i])!r} {density} {float(x[i])!r} {float(y[i])!r} 0.0"
              for i in range(n)]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {float(vx[i])!r} {float(vy[i])!r} 0.0 0.0 0.0 {float(spin[i])!r}"
              for i in range(n)]
    Path(path).write_text("\n".join(lines) + "\n")


def deck(data: Path, *, steps: int, dt: float, skin: float, width: float, radii: np.ndarray,
         kn: float = 1e8, kn_wall: float = 1e9, mu: float = 0.7, g: float = 9.8,
         density: float = 2500.0) -> str:
    """The input deck; the ``multi`` neighbour style with one collection per size class when
    the radii span more than a factor of 3."""
    kn_pair = kn * kn / (kn + kn)
    kn_disk_wall = kn * kn_wall / (kn + kn_wall)
    style, collections = "bin", ""
    if radii.max() > 3.0 * radii.min():
        cuts = sorted({2.0 * radii.max() * 1.01, 2.0 * radii.max() / 3.0, 2.0 * radii.max() / 9.0})
        style = "multi"
        collections = "collection/interval {} {}".format(len(cuts), " ".join(f"{c:.6g}" for c in cuts))
    return DECK.format(data=data.name, density=density, kn_pair=kn_pair, kt_pair=kn_pair, mu=mu,
                       skin=skin, style=style, collections=collections, g=g,
                       kn_wall=kn_disk_wall, width=width, dt=dt, steps=steps)


def run(workdir: Path, deck_text: str, ranks: int, timeout: float = 1800.0) -> dict:
    """Run the deck on ``ranks`` MPI ranks; returns loop seconds, steps, atoms, and
    particle-steps per second."""
    workdir = Path(workdir)
    (workdir / "in.bench").write_text(deck_text)
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "lmp", "-in",
           "in.bench", "-log", f"log.{ranks}", "-screen", "none"]
    subprocess.run(cmd, cwd=workdir, check=True, timeout=timeout, capture_output=True)
    log = (workdir / f"log.{ranks}").read_text()
    m = LOOP.search(log)
    if m is None:
        raise RuntimeError(f"no 'Loop time' in {workdir / f'log.{ranks}'}")
    seconds, procs, steps, atoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
    return {"loop_seconds": seconds, "ranks": procs, "steps": steps, "atoms": atoms,
            "particle_steps_per_second": atoms * steps / seconds}
