"""One small module per test; ``PROTOCOLS`` names them.

Each protocol module has ``build(sc) -> (disks, walls)`` (the initial sample and geometry)
and ``run(sim)`` (its stages, from settling to the end of loading).
"""

from crushsim.protocols import oedometer

PROTOCOLS = {
    "oedometer": oedometer,
}
