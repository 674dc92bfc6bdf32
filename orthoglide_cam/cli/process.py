"""What the console command sets up in its own process, for memory (docs/performance.md, "Memory").

A command's process runs only this package's code, so one of numba's defaults can be narrowed
there, and only there (a program using the Python API keeps its process as it was):

- numba's compiler starts without SciPy's BLAS and LAPACK (:func:`.._numba.start_lean`). No
  kernel here calls ``np.dot`` or ``np.linalg``, and loading them (most of ``scipy.linalg``) costs
  12 MB of resident memory in every process;
- the compiler's own code (LLVM, ``libllvmlite``: about 69 MB of the file's pages resident once
  the kernels are loaded, which the run then never executes) is let go of every 0.2 s by a
  thread of its own (:class:`CodeShedder`): the pages are the file's, unchanged, so the kernel
  reads them again if LLVM runs again (a kernel loaded later) and nothing is lost. They stay in
  the page cache, shared with any other process that maps the file: what falls is this
  process's resident set, not what the file takes in memory.

Tried and left out: fixing glibc's M_MMAP_THRESHOLD at 512 KiB (mallopt), so that blocks of
that size or more are mapped apart and returned when freed instead of settling in the heap. On a
million-line conversion with figures it took the peak from 261 to 246 MB, but the system time
from 5.6 to 13.2 s (the wall time from 41 to 49 s); at 1 and 2 MiB, 251 MB for 9.2 s of system
time.
"""

from __future__ import annotations

import ctypes
import os
import sys
import threading

from .. import _numba

__all__ = ["lean_process", "CodeShedder", "code_ranges", "SHED_EVERY_S"]

#: Seconds between two times the compiler's code pages are let go of.
SHED_EVERY_S = 0.2
#: The shared library whose pages are let go of (numba's LLVM).
LIBRARY = "libllvmlite"
_MADV_DONTNEED = 4
#: The module that loads :data:`LIBRARY` (until it is imported there is nothing to look for).
_LOADER = "llvmlite.binding.ffi"


def lean_process() -> None:
    """Narrow this process's defaults for a command (the module docstring)."""
    _numba.start_lean()
    CodeShedder().start()


def code_ranges(library: str = LIBRARY) -> list[tuple[int, int]]:
    """The (start, length) of the mappings of ``library`` (a file name's start) that hold only
    the file's own pages: not writable, and none of their pages written (``Private_Dirty`` 0, no
    anonymous page; a relocated read-only segment has some, and is left out); [] where there is
    no ``/proc/self/smaps`` or no such mapping. Such pages can be dropped from the process at any
    time (as the kernel may under memory pressure): they are read from the file again."""
    try:
        with open("/proc/self/smaps") as f:
            text = f.read()
    except OSError:
        return []
    out: list[tuple[int, int]] = []
    span, keep = None, False
    for line in text.splitlines():
        head = line.split(None, 5)
        if head and "-" in head[0] and not head[0].endswith(":"):  # a mapping's first line
            if span is not None and keep:
                out.append(span)
            lo, hi = (int(x, 16) for x in head[0].split("-"))
            name = os.path.basename(head[5]) if len(head) > 5 else ""
            span, keep = (lo, hi - lo), name.startswith(library) and "w" not in head[1]
        elif keep and head and head[0] in ("Private_Dirty:", "Anonymous:") and int(head[1]) != 0:
            keep = False
    if span is not None and keep:
        out.append(span)
    return out


class CodeShedder:
    """A daemon thread that, every ``every_s`` seconds, drops from this process the resident
    pages of :func:`code_ranges` (``madvise(MADV_DONTNEED)``), looked for once the library is
    loaded (its loader imported: reading the mappings takes a few milliseconds). Linux only (elsewhere :meth:`start` does nothing)."""

    def __init__(self, library: str = LIBRARY, every_s: float = SHED_EVERY_S):
        self.library, self.every_s = library, every_s
        self.ranges: list[tuple[int, int]] = []
        self._stop = threading.Event()
        self._madvise = _madvise()

    def start(self) -> "CodeShedder":
        if self._madvise is not None:
            threading.Thread(target=self._run, name="code-shedder", daemon=True).start()
        return self

    def shed(self) -> bool:
        """Drop the pages now; whether the library's mappings were found."""
        if self._madvise is None:
            return False
        if not self.ranges:
            if _LOADER not in sys.modules:  # (not loaded yet: no need to read the mappings)
                return False
            self.ranges = code_ranges(self.library)
        for start, length in self.ranges:
            self._madvise(start, length, _MADV_DONTNEED)
        return bool(self.ranges)

    def stop(self) -> None:
        self._stop.set()

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            self.shed()


def _madvise():
    """libc's madvise, on Linux; None elsewhere."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        madvise = ctypes.CDLL(None, use_errno=True).madvise
    except (OSError, AttributeError):  # pragma: no cover
        return None
    madvise.argtypes, madvise.restype = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int], ctypes.c_int
    return madvise
