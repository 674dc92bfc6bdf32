"""numba's setup: how the compiled kernels are compiled, cached and announced.

Each kernel has one signature, given here (:class:`Kernels`), so that numba compiles it once, for
those types only (left to itself, it compiled a kernel twice, once for a literal ``0`` argument),
and only when a command first needs it: importing the package never starts numba (half a second)
nor reads its cache. The kernels of one module are compiled together, the called before their
callers, and their machine code is cached (``cache=True``):

* where ``NUMBA_CACHE_DIR`` says, if set;
* else beside the sources (``__pycache__``), else in the user's cache folder (``~/.cache/numba``):
  numba's own choices;
* else, when neither is writable (a read-only install run by a user without a home), in
  ``TMPDIR/orthoglide-cam-numba-UID``, a folder of this user's only (mode 0700): numba would
  otherwise refuse to compile a cached function at all;
* else nowhere: the kernels are compiled again in every process.

The first compilation takes seconds; when it takes longer than :data:`NOTICE_AFTER_S`, the
function given to :func:`set_notice` (the CLI's: one line on stderr) is called once with a
one-line message ("compiling the planner's kernels (once) ..."). The core itself never prints.

Tiers (``engine="auto"``, :func:`use_compiled`): a kernel declared with a threshold (``tiers``:
rows of work, about as many as its numpy reference handles in the time the kernel takes to
compile) is compiled only once it is worth it, as JIT runtimes do: until then its callers run the
numpy reference and count the rows they give it (per process, per kernel); the call that takes
the count past the threshold compiles the kernel, and it is used from then on. A kernel already in
numba's cache costs only its load and is used at once (its index is looked at when numba is
already imported, as it is by the planner's kernels). Kernel and reference give the same values
bit for bit, so the output does not depend on the tier. ``"compiled"`` and ``"numpy"`` stay
forced; :data:`TIER_SCALE` (tests: 0, inf) multiplies every threshold.
"""

from __future__ import annotations

import importlib.util
import os
import stat
import sys
import tempfile
import threading
from collections.abc import Callable

#: Whether numba is installed (without importing it).
AVAILABLE = importlib.util.find_spec("numba") is not None
#: Seconds a compilation may take before the notice is given [s].
NOTICE_AFTER_S = 1.0
#: numba's options for every kernel: cached, the GIL released, and no C callback wrapper (a
#: kernel is called from Python or from another kernel, never as a C function pointer: the wrapper
#: is a sixth of the compilation time). The error model stays numba's (a division by zero raises).
OPTIONS = {"cache": True, "nogil": True, "no_cfunc_wrapper": True}

#: What runs the loops that have a compiled kernel: "auto" (the tiered policy above, the numpy
#: reference where numba is missing), "compiled" (the kernel, an error without numba), "numpy".
ENGINES = ("auto", "compiled", "numpy")
#: Multiplies every kernel's threshold [1]: 0 compiles at first use, inf never (tests).
TIER_SCALE = 1.0

#: numba's modules that its compiler imports for ``np.dot`` and ``np.linalg`` in compiled code
#: (SciPy's BLAS and LAPACK, and with them most of ``scipy.linalg``), which no kernel here uses.
BLAS_MODULES = ("scipy.linalg.cython_blas", "scipy.linalg.cython_lapack")

_notice: Callable[[str], None] | None = None
_lock = threading.RLock()
_lean = False
_target_ready = False


def start_lean() -> None:
    """Let numba's compiler start without SciPy's BLAS and LAPACK (``scipy.linalg``: 12 MB of
    resident memory, every process): for a process whose only compiled code is this package's,
    none of which calls ``np.dot`` or ``np.linalg``. The console entry point calls it; a program
    using the Python API does not (its own compiled code may need them). Afterwards the modules
    import as usual; only numba's linear algebra stays off in this process."""
    global _lean
    _lean = True


