"""Figures drawn in two processes (plots.parallel): the same files, and every promise of one process:
nothing renamed unless all are drawn, no temporary left, the child's errors raised here, an
interrupt here stopping the child before anything more is written."""

from __future__ import annotations

import os
import signal
import sys
import time

import pytest

from orthoglide_cam.plots import write_plots
from orthoglide_cam.plots.parallel import can_fork, split
from orthoglide_cam.plots.report import FIGURE_BUILDERS

from .conftest import blank_figure

pytestmark = pytest.mark.skipif(not hasattr(os, "fork") or not sys.platform.startswith("linux"),
                                reason="figures fork on Linux only")
ME = os.getpid()


def test_split_by_cost():
    # costs tip 2.5, limits 2.5, path 2.3, joints 2.1, the costliest first to the lighter share
    # (the child's on a tie): tip -> child (2.5), limits -> here (2.5), path -> child (4.8),
    # joints -> here (4.6)
    assert split(["tip", "joints", "limits", "path"]) == (["tip", "path"], ["joints", "limits"])
    assert split(["limits"]) == (["limits"], [])


def test_only_from_the_main_thread_of_a_process_of_its_own():
    import threading

    got = []
    th = threading.Thread(target=lambda: got.append(can_fork()))
    th.start()
    th.join()
    assert got == [False]


@pytest.mark.xdist_group("reference_pngs")
def test_the_same_files_as_one_process(tmp_path, synthetic, full_summary, reference_pngs):
    table = synthetic(3000)
    one = reference_pngs  # write_plots(table, full_summary, ..., "p", "png", parallel=False)
    two = write_plots(table, full_summary, tmp_path / "two", "p", "png", parallel=True)
    assert [p.name for p in one] == [p.name for p in two] == [f"p.{n}.png" for n in FIGURE_BUILDERS]
    for a, b in zip(one, two):
        assert a.read_bytes() == b.read_bytes()


#: The figures' names, each a blank page: what two processes do with the files and with an
#: error or a signal does not depend on what the figures show (the same names: the same split)
BLANKS = {n: blank_figure for n in FIGURE_BUILDERS}


def _failing_in(where: str, how, base=FIGURE_BUILDERS):
    """The figures of ``base``, "tip" (drawn by the child: see test_split_by_cost) or "joints"
    (drawn here) replaced by one that calls ``how()`` first."""

    def build(table, summary=None):
        how()
        return base[where](table, summary)

    return {**base, where: build}


def _raise():
    raise ValueError("drawing failed")


@pytest.mark.parametrize("where", ["tip", "joints"], ids=["in the child", "here"])
def test_an_error_anywhere_writes_nothing(tmp_path, synthetic, where):
    with pytest.raises(ValueError, match="drawing failed"):
        write_plots(synthetic(500), None, tmp_path, "p", "png", figures=_failing_in(where, _raise, BLANKS),
                    parallel=True)
    assert os.listdir(tmp_path) == []  # no figure, no temporary


def test_a_killed_child_is_an_error(tmp_path, synthetic):
    def die():
        if os.getpid() != ME:
            os.kill(os.getpid(), signal.SIGKILL)

    with pytest.raises(RuntimeError, match="killed by SIGKILL"):
        write_plots(synthetic(500), None, tmp_path, "p", "png", figures=_failing_in("tip", die, BLANKS),
                    parallel=True)
    assert os.listdir(tmp_path) == []


def test_the_child_ignores_interrupts_and_this_process_stops_it(tmp_path, synthetic):
    """Ctrl-C reaches the whole process group: the child ignores it; this process's interrupt
    kills the child before the temporaries are removed, so nothing appears afterwards."""

    def slow():
        if os.getpid() != ME:
            os.kill(os.getpid(), signal.SIGINT)  # ignored in the child
            time.sleep(0.6)

    def interrupted():
        time.sleep(0.1)
        raise KeyboardInterrupt

    figures = {**_failing_in("tip", slow), "joints": _failing_in("joints", interrupted)["joints"]}
    with pytest.raises(KeyboardInterrupt):
        write_plots(synthetic(500), None, tmp_path, "p", "png", figures=figures, parallel=True)
    time.sleep(1.5)  # the child, had it lived, would have written its figures by now
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("signum", [pytest.param(signal.SIGTERM, marks=pytest.mark.slow), signal.SIGINT],
                         ids=["SIGTERM", "SIGINT to the group"])
def test_a_signal_while_drawing_leaves_no_figure(tmp_path, synthetic, signum):
    """``orthoglide-cam plot``, signalled once its figures' temporaries exist (all are made before
    any figure is drawn): the exit code of the signal, and no figure nor temporary left. Fast
    tier: Ctrl-C to the group (both processes get it, the child ignores it); SIGTERM to the
    command alone in the slow tier (its exit code is tests/cli/test_signals.py's, this process
    stopping the child on an interrupt test_the_child_ignores_interrupts_and_this_process_stops_it)."""
    import subprocess

    from orthoglide_cam.io import open_table_writer

    with open_table_writer(tmp_path / "part.npz", "npz") as w:
        w.write(synthetic(20_000))
    out = tmp_path / "figs"
    proc = subprocess.Popen([sys.executable, "-m", "orthoglide_cam", "plot", str(tmp_path / "part.npz"), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 60
    while not (out.is_dir() and any(n.endswith(".tmp") for n in os.listdir(out))):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.005)
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signum)  # as Ctrl-C: the child drawing figures gets it too
    else:
        proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    time.sleep(0.5)  # (a child left running would write now)
    left = sorted(os.listdir(out))
    # none, or (a signal that arrived only after the last rename, on a busy machine) all four: never
    # some of them, never a temporary
    assert left == [] or left == sorted(f"part.{n}.png" for n in ("joints", "limits", "path", "tip")), left


def test_a_job_goes_to_the_drawer_with_its_arrays_out_of_band():
    """The job's contiguous arrays are written to the pipe as they are (no copy in a pickle),
    and come back equal and writable; other objects ride in the pickle."""
    import pickle

    import numpy as np

    from orthoglide_cam.plots.parallel import _framed, _unframed

    a = np.arange(100_000, dtype=np.float64).reshape(-1, 4)
    job = (a, {"k": [1, 2.5, "x"]}, a[:, 1])  # (a column: not contiguous, in the pickle)
    parts = _framed(job)
    assert len(parts) == 3 and memoryview(parts[2]).nbytes == a.nbytes and len(parts[1]) < a[:, 1].nbytes + 1000
    got = _unframed(bytearray().join(bytes(memoryview(p).cast("B")) for p in parts))
    assert np.array_equal(got[0], a) and got[1] == job[1] and np.array_equal(got[2], a[:, 1])
    got[0][0, 0] = -1.0  # writable
    assert pickle.loads(parts[1], buffers=[parts[2]])[0][0, 0] == 0.0
