"""The studies: one module each, registered as it is imported (crushsim.study).

Each module holds its scenario table, ``build(sc) -> (disks, walls)`` (the initial sample and
geometry), ``prepare(sim)`` (its stages up to the recorded sample that twin runs share),
``load(sim)`` (the stages from that sample to the end of loading), how it is read and its
figures, and ends in ``register(Study(...))``. A new study is a module and a line below; the
order of the lines is the order studies are listed in (reports, ``crushsim check``).

A resume replays a protocol to its last checkpoint (crushsim.checkpoints), so a protocol keeps
to one rule: Python state that changes while ``sim.run`` goes (a streak counted by an ``until``
check, what ``observe`` or ``on_turn`` updates) lives in a dataclass registered with
``sim.keep(name, obj)``; whatever it computes between calls from the simulation's state may be
plain local variables.
"""

from crushsim.protocols import oedometer  # noqa: F401  (each module registers its study)
from crushsim.protocols import direct_shear  # noqa: F401
from crushsim.protocols import ring_shear  # noqa: F401
from crushsim.protocols import biaxial  # noqa: F401
from crushsim.protocols import pile  # noqa: F401
from crushsim.protocols import footing  # noqa: F401
from crushsim.protocols import ballast  # noqa: F401
from crushsim.protocols import pavement  # noqa: F401
from crushsim.protocols import simple_shear  # noqa: F401
