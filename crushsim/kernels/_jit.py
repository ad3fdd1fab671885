"""The one jit decorator of the project.

Every kernel is compiled with the same options: cached on disk (``cache=True``; the folder is
``NUMBA_CACHE_DIR`` when set, as the Makefile does), no fastmath (results must be reproducible
bit for bit from one run to the next), no bounds checks, GIL released.
"""

import numba

OPTIONS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False, error_model="numpy")


def jit(fn):
    """Compile ``fn`` in nopython mode with the project-wide options."""
    return numba.njit(**OPTIONS)(fn)


def jit_parallel(fn):
    """The same options with ``parallel=True``, for the few kernels that use ``prange``."""
    return numba.njit(parallel=True, **OPTIONS)(fn)
