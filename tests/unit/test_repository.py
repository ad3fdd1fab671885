"""The repository holds sources, not products: no compiled cache, run file or figure is tracked
(figures belong under docs/, where each page says which command drew it)."""

import shutil
import subprocess

import pytest

from helpers import ROOT

PRODUCTS = (".nbi", ".nbc", ".pyc", ".pyo", ".so", ".h5", ".hdf5", ".xdmf", ".png", ".gif")
CACHE_FOLDERS = ("__pycache__", ".numba_cache", ".pytest_cache", ".hypothesis", ".venv")


def tracked() -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    return subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.split("\0")


def offenders(paths: list[str]) -> list[str]:
    """The paths that are build or run products, or lie in a cache folder."""
    bad = []
    for path in filter(None, paths):
        parts = path.split("/")
        in_cache = any(p.startswith(CACHE_FOLDERS) for p in parts[:-1])
        product = path.lower().endswith(PRODUCTS) and parts[0] != "docs"
        if in_cache or product:
            bad.append(path)
    return bad


def test_no_cache_run_file_or_figure_is_tracked():
    assert offenders(tracked()) == []


def test_the_rule_catches_what_it_is_for():
    assert offenders([".numba_cache_runs/kernels_1/step.advance-134.py311.1.nbc",
                      "crushsim/__pycache__/cli.cpython-311.pyc", "results/oedometer.h5",
                      "oedometer_snapshot.png", "scenarios/x.xdmf"]) == [
        ".numba_cache_runs/kernels_1/step.advance-134.py311.1.nbc",
        "crushsim/__pycache__/cli.cpython-311.pyc", "results/oedometer.h5",
        "oedometer_snapshot.png", "scenarios/x.xdmf"]
    assert offenders(["docs/figures/oedometer_twins.png", "crushsim/cli.py", "README.md"]) == []
