"""A conversion's figures drawn by a process started before the conversion (plots.start_plots):
the same files as one process, and every promise of write_plots: nothing renamed unless all are
drawn, no temporary left, the drawing process's errors raised here, an interrupt here stopping
it before anything more is written, and it reaped on every path."""

from __future__ import annotations

import os
import signal
import sys
import time

import pytest

from orthoglide_cam.plots import report, start_plots, write_plots
from orthoglide_cam.plots.parallel import Drawer

from .conftest import blank_figure

pytestmark = pytest.mark.skipif(not hasattr(os, "fork") or not sys.platform.startswith("linux"),
                                reason="figures fork on Linux only")
ME = os.getpid()


def _gone(pid: int) -> bool:
    """Whether ``pid`` (a child of this process) no longer exists: reaped, not a zombie."""
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


@pytest.mark.xdist_group("reference_pngs")
@pytest.mark.parametrize("parallel", [True, pytest.param(False, marks=pytest.mark.slow)], ids=["two processes", "one"])
def test_the_same_png_files_as_write_plots(tmp_path, synthetic, full_summary, reference_pngs, parallel):
    """The drawing process's PNG files are write_plots' (the fixture), byte for byte. Fast tier:
    the drawing process forking once more, as start_plots makes it (``_fork`` is False only for
    an EarlyPlots made by hand: start_plots forks where it can, or starts none); slow tier: its
    figures all drawn by the one drawing process too."""
    table = synthetic(3000)
    want = reference_pngs  # write_plots(table, full_summary, ..., "p", "png", parallel=False)
    with start_plots("png", parallel=True) as early:
        early._fork = parallel  # (whether the drawing process forks once more)
        got = early.write(table, full_summary, tmp_path / "early", "p")
    assert [p.name for p in got] == [p.name for p in want] == [f"p.{n}.png" for n in report.FIGURES]
    for a, b in zip(want, got):
        assert a.read_bytes() == b.read_bytes()
    assert sorted(os.listdir(tmp_path / "early")) == sorted(p.name for p in want)  # no temporary


@pytest.mark.xdist_group("full_pdf")
def test_the_same_pdf_as_write_plots(tmp_path, synthetic, full_summary, full_pdf):
    table = synthetic(3000)
    (want,), _ = full_pdf  # write_plots(table, full_summary, ..., "part", "pdf")
    with start_plots("pdf", parallel=True) as early:
        (got,) = early.write(table, full_summary, tmp_path / "early", "part")
    assert got.name == want.name == "part.report.pdf"
    assert got.read_bytes() == want.read_bytes()


def test_none_or_no_fork_starts_nothing():
    assert start_plots("none") is None
    assert start_plots("png", parallel=False) is None


def _raise(table, summary=None):
    raise ValueError("drawing failed")


def _blanks(monkeypatch):
    """Every figure a blank page (before the fork: the drawing processes have them): what the
    drawing processes do with an error or a death does not depend on what the figures show."""
    for name in report.FIGURES:
        monkeypatch.setitem(report.FIGURE_BUILDERS, name, blank_figure)


@pytest.mark.parametrize("where", ["tip", "joints"], ids=["in the second drawing process", "in the first"])
def test_an_error_in_either_drawing_process_writes_nothing(tmp_path, synthetic, monkeypatch, where):
    _blanks(monkeypatch)
    monkeypatch.setitem(report.FIGURE_BUILDERS, where, _raise)  # (before the fork: the processes have it)
    with start_plots("png", parallel=True) as early:
        with pytest.raises(ValueError, match="drawing failed"):
            early.write(synthetic(500), None, tmp_path, "p")
    assert os.listdir(tmp_path) == []  # no figure, no temporary


def test_an_error_while_preparing_is_raised_when_drawing(tmp_path, synthetic, monkeypatch):
    def broken(fmt):
        raise ImportError("no matplotlib here")

    monkeypatch.setattr(report, "_prepare", broken)
    with start_plots("png", parallel=True) as early:
        time.sleep(0.2)  # (it has failed and exited: the job meets a closed pipe)
        with pytest.raises(ImportError, match="no matplotlib here"):
            early.write(synthetic(500), None, tmp_path, "p")
    assert os.listdir(tmp_path) == []


def test_a_killed_drawing_process_is_an_error(tmp_path, synthetic, monkeypatch):
    def die(table, summary=None):
        os.kill(os.getpid(), signal.SIGKILL)

    _blanks(monkeypatch)
    monkeypatch.setitem(report.FIGURE_BUILDERS, "joints", die)  # drawn by the first drawing process
    with start_plots("png", parallel=True) as early:
        with pytest.raises(RuntimeError, match="killed by SIGKILL"):
            early.write(synthetic(500), None, tmp_path, "p")
    assert os.listdir(tmp_path) == []


def test_closed_unused_it_is_killed_and_reaped():
    """A conversion that fails (or is interrupted) before its figures: the drawing process, busy
    or waiting for its job, is stopped and reaped; closing twice is harmless."""
    early = start_plots("png", parallel=True)
    pid = early._drawer._child.pid
    early.close()
    assert _gone(pid)
    early.close()


