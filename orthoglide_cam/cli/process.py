"""What the console command sets up in its own process, for memory (docs/performance.md, "Memory").

A command's process runs only this package's code, so two of its defaults can be narrowed there,
and only there (a program using the Python API keeps its process as it was):

* numba's compiler starts without SciPy's BLAS and LAPACK (:func:`.._numba.start_lean`): no
  kernel here calls ``np.dot`` or ``np.linalg``, and loading them costs 12 MB in every process;
* glibc's allocator maps blocks of :data:`MMAP_THRESHOLD_BYTES` or more on their own, returned to
  the system when freed, instead of raising that threshold as large blocks come and go (up to
  32 MiB by default), which lets chunk-sized arrays settle in the heap, where they fragment it:
  on a million-line conversion the peak resident memory is 20 MB lower, for the same time.
"""

from __future__ import annotations

import ctypes
import sys

from .. import _numba

__all__ = ["lean_process", "MMAP_THRESHOLD_BYTES"]

#: Blocks this large or larger are mapped apart by glibc's malloc [bytes] (its M_MMAP_THRESHOLD).
MMAP_THRESHOLD_BYTES = 512 * 1024
_M_MMAP_THRESHOLD = -3  # (glibc's malloc.h)


def lean_process() -> None:
    """Narrow this process's defaults for a command (the module docstring)."""
    _numba.start_lean()
    set_mmap_threshold(MMAP_THRESHOLD_BYTES)


def set_mmap_threshold(nbytes: int) -> bool:
    """Set glibc's M_MMAP_THRESHOLD to ``nbytes``; False where there is no glibc (another libc,
    another system) or it refuses."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        return bool(libc.mallopt(ctypes.c_int(_M_MMAP_THRESHOLD), ctypes.c_int(int(nbytes))))
    except (OSError, AttributeError):
        return False
