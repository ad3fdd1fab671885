"""The wall servo holds its force on a static bed, and after a disk under it breaks."""

import numpy as np
from systems import disks_in_box

from crushsim.breakage import break_batch
from crushsim.protocols.settle import settle


def servo_bed(extra=""):
    sim = disks_in_box(40, 0.04, 0.08, seed=5, mu=0.5, wall_mu=0.0, extra=(
        "[gravity]\n\n[damping]\n\n[settle]\nratio = 1e-3\ncheck_every = 500\n\n[breakage]"
        + extra))
    sim.run_stages([settle(sim.sc)])
    top = sim.walls.body_index("top")
    surface = float((sim.disks.pos[: sim.disks.n, 1] + sim.disks.radius[: sim.disks.n]).max())
    sim.walls.translate_body("top", 0.0, surface + 0.001 - sim.walls.seg[sim.walls.body == top][0, 1])
    sim.rebuild()
    sim.set_servo("top", (0.0, -1.0), 2000.0, max_speed=0.5, gain=0.8)
    return sim


def held(sim, steps, every=200):
    forces = []
    for _ in range(steps // every):
        sim.run(every)
        forces.append(sim.servo_force("top"))
    return np.array(forces)


def test_servo_holds_the_target_on_a_static_bed():
    sim = servo_bed("\nsigma_ref = 1e12")  # unbreakable in practice
    held(sim, 40_000)
    forces = held(sim, 20_000)
    assert np.abs(forces / 2000.0 - 1.0).max() < 0.01
    assert abs(sim.walls.vel[sim.walls.body_index("top"), 1]) < 1e-3


def test_servo_recovers_after_a_disk_under_it_breaks():
    sim = servo_bed("\nsigma_ref = 1e12")
    held(sim, 40_000)
    d = sim.disks
    under = int(np.argmax(d.pos[: d.n, 1] + d.radius[: d.n]))  # the highest disk carries the platen
    d.util[: d.n] = 0.0
    d.util[under] = 2.0
    d.pdir[under] = (0.0, 1.0)
    break_batch(d, sim.contacts, sim.sc.breakage, 0, sim.step, sim.t)
    sim.rebuild()
    sim.update_timestep()
    disturbed = held(sim, 2_000, every=100)
    assert np.abs(disturbed / 2000.0 - 1.0).max() > 0.01  # the break did unload the platen
    held(sim, 40_000)
    forces = held(sim, 20_000)
    assert np.abs(forces / 2000.0 - 1.0).max() < 0.01