def _start_target(numba) -> None:
    """numba's compiler set up (its registries loaded) before the first kernel, without
    :data:`BLAS_MODULES` when :func:`start_lean` was called (numba looks for them once, then)."""
    global _target_ready
    if _target_ready:
        return
    _target_ready = True
    if not _lean or "numba.np.arraymath" in sys.modules:
        return
    from numba.core.registry import cpu_target

    blocked = [m for m in BLAS_MODULES if m not in sys.modules]
    for m in blocked:
        sys.modules[m] = None  # (an import of it raises ImportError: numba sets linear algebra aside)
    try:
        cpu_target.target_context.refresh()
    finally:
        for m in blocked:
            if sys.modules.get(m, 0) is None:
                del sys.modules[m]


def set_notice(fn: Callable[[str], None] | None) -> None:
    """Call ``fn(message)`` (one line) when a compilation takes long; None: say nothing."""
    global _notice
    _notice = fn


def use_compiled(engine: str, kernel, work: int | None = None) -> bool:
    """Whether ``engine`` (see :data:`ENGINES`) runs ``kernel`` (None where numba is missing) for
    ``work`` rows; with "auto" a tiered kernel counts them and says whether it is worth compiling
    (see the module docstring); ``work`` None: no count, the kernel at first use."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r} (one of {', '.join(ENGINES)})")
    if engine == "compiled" and kernel is None:
        raise RuntimeError("the compiled engine needs numba")
    if kernel is None or engine == "numpy":
        return False
    return engine == "compiled" or work is None or kernel.ready(work)


def fallback_cache_dir() -> str | None:
    """This user's private cache folder under the temporary folder, made if missing; None when it
    cannot be made or is not safely ours (owned by someone else, or open to others: numba's cache
    holds pickles that are loaded as code)."""
    path = os.path.join(tempfile.gettempdir(), f"orthoglide-cam-numba-{os.getuid()}")
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.lstat(path)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
        return None
    return path if os.access(path, os.W_OK | os.X_OK) else None


class Kernels:
    """The compiled kernels of one module, each compiled on its first use.

    ``namespace`` is the module's ``globals()``; ``signatures`` maps each kernel's Python function
    name to its one numba signature; ``calls`` maps a kernel to the kernels it calls, which are
    compiled before it (its compilation finds their dispatchers in the module's namespace, where
    they replace the Python functions; being called only from compiled code, they get no Python
    wrapper). ``what`` names them in the notice ("the planner's kernels"). ``tiers`` maps a
    kernel to its threshold (rows of work, see the module docstring); the others are compiled at
    their first use."""

    def __init__(self, namespace: dict, signatures: dict[str, str], what: str,
                 calls: dict[str, tuple[str, ...]] | None = None, tiers: dict[str, float] | None = None):
        self._ns, self._signatures, self._what = namespace, dict(signatures), what
        self._calls = dict(calls or {})
        self._inner = {c for cs in self._calls.values() for c in cs}
        self._compiled: dict[str, Callable] = {}
        self._py = {n: namespace[n] for n in self._signatures}  # the Python functions
        self._tiers = dict(tiers or {})
        self.work: dict[str, int] = dict.fromkeys(self._tiers, 0)  #: rows run by each reference so far
        self._looked: set[str] = set()  # kernels whose cache entry was looked for
        self._lazy: dict[str, object] = {}  # their dispatchers, not compiled yet

    def ready(self, name: str, work: int) -> bool:
        """Whether kernel ``name`` runs ``work`` more rows ("auto"): compiled already, in numba's
        cache (loaded now), or the reference's rows so far with these past its threshold (compiled
        now); else the reference runs them (counted)."""
        if name in self._compiled or name not in self._tiers:
            return True
        with _lock:
            if name in self._compiled:
                return True
            done = self.work[name] + int(work)
            if done >= self._tiers[name] * TIER_SCALE or self._in_cache(name):
                self.compiled(name)
                return True
            self.work[name] = done
            return False

    def _in_cache(self, name: str) -> bool:
        """Whether numba's cache holds kernel ``name`` and those it calls (looked for once, and
        only once numba is imported: importing it takes half a second)."""
        if name in self._looked or "numba" not in sys.modules:
            return False
        self._looked.add(name)
        import numba

        for n in (*self._calls.get(name, ()), name):
            if n in self._compiled:
                continue
            disp = self._lazy.get(n)
            if disp is None:
                try:
                    disp = self._lazy[n] = _dispatcher(numba, self._py[n], self._options(n))
                except RuntimeError:
                    return False
            try:  # numba's cache index for this source (empty when missing or stale): one signature each
                if not disp._cache._cache_file._load_index():
                    return False
            except Exception:  # noqa: BLE001 - numba's internals changed: say not cached
                return False
        return True

    def _options(self, name: str) -> dict:
        """numba's options for kernel ``name`` (those called only from kernels get no Python wrapper)."""
        return dict(OPTIONS, no_cpython_wrapper=True) if name in self._inner else dict(OPTIONS)

    def get(self, name: str) -> Callable | None:
        """A callable for kernel ``name`` that compiles it (and what it calls) on its first call;
        None where numba is missing (the numpy references run instead)."""
        if not AVAILABLE:
            return None
        return _Lazy(self, name)

    def compiled(self, name: str) -> Callable:
        """Kernel ``name``'s dispatcher, compiled (or loaded from numba's cache) once."""
        disp = self._compiled.get(name)
        if disp is None:
            with _lock:
                if name not in self._compiled:
                    self._compile(name)
                disp = self._compiled[name]
        return disp

    def _compile(self, name: str) -> None:
        import numba

        _start_target(numba)
        timer = threading.Timer(NOTICE_AFTER_S, _announce, (f"compiling {self._what} (once) ...",))
        timer.daemon = True
        timer.start()
        try:
            for n in (*self._calls.get(name, ()), name):
                if n not in self._compiled:
                    disp = self._lazy.pop(n, None)
                    if disp is None:
                        disp = _dispatcher(numba, self._py[n], self._options(n))
                    self._compiled[n] = self._ns[n] = _compile_one(disp, self._signatures[n])
        finally:
            timer.cancel()


