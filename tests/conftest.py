"""Test tiers and the fixtures every tier shares.

- ``tests/unit``: single functions and file handling, on prepared inputs;
- ``tests/physics``: closed-form checks on a few disks;
- ``tests/studies``: whole (shrunk) studies; every test here is marked ``slow`` (run by
  ``make validate``) unless it is marked ``smoke``, a small case ``make test`` runs too.

The session fixture ``settled`` settles a box of 60 disks once and saves it as a state, for the
physics tests that resume it (``systems.resumed``).

The session fixture ``tiny`` runs one small crushable oedometer and its unbreakable twin once
per test session (per worker under pytest-xdist) through the command line: a finished run file
with its figures, its twin, and the recorded sample they start from. Tests that only handle
files use it instead of running physics of their own; none may change its files (copy them).
"""

import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from helpers import tiny_text  # noqa: E402

STUDIES = Path(__file__).parent / "studies"


def pytest_collection_modifyitems(config, items):
    for item in items:
        if STUDIES in Path(item.fspath).parents and not item.get_closest_marker("smoke"):
            item.add_marker(pytest.mark.slow)


@dataclass(frozen=True)
class Tiny:
    scenario: Path  # the scenario file
    crushable: Path  # its finished run (figures beside it)
    unbreakable: Path  # the twin's finished run
    sample: Path  # the recorded sample both start from
    output: str  # what `crushsim run --twins` printed


@pytest.fixture(scope="session")
def settled(tmp_path_factory):
    """A box of 60 disks settled under gravity (80,000 steps), saved as a state: (scenario,
    path), for ``systems.resumed``."""
    from systems import settled_box

    return settled_box(tmp_path_factory.mktemp("settled") / "settled.h5", 60, 4, 80_000)


@pytest.fixture(scope="session")
def tiny(tmp_path_factory) -> Tiny:
    from typer.testing import CliRunner

    from crushsim.cli import app

    folder = tmp_path_factory.mktemp("tiny")
    scenario = folder / "tiny.toml"
    scenario.write_text(tiny_text())
    out = folder / "tiny.h5"
    result = CliRunner().invoke(app, ["run", str(scenario), "-o", str(out), "--twins"])
    assert result.exit_code == 0, result.output
    return Tiny(scenario, out, folder / "tiny_unbreakable.h5", folder / "tiny_sample.h5",
                result.output)
