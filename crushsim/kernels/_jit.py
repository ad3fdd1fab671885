"""The one jit decorator of the project.

Every kernel is compiled with the same options: cached on disk (``cache=True``), no fastmath
(results must be reproducible bit for bit from one run to the next), no bounds checks, GIL
released.

numba invalidates a cached function when its own file changes, not when a function it calls
from another file does, so a kernel edited in ``forces.py`` would leave a stale ``advance``
in the cache. The cache therefore lives in a folder named by a hash of every kernel source
file: under ``NUMBA_CACHE_DIR`` when set (the Makefile sets ``.numba_cache``), else under
``~/.cache/crushsim``. An edit to any kernel starts a fresh folder.

Compiling costs time on a fresh cache (74 to 85 s for the step loop on one core of the 2-core
AMD EPYC of docs/performance.md, session 13), so two habits keep it to one compile a function:
a constant passed to a compiled function is written ``np.int64(0)``, not ``0``, for numba
compiles a literal argument as a version of its own (the literal 0 once, any other value
again); and a short function called with constants, such as a tile's field, is
``jit_inline``, so that it is not compiled once a constant.
"""

import hashlib
import os
from pathlib import Path

import numba

OPTIONS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False, error_model="numpy")


def _sources_digest() -> str:
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _use_cache_folder() -> None:
    base = Path(os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "crushsim")
    if base.name.startswith("kernels-"):  # inherited from a parent process
        base = base.parent
    folder = base / f"kernels-{_sources_digest()}"
    if numba.config.CACHE_DIR != str(folder):
        os.environ["NUMBA_CACHE_DIR"] = str(folder)
        numba.config.reload_config()


_use_cache_folder()


def cache_is_warm() -> bool:
    """Whether the compiled step loop of these kernel sources is in the cache already: if not,
    the first run compiles every kernel first (a minute or two with nothing to show)."""
    folder = Path(numba.config.CACHE_DIR)
    return folder.is_dir() and any(folder.rglob("step.advance-*.nbi"))


def jit(fn):
    """Compile ``fn`` in nopython mode with the project-wide options."""
    return numba.njit(**OPTIONS)(fn)


def jit_parallel(fn):
    """The same options with ``parallel=True``, for the few kernels that use ``prange``."""
    return numba.njit(parallel=True, **OPTIONS)(fn)


def jit_inline(fn):
    """The same options, inlined into its callers by numba (a short law called in the contact
    pass, where a call per contact would cost more than its body)."""
    return numba.njit(inline="always", **OPTIONS)(fn)
