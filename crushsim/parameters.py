"""The scenario as the kernels take it: ``params`` and ``iparams`` (kernels.layout) of a run."""

import numba
import numpy as np

from crushsim.kernels import layout as L
from crushsim.state import widen_history
from crushsim.threads import ThreadChoice

PARALLEL_MIN_DISKS = 2000  # measured on the B1 bed: 1 thread wins below ~1800 disks
#: blocks of the parallel passes from PARALLEL_MIN_DISKS disks on: at most this many threads
#: work on them, and the results are the same on any number
PARALLEL_BLOCKS = 4


def kernel_params(sim) -> None:
    """Fill ``sim.params`` and ``sim.iparams`` from its scenario and state: the run constants,
    the breakage switches, the contact sub-models, the threads, the controls in force."""
    sc, p = sim.sc, sim.params
    p[L.DT] = sim.dt
    p[L.GY] = -sc.gravity.g if sc.gravity is not None else 0.0
    p[L.ALPHA] = sc.damping.alpha if sc.damping is not None else 0.0
    p[L.BETA_N] = sc.viscous.beta_n if sc.viscous is not None else 0.0
    contact_models(sim)
    p[L.SKIN] = sc.numerics.skin_over_radius * float(sim.disks.radius[: sim.disks.n].mean())
    p[L.MAX_OVERLAP] = sc.numerics.max_overlap_over_radius
    p[L.PERIOD] = sc.box.width if sc.periodic is not None else 0.0
    b, ip = sc.breakage, sim.iparams
    if b is not None:
        p[L.MIN_BREAK_RADIUS] = b.min_radius_over_radius * sc.disks.radius
        ip[L.BREAK_ON] = 1
        ip[L.MAX_COORD] = b.max_coordination
        ip[L.COUNT_WALLS] = int(b.count_walls)
        ip[L.CHECK_EVERY] = b.check_every
        ip[L.FRAGMENT_DELAY] = b.fragment_delay
    p[L.DRIVEN_VX] = np.nan
    ip[L.DRIVEN] = -1
    set_threads(sim)
    sim.iparams[L.SERVO_ON] = int(sim.walls.servo_axis.any())  # a resumed state's servos
    sim.iparams[L.CYCLIC_ON] = int((sim.walls.cycle[:, 2] > 0).any())


def contact_models(sim) -> None:
    """The contact sub-models of [contact] as kernel codes and constants, with the history
    columns they need; bonds count as on once the scene has them (``use_bonds``)."""
    contact, ip = sim.sc.contact, sim.iparams
    chosen = contact.models(sim.sc.viscous)
    for mode, index in L.MODEL_INDEX.items():
        ip[index] = L.MODELS[mode][chosen[mode]]
    ip[L.BONDS_MODEL] = L.BONDS_CONTACT if sim.contacts.bonded else L.BONDS_NONE
    for key, index in L.MODEL_PARAMS.items():
        sim.params[index] = getattr(contact, key)
    widen_history(sim.contacts, L.hist_width(ip))


def set_threads(sim) -> None:
    """Below PARALLEL_MIN_DISKS disks the serial passes, where thread start-up costs more than
    it saves; from there on the passes in PARALLEL_BLOCKS blocks, run on [numerics] threads of
    numba's (0: all of them, or one where a trial within a kernel call finds one faster,
    crushsim.threads). The blocks depend on the system alone, so the results do not depend on
    the thread count."""
    # asked always: it also starts numba's threading layer, which the compiled step loop
    # links to; loaded from the cache without it, that loop crashes (seen with threads = 1)
    numba.get_num_threads()
    available = numba.config.NUMBA_NUM_THREADS
    asked = sim.sc.numerics.threads
    big = sim.disks.n >= PARALLEL_MIN_DISKS
    sim.iparams[L.BLOCKS] = PARALLEL_BLOCKS if big else 1
    wanted = min(asked or available, available) if big else 1
    if sim.threads is None or (sim.threads.wanted, sim.threads.auto) != (wanted, asked == 0):
        sim.threads = ThreadChoice(wanted, adaptive=asked == 0)  # else its measurements stay
