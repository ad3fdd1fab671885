"""Where a step's time goes inside the compiled loop itself, on one thread and on two: B1 and B2
from the bench bed, 2,000 steps after 200, three rounds, each round one thread then two.

The step loop is timed from within: a copy of this checkout's ``crushsim`` in a temporary
folder gets clock readings (``kernels.clock``) between the phases of ``step.advance``, summed
into eight extra ``iparams`` slots, and runs in a fresh process on its own compile cache (the
first run compiles it, a minute or two). Phases, us a step: neighbour lists (the rebuild test,
the rebuilds and the blocks' split), the contact pass (its region and the halos' sums; from
session 15 on, the blocks' wall contacts too; from session 16 on, on two threads, the update
pass too, in the same region, but at a call's last step), the wall contacts (serial; from
session 15 on, their sums in list order only), the walls' work and servo, the update pass (from
session 15 on, with the wall forces on the blocks' disks; from session 16 on, with the halos,
and on two threads its sums only but at a call's last step), the walls' motion:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/loop_phases.py
"""
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
PHASES = ("lists", "contacts", "walls", "work+servo", "update", "walls' motion")

# (text in kernels/step.py, what it becomes): a clock reading at each phase's end
PATCHES = (
    ("    for step in range(n_steps):\n        if trial > 0",
     "    clk = iparams[L.CLOCK]\n    for step in range(n_steps):\n        t0 = monotonic_ns(clk)\n"
     "        if trial > 0"),
    ("        if last:\n            sample[:] = 0.0\n",
     "        if last:\n            sample[:] = 0.0\n        t1 = monotonic_ns(clk)\n"
     "        iparams[L.PROF0 + 0] += t1 - t0\n"),
    ("        if bad >= 0:\n            return step, L.UNSTABLE_OVERLAP, bad\n        kbody[:] = 0.0",
     "        t2 = monotonic_ns(clk)\n        iparams[L.PROF0 + 1] += t2 - t1\n"
     "        if bad >= 0:\n            return step, L.UNSTABLE_OVERLAP, bad\n        kbody[:] = 0.0"),
    ("        if bad >= 0:\n            return step, L.UNSTABLE_OVERLAP, bad\n        # boundary work",
     "        t3 = monotonic_ns(clk)\n        iparams[L.PROF0 + 2] += t3 - t2\n"
     "        if bad >= 0:\n            return step, L.UNSTABLE_OVERLAP, bad\n        # boundary work"),
    ("        if one_region:  # the disks moved in the region",
     "        t4 = monotonic_ns(clk)\n        iparams[L.PROF0 + 3] += t4 - t3\n"
     "        if one_region:  # the disks moved in the region"),
    ("        move_walls(n_walls, w.seg, w.body, w.vel, w.disp, dt)\n",
     "        t5 = monotonic_ns(clk)\n        iparams[L.PROF0 + 4] += t5 - t4\n"
     "        move_walls(n_walls, w.seg, w.body, w.vel, w.disp, dt)\n"
     "        iparams[L.PROF0 + 5] += monotonic_ns(clk) - t5\n"),
)

MEASURE = """
import sys
from pathlib import Path
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.threads import ThreadChoice
bed = Path(sys.argv[1])
phases = sys.argv[2].split(",")
for r in range(3):
    for case, make in (("B1", lambda th: bench.from_state(bed, th)),
                       ("B2", lambda th: bench.b2_simulation(bed, th))):
        for th in (1, 2):
            sim = make(th)
            sim.threads = ThreadChoice(th, adaptive=False)
            sim.run(200)
            sim.iparams[L.PROF0:] = 0
            k0 = sim.kernel_seconds
            sim.run(2000)
            per = sim.iparams[L.PROF0:L.PROF0 + 6] / 2000 / 1e3
            total = (sim.kernel_seconds - k0) / 2000 * 1e6
            print(r, case, th, f"thread(s): {total:.0f} us a step;",
                  ", ".join(f"{n} {v:.1f}" for n, v in zip(phases, per)), flush=True)
"""


def instrumented_copy(folder: Path) -> Path:
    shutil.copytree(ROOT / "crushsim", folder / "crushsim",
                    ignore=shutil.ignore_patterns("__pycache__"))
    layout = folder / "crushsim" / "kernels" / "layout.py"
    text = layout.read_text()
    n = int(text.split("N_IPARAMS = ")[1].split()[0])
    layout.write_text(text.replace(f"N_IPARAMS = {n}", f"PROF0 = {n}\nN_IPARAMS = {n + 8}"))
    step = folder / "crushsim" / "kernels" / "step.py"
    text = step.read_text()
    for old, new in PATCHES:
        assert text.count(old) == 1, f"the step loop changed: {old!r}"
        text = text.replace(old, new)
    step.write_text(text)
    return folder


def main():
    bed = os.environ["BED"]
    with tempfile.TemporaryDirectory(prefix="crushsim-phases-") as tmp:
        folder = instrumented_copy(Path(tmp))
        env = {**os.environ, "PYTHONPATH": str(folder), "NUMBA_CACHE_DIR": str(folder / "cache")}
        subprocess.run([sys.executable, "-c", MEASURE, bed, ",".join(PHASES)], env=env, check=True,
                       cwd=folder)  # the copy, not a checkout in the working folder


if __name__ == "__main__":
    main()
