"""What the console command sets up in its own process, for memory (docs/performance.md, "Memory").

A command's process runs only this package's code, so one of numba's defaults can be narrowed
there, and only there (a program using the Python API keeps its process as it was): numba's
compiler starts without SciPy's BLAS and LAPACK (:func:`.._numba.start_lean`). No kernel here
calls ``np.dot`` or ``np.linalg``, and loading them (most of ``scipy.linalg``) costs 12 MB of
resident memory in every process.

Tried and left out: fixing glibc's M_MMAP_THRESHOLD at 512 KiB (mallopt), so that blocks of
that size or more are mapped apart and returned when freed instead of settling in the heap. On a
million-line conversion with figures it took the peak from 261 to 246 MB, but the system time
from 5.6 to 13.2 s (the wall time from 41 to 49 s); at 1 and 2 MiB, 251 MB for 9.2 s of system
time.
"""

from __future__ import annotations

from .. import _numba

__all__ = ["lean_process"]


def lean_process() -> None:
    """Narrow this process's defaults for a command (the module docstring)."""
    _numba.start_lean()
