"""One small module per test; ``PROTOCOLS`` names them.

Each protocol module has ``build(sc) -> (disks, walls)`` (the initial sample and geometry),
``prepare(sim)`` (its stages up to the recorded sample that twin runs share), ``load(sim)``
(the stages from that sample to the end of loading), and ``run(sim)`` (both).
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
