"""The layer rules (docs/layout.md), checked by parsing every module."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[2] / "crushsim"
MODULES = sorted(PACKAGE.rglob("*.py"))


def imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_layer_rules(path):
    rel = path.relative_to(PACKAGE).as_posix()
    found = imports(path)
    crushsim = {n for n in found if n.startswith("crushsim")}
    if rel.startswith("kernels/"):
        allowed = {"math", "numpy", "numba"} | {n for n in crushsim if n.startswith("crushsim.kernels")}
        if rel == "kernels/_jit.py":  # it names the compile cache folder
            allowed |= {"hashlib", "os", "pathlib"}
        if rel == "kernels/layout.py":  # the array bundles are named tuples
            allowed |= {"collections"}
        if rel == "kernels/clock.py":  # the C library's clock as numba lowers a call (Python's
            allowed |= {"llvmlite", "numba.core", "numba.extending", "time"}  # interpreted)
        if rel == "kernels/atomics.py":  # LLVM's atomic instructions, the C library's
            allowed |= {"llvmlite", "numba.core", "numba.extending", "os"}  # sched_yield
        assert found <= allowed, found - allowed
    if rel == "errors.py":
        assert not found, f"the error kinds import nothing: {found}"
    if rel == "study.py":  # the registry's records: ground floor (it finds the studies, which
        assert not crushsim, found  # register themselves, by importlib at run time)
    if rel in ("scenario.py", "state.py"):  # layer 1: errors, a disk's laws, the array layout,
        allowed = {"crushsim", "crushsim.errors", "crushsim.kernels.disks",  # the registry
                   "crushsim.kernels.layout", "crushsim.study"}
        assert not crushsim - allowed, f"layer 1 imports {crushsim}"
    if not rel.startswith("output/"):
        assert not any(n.split(".")[0] in ("h5py", "matplotlib") for n in found), rel
    if rel in ("measures/geometry.py", "measures/grading.py", "measures/strength.py"):
        assert not crushsim, f"{rel} is pure numpy: {crushsim}"