def _announce(message: str) -> None:
    fn = _notice
    if fn is not None:
        fn(message)


def _dispatcher(numba, fn, options: dict):
    """``numba.njit(**options)(fn)``, not compiled yet, cached where a cache can be written (numba
    checks the cache's folder when the decorator is applied; an eager decorator compiles first)."""
    try:
        return numba.njit(**options)(fn)
    except RuntimeError as e:  # no cache folder numba could write ("cannot cache function ...")
        if "cannot cache" not in str(e):
            raise
    if not numba.config.CACHE_DIR:
        path = fallback_cache_dir()
        if path is not None:
            numba.config.CACHE_DIR = path
            try:
                return numba.njit(**options)(fn)
            except RuntimeError as e:
                if "cannot cache" not in str(e):
                    raise
    return numba.njit(**dict(options, cache=False))(fn)


def _compile_one(disp, signature: str):
    """``disp`` compiled (or loaded from the cache) for its one signature."""
    disp.compile(signature)
    disp.disable_compile()  # one signature: other argument types are an error, not a compilation
    return disp


class _Lazy:
    """Calls kernel ``name`` of ``group``, compiling the group first if needed."""

    def __init__(self, group: Kernels, name: str):
        self._group, self._name = group, name
        fn = group._py[name]
        self.__name__, self.__doc__ = name, fn.__doc__

    def __call__(self, *args):
        return self._group.compiled(self._name)(*args)

    def ready(self, work: int) -> bool:
        """Whether to run the kernel for ``work`` rows under "auto" (:meth:`Kernels.ready`)."""
        return self._group.ready(self._name, work)

    def __repr__(self) -> str:
        return f"<compiled kernel {self._name} (numba, on first use)>"
