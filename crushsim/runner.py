"""Run one scenario from start to finish: output file, protocol, timing, plots.

The HDF5 file is flushed at every history sample; whatever stops the run (its end, the step
limit, an instability, Ctrl-C) the file is closed with ``/run`` attrs saying how it ended.
"""

import time
from dataclasses import dataclass
from pathlib import Path

from crushsim.engine import Simulation, StepLimit, UnstableRun
from crushsim.output.hdf5 import RunWriter
from crushsim.output.plots import plot_run
from crushsim.output.xdmf import write_xdmf
from crushsim.protocols import PROTOCOLS
from crushsim.scenario import Scenario, dump


@dataclass(frozen=True)
class RunSummary:
    path: Path
    status: str
    steps: int
    n_disks: int
    wall_seconds: float
    kernel_seconds: float
    energy_error: float
    figures: tuple[Path, ...]

    @property
    def particle_steps_per_second(self) -> float:
        return self.n_disks * self.steps / self.kernel_seconds if self.kernel_seconds > 0 else 0.0


def run_scenario(sc: Scenario, path: Path, overwrite: bool = False, plots: bool = True,
                 max_steps: int | None = None) -> RunSummary:
    """Run ``sc`` writing ``path``; ``max_steps`` caps the total steps (for smoke runs).
    Raises UnstableRun after closing the file when the run goes unstable."""
    protocol = PROTOCOLS[sc.run.protocol]
    start = time.perf_counter()
    disks, walls = protocol.build(sc)
    writer = RunWriter(path, dump(sc), {"name": sc.run.name, "protocol": sc.run.protocol,
                                        "seed": sc.run.seed}, overwrite=overwrite)
    status, failure = "completed", None
    sim = None
    try:
        sim = Simulation(sc, disks, walls, writer=writer)
        sim.step_limit = max_steps
        protocol.run(sim)
    except StepLimit:
        status = "step limit reached"
    except UnstableRun as exc:
        status, failure = "unstable", exc
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    finally:
        if sim is not None:
            if sim.step > 0 and not sim.history_every.due(sim.step):
                sim.record(check=False)
            if not sim.snapshot_every.due(sim.step):
                sim.snapshot()
            energy_error = sim.budget()["energy_error"]
            writer.set_attrs("run", status=status, steps=sim.step, n_disks=sim.disks.n,
                             wall_seconds=time.perf_counter() - start,
                             kernel_seconds=sim.kernel_seconds, dt0=sim.dt0, dt=sim.dt,
                             dt_crit=sim.dt_crit, energy_error=energy_error,
                             message=str(failure) if failure else "")
        writer.close()
        write_xdmf(path)  # lets ParaView open the snapshots
    figures = tuple(plot_run(path, path.parent)) if plots else ()
    if failure is not None:
        raise failure
    return RunSummary(path=path, status=status, steps=sim.step, n_disks=sim.disks.n,
                      wall_seconds=time.perf_counter() - start, kernel_seconds=sim.kernel_seconds,
                      energy_error=energy_error, figures=figures)