def test_an_interrupt_while_drawing_stops_it_before_anything_is_written(tmp_path, synthetic, monkeypatch):
    def slow(table, summary=None):
        os.kill(os.getpid(), signal.SIGINT)  # ignored in a drawing process (Ctrl-C reaches the group)
        time.sleep(0.6)
        return report.figure_limits(table, summary)

    monkeypatch.setitem(report.FIGURE_BUILDERS, "joints", slow)
    monkeypatch.setitem(report.FIGURE_BUILDERS, "tip", slow)
    early = start_plots("png", parallel=True)
    pid = early._drawer._child.pid
    old = signal.signal(signal.SIGALRM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.3)
        with pytest.raises(KeyboardInterrupt):
            early.write(synthetic(500), None, tmp_path, "p")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        early.close()
    assert _gone(pid)
    time.sleep(1.5)  # the drawing processes, had they lived, would have answered by now
    assert os.listdir(tmp_path) == []


def test_a_drawer_answers_its_job_and_nothing_without_one():
    with Drawer(lambda: None, lambda job: {"x": bytes(job)}) as d:
        assert d.run(3) == {"x": b"\0\0\0"}
    d = Drawer(lambda: None, lambda job: job)
    pid = d._child.pid
    d.close()
    assert _gone(pid)


def test_convert_files_draws_the_same_figures_either_way(tmp_path, monkeypatch):
    """convert_files with its early drawing process and without (where none can be forked).

    Its table (12,100 rows) reaches the drawing process in two pieces (DIGEST_SLICE rows, then
    the rest) and is longer than a digest's block (4 x its bins: binned, not kept whole): the
    drawing process's digest of the rows added (EarlyPlots.add, then send(None)) draws the files
    of the digest made here, as test_the_figures_of_rows_added_are_those_of_their_digest checks
    on the EarlyPlots alone (the slow tier's)."""
    from orthoglide_cam import api
    from orthoglide_cam.plots import TableDigest

    started, added = [], []

    def start_plots(fmt):  # (the EarlyPlots of the conversion, each piece it is sent counted)
        early = report.start_plots(fmt)
        add = early.add
        early.add = lambda rows: (added.append(rows.shape[0]), add(rows))[1]
        started.append(early)
        return early

    monkeypatch.setattr(api, "start_plots", start_plots)
    prog = tmp_path / "part.ngc"
    prog.write_text("G21 G90 G17\nG1 X10 Y0 Z-80 F600\nG1 X20 Y10\nG2 X30 Y0 I5 J-5\nG1 X0 Y0\nM2\n")
    early = api.convert_files(prog, tmp_path / "early", format="npz")
    (drawer,) = started
    assert len(added) >= 2 and drawer.rows == sum(added) == early.summary.samples > 4 * TableDigest().max_bins
    monkeypatch.setattr(api, "start_plots", lambda fmt: None)
    here = api.convert_files(prog, tmp_path / "here", format="npz")
    assert [p.name for p in early.figures] == [p.name for p in here.figures] and len(here.figures) == 4
    for a, b in zip(early.figures, here.figures):
        assert a.read_bytes() == b.read_bytes()
    assert early.summary.outputs == here.summary.outputs  # (the sha256 of every file: the same)


def test_a_drawer_fed_arrays_takes_them_in_order_before_its_job():
    """Drawer(take=...): each fed array reaches ``take`` in the drawing process, whole and in
    order (one larger than the pipe, one fed while it still prepares), before the job."""
    import numpy as np

    seen = []
    arrays = [np.arange(12.0).reshape(3, 4), np.full((70_000, 32), 0.5), np.arange(64.0).reshape(2, 32)]
    with Drawer(lambda: time.sleep(0.3), lambda job: (job, seen), take=lambda a: seen.append(a.copy())) as d:
        for a in arrays:
            d.feed(a)
        d.feed(np.zeros((0, 32)))  # (nothing sent)
        job, got = d.run("the job")
    assert job == "the job" and len(got) == len(arrays)
    for a, b in zip(arrays, got):
        assert a.shape == b.shape and np.array_equal(a, b)


def test_a_drawer_that_failed_while_preparing_ignores_what_it_is_fed():
    import numpy as np

    def broken():
        raise ImportError("no matplotlib here")

    with Drawer(broken, lambda job: job, take=lambda a: None) as d:
        time.sleep(0.2)  # (it has failed and exited: the arrays meet a closed pipe)
        for _ in range(3):
            d.feed(np.ones((50_000, 32)))
        with pytest.raises(ImportError, match="no matplotlib here"):
            d.run("the job")


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["png", "pdf"])
def test_the_figures_of_rows_added_are_those_of_their_digest(tmp_path, synthetic, full_summary, fmt):
    """EarlyPlots.add, chunk by chunk, then send(None): the drawing process draws its digest of
    the rows added, the same files as write_plots of the digest made here. (The fast tier's:
    test_convert_files_draws_the_same_figures_either_way, whose conversion does just that, in
    two pieces of a table the digest bins, the PNG files.)"""
    from orthoglide_cam.plots import TableDigest

    rows = synthetic(30_000).contract.data
    here = TableDigest()
    here.add(rows)
    want = write_plots(here.take(), full_summary, tmp_path / "here", "p", fmt, parallel=False)
    with start_plots(fmt, parallel=True) as early:
        for a in range(0, rows.shape[0], 7_000):
            early.add(rows[a:a + 7_000])
        assert early.rows == rows.shape[0]
        early.send(None, full_summary)
        got = early.finish(tmp_path / "early", "p")
    assert [p.name for p in got] == [p.name for p in want]
    for a, b in zip(want, got):
        assert a.read_bytes() == b.read_bytes()
