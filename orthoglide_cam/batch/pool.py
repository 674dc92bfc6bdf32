"""Programs on local worker processes, each worker watched by the batch.

Not ``concurrent.futures``: there, one worker that dies (``kill -9``, the kernel's OOM killer)
breaks the whole pool and every program still to run fails with it. Here each worker runs one
program at a time and the batch knows which, so:

- a worker that dies fails only its own program, "worker killed by SIGKILL" (the signal, or
  "worker exited with code N"); its temporaries are removed, and the programs after it run on a
  fresh worker;
- with ``timeout_s``, a program running longer than that (wall clock) fails with "timed out
  after S s": its worker is killed and replaced, the others go on;
- when the batch is interrupted (KeyboardInterrupt: Ctrl-C, or SIGTERM/SIGHUP as the command line
  turns them into one), every worker is killed at once, the temporaries of the programs they
  were converting are removed, and the interrupt goes on up: no worker outlives the batch.

Workers ignore SIGINT (a terminal's Ctrl-C reaches the whole process group: the batch decides)
and, on Linux, die with the batch if it is killed outright (``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait

from ..api import check, sample
from .jobs import Job, convert_one, death_message, failed_run, remove_leftovers
from .results import ProgramResult

__all__ = ["run_pool"]

#: The signals blocked while a worker starts, so that none reaches it before it set its own.
_STARTUP_SIGNALS = {s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None}
_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """Linux: have the kernel kill this process when its parent ends (best effort elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def _warm_up() -> None:
    """Load the compiled planner once in the batch's process (about 1 s), so that every worker
    forked from it starts warm and a program's time (--timeout) is its own, not the loading's."""
    with contextlib.suppress(Exception):
        check(sample("paper_linear.ngc"))


def _serve(conn, parent: int) -> None:
    """A worker: convert the jobs received, send back each result; end at None or EOF."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in _STARTUP_SIGNALS - {signal.SIGINT}:
        signal.signal(s, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STARTUP_SIGNALS)
    _die_with_parent()
    if os.getppid() != parent:  # the batch ended before the line above
        return
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            res = convert_one(job)
        except BaseException as e:  # noqa: BLE001 - (convert_one raises nothing; SystemExit, a bug)
            res = failed_run(job, f"{type(e).__name__}: {e}")
        conn.send(res)


class _Worker:
    """One worker process, its end of the pipe, and the job it runs (None: idle)."""

    def __init__(self, ctx):
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_serve, args=(child, os.getpid()), daemon=True)
        self.index: int | None = None
        self.started = 0.0
        old = signal.pthread_sigmask(signal.SIG_BLOCK, _STARTUP_SIGNALS)
        try:
            self.proc.start()
        finally:
            child.close()
            signal.pthread_sigmask(signal.SIG_SETMASK, old)

    def give(self, index: int, job: Job) -> bool:
        """Send a job; False if the worker is gone."""
        self.index, self.started = index, time.monotonic()
        try:
            self.conn.send(job)
        except (BrokenPipeError, OSError):
            self.index = None
            return False
        return True

    def result(self) -> ProgramResult | None:
        """The job's result if the worker sent it, None if it died without."""
        try:
            if self.conn.poll():
                return self.conn.recv()
        except (EOFError, OSError):
            pass
        return None

    def kill(self) -> None:
        """Kill the worker (SIGKILL) and wait for its end."""
        if self.proc.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.join()
        self.conn.close()

    def stop(self, wait_s: float = 1.0) -> None:
        """Ask an idle worker to end; killed if it does not within ``wait_s``."""
        with contextlib.suppress(OSError):
            self.conn.send(None)
        self.proc.join(wait_s)
        self.kill()


def run_pool(jobs: Sequence[Job], workers: int, done: Callable[[int, ProgramResult], None], *,
             timeout_s: float | None = None, context=None) -> None:
    """Run the jobs on ``workers`` watched worker processes; ``done(i, result)`` as each ends.

    A job whose worker dies or that runs over ``timeout_s`` ends with an error result (and no
    temporary file of it left); the others go on. On an interrupt (any exception from waiting or
    from ``done``), every worker is killed, the temporaries of the jobs they ran are removed,
    and the exception is re-raised.
    """
    ctx = context or multiprocessing.get_context()
    if ctx.get_start_method() == "fork":
        _warm_up()
    queue = deque(range(len(jobs)))
    pool: list[_Worker] = []

    def lost(w: _Worker, message: str) -> None:
        i = w.index
        w.kill()
        pool.remove(w)
        remove_leftovers(jobs[i], outputs=True)
        done(i, failed_run(jobs[i], message))

    try:
        while True:
            idle = [w for w in pool if w.index is None]
            while queue and (idle or len(pool) < workers):
                w = idle.pop() if idle else None
                if w is None:
                    w = _Worker(ctx)
                    pool.append(w)
                if not w.give(queue[0], jobs[queue[0]]):
                    w.kill()
                    pool.remove(w)
                    continue
                queue.popleft()
            busy = [w for w in pool if w.index is not None]
            if not busy:
                break
            timeout = None
            if timeout_s is not None:
                timeout = max(0.0, min(w.started for w in busy) + timeout_s - time.monotonic())
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy], timeout))
            now = time.monotonic()
            for w in busy:
                if w.conn in ready or w.proc.sentinel in ready:
                    res = w.result()
                    if res is None:
                        w.proc.join()
                        lost(w, death_message(w.proc.exitcode))
                    else:
                        i, w.index = w.index, None
                        done(i, res)
                elif timeout_s is not None and now - w.started >= timeout_s:
                    lost(w, f"timed out after {timeout_s:g} s")
    except BaseException:
        for w in list(pool):
            i = w.index
            w.kill()
            if i is not None:
                remove_leftovers(jobs[i])
        pool.clear()
        raise
    finally:
        for w in pool:
            w.stop()
