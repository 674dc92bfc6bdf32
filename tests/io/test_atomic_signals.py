"""io.atomic: a temporary and its removal come into being together (signals_held): an interrupt
that arrives while a temporary is made is raised once the code that removes it owns it."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from orthoglide_cam.io import atomic
from orthoglide_cam.io.atomic import atomic_path, signals_held

pytestmark = pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="POSIX signal masks only")


def interrupt() -> None:
    """Ctrl-C to this thread (the main one): a process-directed signal may go to any thread that
    does not block it, and pytest has some (the product's worker threads block it:
    worker_ignores_signals)."""
    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)


def test_a_signal_while_held_is_raised_after_the_block(tmp_path):
    seen = []
    with pytest.raises(KeyboardInterrupt):
        with signals_held():
            interrupt()  # held back: not raised here
            seen.append("after the kill")
    assert seen == ["after the kill"]


def test_an_interrupt_while_the_temporary_is_made_leaves_none(tmp_path, monkeypatch):
    """The interrupt lands just as the temporary exists (inside its creation): held back, it is
    raised inside atomic_path's try, which removes the temporary."""
    made = atomic._create

    def create_then_signal(path):
        tmp = made(path)
        interrupt()
        return tmp

    monkeypatch.setattr(atomic, "_create", create_then_signal)
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "a.csv") as tmp:
            tmp.write_text("never")
    assert os.listdir(tmp_path) == []


def test_an_interrupt_before_a_stack_owns_the_temporaries_leaves_none(tmp_path, monkeypatch):
    """As plots.parallel.write_figures makes its temporaries: several, registered in an ExitStack
    under signals_held; an interrupt during the second's creation leaves none of them."""
    import contextlib

    made, count = atomic._create, []

    def create(path):
        tmp = made(path)
        count.append(tmp)
        if len(count) == 2:
            interrupt()
        return tmp

    monkeypatch.setattr(atomic, "_create", create)
    with pytest.raises(KeyboardInterrupt):
        with contextlib.ExitStack() as stack:
            with signals_held():
                temps = [stack.enter_context(atomic_path(tmp_path / f"{n}.png")) for n in "abcd"]
            assert len(temps) == 4  # (all four made before the interrupt is raised)
    assert len(count) == 4 and os.listdir(tmp_path) == []


def test_the_writers_threads_leave_signals_to_the_main_thread():
    from concurrent.futures import ThreadPoolExecutor

    from orthoglide_cam.io.atomic import worker_ignores_signals

    with ThreadPoolExecutor(1, initializer=worker_ignores_signals) as pool:
        mask = pool.submit(signal.pthread_sigmask, signal.SIG_BLOCK, []).result()
    assert {signal.SIGINT, signal.SIGTERM, signal.SIGHUP} <= set(mask)
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # (this thread's untouched)
