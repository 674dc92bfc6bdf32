"""Every command the README and docs/cli.md show runs as shown (on the samples), so the docs
cannot drift from the program: exit code 0, no traceback, and what the comment says it writes.

The fast tier runs every command with the figures built but not rasterized (:func:`unrasterized`:
each figure of the package is made from the command's table and summary, matplotlib's drawing of
it into pixels or PDF is left out, 3 to 5 s of CPU per set of figures); the slow twin runs them
as a user does, every figure drawn (the figures' drawing itself is tested in tests/plots)."""

from __future__ import annotations

import contextlib
import re
import shlex
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from orthoglide_cam import sample
from orthoglide_cam.cli import cli

ROOT = Path(__file__).resolve().parent.parent
PAGES = ("README.md", "docs/cli.md")
COMMAND = re.compile(r"^\s*(?:\$ )?orthoglide-cam ([a-z].*?)\s*(?:#.*)?$")
#: What the stand-ins of :func:`unrasterized` write for a PNG figure and a PDF report.
STUB_PNG = b"\x89PNG\r\n\x1a\n(not rasterized)"
STUB_PDF = b"%PDF-1.4\n% (not rasterized)\n"


@contextlib.contextmanager
def unrasterized(monkeypatch):
    """Within: every figure is built by the package as it is for a user (the figure builders on
    the table and summary, the report's summary page), but not drawn into pixels or PDF pages:
    a PNG file holds :data:`STUB_PNG`, a report :data:`STUB_PDF`. The files are named, written,
    renamed into place and hashed as always; a forked drawing process inherits the stand-ins."""
    from orthoglide_cam.plots import report

    def figure_png(fig, dpi):
        return STUB_PNG

    def pdf_bytes(figures, table, summary):
        report.figure_summary(table, summary)
        for build in figures.values():
            report._rasterize_dense(build(table, summary))
        return STUB_PDF

    with monkeypatch.context() as m:
        m.setattr(report, "figure_png", figure_png)
        m.setattr(report, "pdf_bytes", pdf_bytes)
        yield


def _commands() -> list[str]:
    out = []
    for page in PAGES:
        for line in (ROOT / page).read_text(encoding="utf-8").splitlines():
            m = COMMAND.match(line)
            if m and not m.group(1).startswith(("COMMAND", "--help")):
                out.append(m.group(1))
    return out


def test_the_docs_show_commands():
    assert len(_commands()) >= 10


def _workdir(d: Path) -> Path:
    """A folder with part.ngc (the paper's linear trajectory), part.nc (the pocket), linear.apt
    (the linear trajectory as CL data) and library/ (two samples)."""
    shutil.copy(sample("paper_linear.ngc"), d / "part.ngc")
    shutil.copy(sample("pocket.ngc"), d / "part.nc")
    shutil.copy(sample("paper_linear.apt"), d / "linear.apt")
    (d / "library").mkdir()
    for name in ("paper_linear.ngc", "paper_circle.ngc"):
        shutil.copy(sample(name), d / "library" / name)
    return d


def _run_every_command(workdir: Path, monkeypatch) -> None:
    monkeypatch.chdir(workdir)
    runner = CliRunner()
    for text in _commands():  # in the order of the docs: convert writes what plot then reads
        args, _, redirect = text.partition(" > ")
        r = runner.invoke(cli, shlex.split(args), catch_exceptions=False)
        assert r.exit_code == 0, f"orthoglide-cam {text}: exit {r.exit_code}\n{r.output}"
        assert "Traceback" not in r.output and "internal error" not in r.output, text
        if redirect:
            Path(redirect.strip()).write_text(r.stdout)
    # out/ holds the mat conversion (which replaced the csv one), and the figures plot drew of it;
    # the last convert (no -o) writes into the working folder
    out = {p.name for p in (workdir / "out").iterdir()}
    assert {"part.mat", "part.summary.json", "part.report.pdf", "part.tip.png"} <= out and "part.csv" not in out
    assert (workdir / "part.csv").exists()
    assert (workdir / "results" / "batch_summary.csv").exists()
    assert (workdir / "my.toml").read_text().startswith("# orthoglide-cam machine description")


def test_every_documented_command_runs(tmp_path, monkeypatch):
    """Every command, its figures built but not rasterized (:func:`unrasterized`)."""
    with unrasterized(monkeypatch):
        _run_every_command(_workdir(tmp_path), monkeypatch)
    assert (tmp_path / "out" / "part.report.pdf").read_bytes() == STUB_PDF
    assert (tmp_path / "out" / "part.tip.png").read_bytes() == STUB_PNG


@pytest.mark.slow  # every figure drawn: about 15 s
def test_every_documented_command_runs_with_its_figures_drawn(tmp_path, monkeypatch):
    _run_every_command(_workdir(tmp_path), monkeypatch)
    assert (tmp_path / "out" / "part.report.pdf").read_bytes().startswith(b"%PDF")
    assert (tmp_path / "out" / "part.report.pdf").stat().st_size > 10_000
