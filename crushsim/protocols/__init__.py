"""One small module per test; ``PROTOCOLS`` names them.

Each protocol module has ``build(sc) -> (disks, walls)`` (the initial sample and geometry),
``prepare(sim)`` (its stages up to the recorded sample that twin runs share), ``load(sim)``
(the stages from that sample to the end of loading), and ``run(sim)`` (both).

A resume replays a protocol to its last checkpoint (crushsim.checkpoints), so a protocol keeps
to one rule: Python state that changes while ``sim.run`` goes (a streak counted by an ``until``
check, what ``observe`` or ``on_turn`` updates) lives in a dataclass registered with
``sim.keep(name, obj)``; whatever it computes between calls from the simulation's state may be
plain local variables.
"""

from crushsim.protocols import (ballast, biaxial, direct_shear, footing, oedometer, pavement, pile,
                                ring_shear)

PROTOCOLS = {
    "oedometer": oedometer,
    "direct_shear": direct_shear,
    "biaxial": biaxial,
    "ring_shear": ring_shear,
    "pile": pile,
    "footing": footing,
    "ballast": ballast,
    "pavement": pavement,
}
