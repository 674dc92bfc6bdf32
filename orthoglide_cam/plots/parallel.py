"""Drawing figures in a second process, beside this one: what a person waits for, halved.

:func:`write_figures` draws figures and writes each file through :func:`~orthoglide_cam.io.atomic_path`;
where it can (:func:`can_fork`: Linux, two CPUs or more, the main thread, not already a worker
of a pool), it forks once after matplotlib is imported and draws part of the figures in the
child while this process draws the rest. The promises stay those of one process:

* every file is written to a temporary and renamed into place only when *all* the figures are
  drawn: on any error, in either process, no file is renamed and every temporary is removed;
* the child's error is raised here (the same exception, or a RuntimeError naming it when it
  cannot be sent), and a child that dies (killed, crashed) is an error naming the signal;
* the child ignores SIGINT, SIGTERM and SIGHUP and dies with this process (PR_SET_PDEATHSIG): an
  interrupt is this process's to handle; it kills and reaps the child before removing the
  temporaries, so that nothing is written after it returns or raises.

:class:`Drawer` goes further for a conversion, whose figures' data exists only at its end: it
forks a process at the *start* of the conversion, which imports matplotlib and warms it up
(:func:`prepare`) while the conversion runs on the other CPU; at the end it is sent the data,
draws (forking once more, after the import, to draw half of the figures: :func:`render_split`)
and sends the files' bytes back. Fed the table's chunks as the conversion makes them
(:meth:`Drawer.feed`), it also makes the figures' digest itself, which the converting process
then never holds. Only this process writes files, so that a drawing process
that outlives an interrupt by a moment can write nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import multiprocessing
import os
import pickle
import select
import signal
import struct
import sys
import threading
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

try:
    import fcntl
except ImportError:  # pragma: no cover - not on Windows
    fcntl = None

from ..io import atomic_path
from ..io.atomic import signals_held

__all__ = ["write_figures", "render_split", "Drawer", "can_fork", "split", "COST"]

#: Relative drawing cost of each figure (measured on the finishing sample, their layouts made
#: ahead: 250, 210, 250 and 230 ms of CPU), to share them out.
COST = {"tip": 2.5, "joints": 2.1, "limits": 2.5, "path": 2.3}
#: Seconds between two checks for an interrupt while waiting for the child [s].
POLL_S = 0.05
#: The pipe's size asked for a drawer that is fed arrays (Linux's default most a process may ask).
PIPE_BYTES = 1 << 20
_PR_SET_PDEATHSIG = 1
_ROWS, _JOB = 1, 2  # the kinds of frames of a drawer that is fed arrays (Drawer.feed)
_SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)


def can_fork() -> bool:
    """Whether drawing may fork: Linux (fork is safe there with matplotlib's Agg), at least two
    CPUs for this process, the main thread, and not a worker of a process pool (batch, Dask),
    whose CPUs are the pool's."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover
        cpus = os.cpu_count() or 1
    return (cpus >= 2 and threading.current_thread() is threading.main_thread()
            and multiprocessing.parent_process() is None)


def split(names: list[str]) -> tuple[list[str], list[str]]:
    """The figures for the child and for this process, of about equal cost (:data:`COST`), the
    costliest first; each keeps the given order within its share."""
    child: list[str] = []
    own: list[str] = []
    load = [0.0, 0.0]
    for n in sorted(names, key=lambda n: -COST.get(n, 1.0)):
        i = 0 if load[0] <= load[1] else 1
        (child if i == 0 else own).append(n)
        load[i] += COST.get(n, 1.0)
    order = {n: k for k, n in enumerate(names)}
    return sorted(child, key=order.get), sorted(own, key=order.get)


def write_figures(names: list[str], targets: Mapping[str, Path], draw: Callable[[str, Path], None], *,
                  parallel: bool | None = None) -> list[Path]:
    """Call ``draw(name, temporary)`` for each figure, then rename every temporary onto
    ``targets[name]``; returns the targets in the order of ``names``.

    ``parallel``: None, fork where :func:`can_fork`; False, draw here only; True, fork whenever
    the platform can (the tests). ``draw`` must write the complete file to the path it is given.
    """
    fork = len(names) >= 2 and (can_fork() if parallel is None else (parallel and hasattr(os, "fork")))
    with contextlib.ExitStack() as stack:  # (on error: every temporary removed, no file renamed)
        with signals_held():  # (each temporary in the stack as it is made: an interrupt leaves none)
            temps = {n: stack.enter_context(atomic_path(targets[n])) for n in names}
        if not fork:
            for n in names:
                draw(n, temps[n])
        else:
            theirs, mine = split(names)
            stack.enter_context(_gc_frozen())
            child = _Child(lambda: [draw(n, temps[n]) for n in theirs])
            try:
                for n in mine:
                    draw(n, temps[n])
                child.wait()
            finally:
                child.kill()  # (a no-op once it has exited: nothing can write after this)
    return [targets[n] for n in names]


def render_split(names: list[str], render: Callable[[str], bytes], *, fork: bool) -> dict[str, bytes]:
    """``{name: render(name)}``, half of them (:func:`split`) rendered in a forked process when
    ``fork`` and there are two or more; the child's error is raised here."""
    if not fork or len(names) < 2:
        return {n: render(n) for n in names}
    theirs, mine = split(names)
    with _gc_frozen():
        child = _Child(lambda: {n: render(n) for n in theirs})
        try:
            out = {n: render(n) for n in mine}
            out.update(child.wait())
        finally:
            child.kill()
    return {n: out[n] for n in names}


@contextlib.contextmanager
def _gc_frozen():
    """The objects of this process kept out of the garbage collector's passes (``gc.freeze``)
    while a child forked within shares their memory: a pass writes to every object it visits,
    which would copy, in both processes, each page of them (measured: a fifth of the CPU time of
    the four figures drawn in two processes)."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


class Drawer:
    """A process, forked now, that runs ``prepare()`` at once, then waits for a job (:meth:`run`)
    and returns ``render(job)`` (a picklable value: the files' bytes) to this process.

    With ``take``, the process is also fed arrays before the job (:meth:`feed`: a conversion's
    table, chunk by chunk), which a thread of its own hands to ``take(array)`` while ``prepare()``
    runs: what the job needs is then gathered there, not in this process (the figures' digest).

    Use it as a context manager, or call :meth:`close` on every path: it kills and reaps the
    process (a no-op once it has answered). The process ignores SIGINT, SIGTERM and SIGHUP and
    dies with this one, as :func:`write_figures`' child does.
    """

    def __init__(self, prepare: Callable[[], object], render: Callable[[object], object],
                 take: Callable[[np.ndarray], object] | None = None):
        r, w = os.pipe()  # the job, from here to the process (and the arrays fed before it)
        if take is not None:  # (a larger pipe: fewer wake-ups per array, where Linux allows it)
            with contextlib.suppress(AttributeError, OSError):
                fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE_BYTES)

        def work():
            os.close(w)
            # what this process shares with its parent, then what prepare() made, kept out of the
            # collector's passes (see _gc_frozen)
            gc.freeze()
            if take is None:
                prepare()
                gc.freeze()
                data = _read_all(r)
                os.close(r)
                return render(_unframed(data)) if data else None  # (closed without a job: nothing to draw)
            fed = _Fed(r, take)  # (the arrays taken by a thread of its own while prepare() runs;
            prepare()  # an error there ends the process at once, the thread with it)
            gc.freeze()
            data = fed.wait()
            os.close(r)
            return render(_unframed(data)) if data is not None else None

        try:
            self._child = _Child(work)
        except BaseException:
            os.close(w)
            raise
        finally:
            os.close(r)
        self._job = w
        self._feeds = take is not None
        self._broken = False

    def feed(self, rows: np.ndarray) -> None:
        """Send a 2-D float64 array to the process's ``take`` (in order, before the job: a
        conversion's table, chunk by chunk, for its figures' digest). Blocks while the process has
        not taken the one before; after the process has ended (an error while preparing, its
        answer says why) a no-op."""
        if not self._feeds:
            raise RuntimeError("this drawer takes no arrays (no take= given)")
        if self._job is None:
            raise RuntimeError("the job was sent: no more arrays")
        if self._broken:
            return
        a = np.ascontiguousarray(rows, dtype=np.float64)
        if a.ndim != 2:
            raise ValueError(f"feed takes a 2-D array; got {a.ndim} dimensions")
        if not a.size:
            return
        try:
            _write_all(self._job, struct.pack("<3Q", _ROWS, a.nbytes, a.shape[1]))
            _write_all(self._job, a)
        except BrokenPipeError:
            self._broken = True

    def run(self, job: object) -> object:
        """:meth:`send` then :meth:`wait`."""
        self.send(job)
        return self.wait()

    def send(self, job: object) -> None:
        """Send ``job`` (picklable), once; this process is then free until :meth:`wait`."""
        try:
            parts = _framed(job)
            if self._feeds:  # (after the arrays: a frame saying the job follows, and its length)
                _write_all(self._job, struct.pack("<3Q", _JOB, sum(memoryview(p).nbytes for p in parts), 0))
            for part in parts:
                _write_all(self._job, part)
        except BrokenPipeError:  # it has ended (an error while preparing): its answer says why
            pass
        finally:
            os.close(self._job)
            self._job = None

    def wait(self) -> object:
        """The process's answer to the job sent; its error is raised here, and so is an
        interrupt while waiting (then :meth:`close`)."""
        return self._child.wait()

    def close(self) -> None:
        if self._job is not None:
            os.close(self._job)
            self._job = None
        self._child.kill()

    def __enter__(self) -> "Drawer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _framed(job: object) -> list:
    """``job`` pickled for the pipe with its large arrays out of band (pickle protocol 5): a
    header of the parts' lengths, the pickle, then each array's own memory, written as it is (the
    figures' digest is not copied into the pickle, which doubled it at the conversion's end)."""
    buffers: list[pickle.PickleBuffer] = []
    data = pickle.dumps(job, protocol=5, buffer_callback=buffers.append)
    parts = [data, *(b.raw() for b in buffers)]
    return [struct.pack(f"<{len(parts) + 1}Q", len(parts), *(memoryview(p).nbytes for p in parts)), *parts]


def _unframed(data: bytearray) -> object:
    """The job of :func:`_framed`, from all the bytes read."""
    (n,) = struct.unpack_from("<Q", data)
    sizes = struct.unpack_from(f"<{n}Q", data, 8)
    view, at, parts = memoryview(data), 8 * (n + 1), []
    for size in sizes:
        parts.append(view[at:at + size])
        at += size
    return pickle.loads(parts[0], buffers=parts[1:])


def _write_all(fd: int, data) -> None:
    view = memoryview(data).cast("B")
    while view:
        view = view[os.write(fd, view):]


def _read_exactly(fd: int, view: memoryview) -> bool:
    """Fill ``view`` from ``fd``; False at the end of the pipe before any byte, an EOFError
    within it."""
    got = 0
    while got < view.nbytes:
        k = os.readv(fd, [view[got:]])
        if not k:
            if got:
                raise EOFError("the pipe closed within a frame")
            return False
        got += k
    return True


class _Fed:
    """In a drawing process: a thread that reads the frames of :meth:`Drawer.feed` from ``fd``
    and calls ``take`` with each array (in a buffer reused from one to the next: ``take`` keeps
    a copy of what it needs), until the job's frame, which :meth:`wait` returns (its bytes, for
    :func:`_unframed`; None if the pipe closed without a job)."""

    def __init__(self, fd: int, take: Callable[[np.ndarray], object]):
        self._fd, self._take = fd, take
        self._job: bytearray | None = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="figures-feed", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            head, buf = bytearray(24), np.empty(0, dtype=np.uint8)
            while _read_exactly(self._fd, memoryview(head)):
                kind, nbytes, ncol = struct.unpack("<3Q", head)
                if kind == _JOB:
                    self._job = bytearray(nbytes)
                    _read_exactly(self._fd, memoryview(self._job))
                    return
                if buf.size < nbytes:
                    buf = np.empty(nbytes, dtype=np.uint8)
                if nbytes:
                    _read_exactly(self._fd, memoryview(buf[:nbytes]))
                self._take(buf[:nbytes].view(np.float64).reshape(-1, ncol))
        except BaseException as e:  # noqa: BLE001 - raised by wait(), in the process's thread
            self._error = e

    def wait(self) -> bytearray | None:
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._job


def _read_all(fd: int) -> bytearray:
    """Everything until the pipe closes (writable: the arrays unpickled from it are too)."""
    chunks = []
    while True:
        data = os.read(fd, 1 << 20)
        if not data:
            return bytearray().join(chunks)
        chunks.append(data)


class _Child:
    """A forked process running ``work()``; :meth:`wait` returns its value or raises its error."""

    def __init__(self, work: Callable[[], object]):
        r, w = os.pipe()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child (its coverage is not collected)
            os.close(r)
            _child_main(work, w, parent)
        os.close(w)
        self.pid, self._fd, self._status = pid, r, None

    def wait(self) -> object:
        chunks = []
        while True:
            ready, _, _ = select.select([self._fd], [], [], POLL_S)  # (an interrupt is raised between polls)
            if ready:
                data = os.read(self._fd, 1 << 20)
                if not data:
                    break
                chunks.append(data)
        os.close(self._fd)
        self._fd = None
        _, self._status = os.waitpid(self.pid, 0)
        if os.WIFSIGNALED(self._status):
            sig = os.WTERMSIG(self._status)
            name = signal.Signals(sig).name if sig in signal.Signals._value2member_map_ else f"signal {sig}"
            raise RuntimeError(f"the process drawing figures was killed by {name}")
        if not chunks:
            raise RuntimeError(f"the process drawing figures failed (exit code {os.WEXITSTATUS(self._status)})")
        try:
            ok, value = pickle.loads(b"".join(chunks))
        except Exception as e:  # noqa: BLE001 - an exception that pickles but does not unpickle
            raise RuntimeError(f"the process drawing figures failed ({type(e).__name__} on its answer)") from None
        if not ok:
            raise value
        if os.WEXITSTATUS(self._status) != 0:
            raise RuntimeError(f"the process drawing figures failed (exit code {os.WEXITSTATUS(self._status)})")
        return value

    def kill(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._status is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            _, self._status = os.waitpid(self.pid, 0)


def _child_main(work: Callable[[], object], w: int, parent: int) -> None:  # pragma: no cover - runs in the child
    """Run ``work``; send ``(True, its value)`` or ``(False, its error)`` pickled through ``w``;
    never return (``os._exit``: no atexit handler, no buffer of the parent's flushed twice)."""
    code = 0
    try:
        for s in _SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        with contextlib.suppress(Exception):
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != parent:  # the parent died before the line above
            os._exit(1)
        data = pickle.dumps((True, work()), protocol=pickle.HIGHEST_PROTOCOL)
    except BaseException as e:  # noqa: BLE001 - everything goes back to the parent
        code = 1
        try:
            data = pickle.dumps((False, e))
        except Exception:  # noqa: BLE001
            data = pickle.dumps((False, RuntimeError(f"{type(e).__name__}: {e}")))
    try:
        with contextlib.suppress(OSError):
            view = memoryview(data)
            while view:
                view = view[os.write(w, view):]
    finally:
        os._exit(code)
