"""The studies: one module each, registered as it is imported (crushsim.study).

Each module holds its scenario table, ``build(sc) -> (disks, walls)`` (the initial sample and
geometry), ``prepare(sc)`` (its stages up to the recorded sample that twin runs share) and
``load(sc)`` (the stages from that sample to the end of loading), both lists of
``crushsim.stages.Stage``; how it is read and its figures; and it ends in
``register(Study(...))``. A new study is a module and a line below; the order of the lines is
the order studies are listed in (reports, ``crushsim check``).

A stage list is built from the scenario alone, and a resume rebuilds it and goes on inside the
stage under way (crushsim.checkpoints): whatever a stage's ``begin`` measures that its other
functions use lives in a dataclass of its ``state``, never in a local variable.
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
