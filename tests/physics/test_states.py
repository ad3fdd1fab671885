"""A saved state (HDF5) continues exactly as the uninterrupted run: positions, velocities and
the energy budget bit for bit."""

import numpy as np
import pytest
from systems import disks_in_box

from crushsim.engine import Simulation
from crushsim.output.states import load_state, save_state

pytestmark = pytest.mark.kernels  # cheap enough with the JIT off (make coverage)


def test_a_saved_state_continues_exactly_as_the_uninterrupted_run(tmp_path):
    def fresh():
        sim = disks_in_box(40, 0.04, 0.08, seed=6, mu=0.5, wall_mu=0.3)
        sim.run(5_000)
        return sim

    straight = fresh()
    straight.run(3_000)
    first = fresh()
    path = tmp_path / "state.h5"
    save_state(path, first.disks, first.walls, first.contacts, step=first.step, t=first.t,
               dt0=first.dt0, scenario_toml="", energy=first.energy, e0=first.e0)
    d, w, c, a = load_state(path)
    resumed = Simulation(first.sc, d, w, contacts=c, step=int(a["step"]), t=float(a["t"]),
                         dt0=float(a["dt0"]), energy=a["energy"], e0=a["e0"])
    resumed.run(3_000)
    n = straight.disks.n
    np.testing.assert_array_equal(resumed.disks.pos[:n], straight.disks.pos[:n])
    np.testing.assert_array_equal(resumed.disks.vel[:n], straight.disks.vel[:n])
    assert resumed.budget() == straight.budget()
