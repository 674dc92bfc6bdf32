"""The report and the files: the summary page, PNG files or one PDF, and plotting a table file.

:func:`write_plots` draws every figure of :data:`FIGURES` and writes each as ``STEM.NAME.png``
or all of them, after the summary page (:func:`figure_summary`), as one ``STEM.report.pdf``;
every file is written to a temporary and renamed into place. :func:`plot_table` reads a table
file and its summary and plots them beside it.
"""

from __future__ import annotations

import contextlib
import io
import os
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Mapping

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

from ..io import atomic_path, read_summary, read_table
from ..io.outputs import figure_name
from ..machine import JOINT_NAMES
from .digest import TableDigest
from .draw import (
    AT_REST_SHARE, JOINT_LABELS, TableLike, column, fmt_g, joint_ratios, line_name, machine_limits, new_figure, prebuild,
)
from .figures import figure_joints, figure_tip, joints_layout, tip_layout
from .limits_figure import figure_limits, limits_layout
from .parallel import Drawer, can_fork, render_split, write_figures
from .path_figure import figure_path, path_layout
from .png import figure_png

__all__ = ["figure_summary", "write_plots", "plot_table", "start_plots", "EarlyPlots", "FIGURES", "FIGURE_BUILDERS"]

#: The figures by name, in the order of files and report pages: each draws a table and a summary.
FIGURE_BUILDERS: Mapping[str, Callable[[TableLike, Mapping | None], "Figure"]] = {
    "tip": figure_tip, "joints": figure_joints, "limits": figure_limits, "path": figure_path,
}  # fmt: skip
#: The names of the figures, in the order of files and report pages.
FIGURES = tuple(FIGURE_BUILDERS)
#: Each figure's layout without data (:func:`.draw.layout`), which a drawing process makes ahead.
LAYOUTS = {"tip": tip_layout, "joints": joints_layout, "limits": limits_layout, "path": path_layout}
#: Resolution of the PNG files [dpi]: 1400 x 900 pixels.
PNG_DPI = 100
#: In the PDF, a curve or collection of more points than this is drawn as an image (the vector
#: form of thousands of points is slow to write and to view, and no sharper at print size).
RASTER_POINTS = 500
#: Lines of warnings and violations that fit on the report's first page.
SUMMARY_MAX_LINES = 38


def _overview_lines(table: TableLike, summary: Mapping | None) -> list[str]:
    s = dict(summary or {})
    t = column(table, "t_s")
    out = []

    def row(k, v):
        out.append(f"{k:<17}{v}")

    prog = str(s.get("program") or "(unknown)")
    row("program", prog if len(prog) <= 44 else "…" + prog[-43:])
    if "planner" in s:
        row("planner", s["planner"])
    if "feasible" in s:
        row("verdict", "feasible" if s["feasible"] else "INFEASIBLE (violations: right)")
    ct = s.get("cycle_time_s", float(t[-1] - t[0]) if t.size else None)
    if ct is not None:
        row("cycle time", f"{ct:.3f} s" + (f"  ({ct / 60:.1f} min)" if ct >= 120 else ""))
    n = s.get("samples", t.size)
    rate = s.get("rate_hz")
    row("samples", f"{n}" + (f" at {rate:g} Hz" if rate else ""))
    if s.get("speed_scale") not in (None, 1, 1.0):
        row("speed scale K", f"{s['speed_scale']:g}")
    if s.get("path_length_m") is not None:
        row("path length", f"{s['path_length_m'] * 1e3:.2f} mm")
    if "blends" in s or "slowed_corners" in s:
        row("corner blends", f"{s.get('blends', '?')}  (slowed: {s.get('slowed_corners', '?')})")
    fa = s.get("feed_adherence", "missing")
    if fa != "missing":
        row("feed adherence", "n/a (no cutting move)" if fa is None else f"{100 * fa:.1f} % of the cut at feed")
    out.append("")
    out.append("peak share of the joint limits")
    out.append("(G-code line of the peak)")
    pr = s.get("peak_ratio")
    if not isinstance(pr, Mapping):  # computed from the table
        lim = machine_limits(summary)
        rv, ra = joint_ratios(table, lim)
        line = np.asarray(table["line"])
        pr = {}
        for j in JOINT_NAMES:
            if not rv[j].size:
                continue
            iv, ia = int(np.argmax(rv[j])), int(np.argmax(ra[j]))
            pr[j] = dict(speed=float(rv[j][iv]), speed_line=int(line[iv]), acceleration=float(ra[j][ia]),
                         acceleration_line=int(line[ia]))
    out.append(f"  {'joint':<7}{'speed':>8}  {'line':<16}{'accel.':>7}  {'line':<16}")
    for j in JOINT_NAMES:
        d = pr.get(j, {}) if isinstance(pr, Mapping) else {}
        if not isinstance(d, Mapping):
            d = {}
        sp, ac = d.get("speed"), d.get("acceleration")
        if sp is not None and ac is not None and sp <= AT_REST_SHARE and ac <= AT_REST_SHARE:
            out.append(f"  {JOINT_LABELS[j]:<7}does not move")
            continue
        cells = []
        for v, ln in ((sp, d.get("speed_line")), (ac, d.get("acceleration_line"))):
            cells.append(("" if v is None else f"{100 * v:.1f} %", "" if ln is None else line_name(ln)))
        out.append(f"  {JOINT_LABELS[j]:<7}{cells[0][0]:>8}  {cells[0][1]:<16}{cells[1][0]:>7}  {cells[1][1]:<16}")
    return out


def _issue_lines(summary: Mapping | None, max_lines: int = SUMMARY_MAX_LINES, width: int = 72) -> list[str]:
    s = dict(summary or {})
    warnings = [str(w) for w in (s.get("warnings") or [])]
    viol = list(s.get("violations") or [])
    nv = s.get("violating_samples")
    out = [f"warnings ({len(warnings)})"]
    wl: list[str] = []
    for i, w in enumerate(warnings):
        piece = textwrap.wrap(w, width - 4) or [""]
        if len(wl) + len(piece) > max_lines // 3:
            wl.append(f"  … and {len(warnings) - i} more (see the summary JSON)")
            break
        wl += ["  - " + piece[0]] + ["    " + x for x in piece[1:]]
    out += wl or ["  none"]
    out.append("")
    out.append(f"violations ({len(viol)} recorded" + (f", {nv} violating samples)" if nv else ")"))
    room = max_lines - len(out) - 1
    for i, v in enumerate(viol):
        if i >= room:
            out.append(f"  … and {len(viol) - i} more (see the summary JSON)")
            break
        if isinstance(v, Mapping):
            val, limv, u = v.get("value"), v.get("limit"), v.get("unit", "")
            tt = v.get("time_s")
            out.append(f"  {line_name(v.get('line'))}: {v.get('quantity', '?')} {'' if val is None else fmt_g(val)}"
                       f" {u} > {'' if limv is None else fmt_g(limv)} {u}" + ("" if tt is None else f" at {tt:.3f} s"))
        else:
            out.append(f"  {v}")
    if not viol:
        out.append("  none: every sample is within the machine's limits")
    return out


def figure_summary(table: TableLike, summary: Mapping | None = None):
    """A text page: program, verdict, cycle time, peak ratios, feed adherence, warnings, violations."""
    fig = new_figure((11.69, 8.27))  # A4 landscape
    bad = isinstance(summary, Mapping) and summary.get("feasible") is False
    fig.text(0.04, 0.95, "orthoglide-cam report" + (" — INFEASIBLE" if bad else ""), fontsize=18, fontweight="bold",
             va="top", color="#d62728" if bad else "k")
    fig.text(0.04, 0.88, "\n".join(_overview_lines(table, summary)), fontsize=10, family="monospace", va="top",
             linespacing=1.4)
    fig.text(0.47, 0.88, "\n".join(_issue_lines(summary)), fontsize=9, family="monospace", va="top",
             linespacing=1.35)
    fig.text(0.04, 0.03, "Pages: 2 tool tip vs time · 3 joints vs time · 4 share of the joint limits · "
             "5 tool path coloured by feed.  Units: SI unless an axis says otherwise.", fontsize=8, color="0.35")
    return fig


def _rasterize_dense(fig: "Figure") -> "Figure":
    """Mark the figure's dense curves, bands and path collections to be drawn as images in a PDF."""
    for ax in fig.axes:
        if ax.name == "3d":  # (mplot3d rasterizes the axes whole, not its artists)
            ax.set_rasterized(True)
            continue
        for a in (*ax.lines, *ax.collections):
            try:
                n = len(a.get_xdata()) if hasattr(a, "get_xdata") else sum(len(p.vertices) for p in a.get_paths())
            except (TypeError, AttributeError):
                n = 0
            if n > RASTER_POINTS or len(getattr(a, "get_offsets", lambda: ())()) > RASTER_POINTS:
                a.set_rasterized(True)
    return fig


def write_plots(table: TableLike, summary: Mapping | None, out_dir: str | os.PathLike, stem: str,
                fmt: str = "png", *, figures: Mapping[str, Callable] | None = None,
                parallel: bool | None = None, drawn_by: "EarlyPlots | None" = None) -> list[Path]:
    """Draw every figure of a table and write it into ``out_dir``; returns the paths written.

    ``fmt="png"``: STEM.tip.png, STEM.joints.png, STEM.limits.png, STEM.path.png. ``fmt="pdf"``:
    one STEM.report.pdf, a summary page then the four figures. ``"none"`` writes nothing.
    ``figures``: the figures to draw, name -> ``builder(table, summary)`` returning a Figure
    (default :data:`FIGURE_BUILDERS`). Each file is written to a temporary and renamed into
    place once every figure is drawn (no partial file, and no figure at all, on error).
    ``parallel`` (PNG): None, draw part of the figures in a forked process where that is safe and
    useful (:func:`.parallel.can_fork`); False, here only; True, fork where the platform can.
    ``drawn_by``: the process of :func:`start_plots` the table and summary were sent to
    (:meth:`EarlyPlots.send`): its files are written (``fmt`` is its, ``figures`` all of them).
    """
    if drawn_by is not None:
        return drawn_by.finish(out_dir, stem)
    if fmt == "none":
        return []
    if fmt not in ("png", "pdf"):
        raise ValueError(f"unknown plot format {fmt!r}; expected png, pdf or none")
    figures = FIGURE_BUILDERS if figures is None else figures
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if fmt == "png":
        # matplotlib imported before the figures are shared out, so that a forked process has it
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
        from matplotlib.figure import Figure  # noqa: F401

        def draw(name: str, tmp: Path) -> None:
            tmp.write_bytes(png_bytes(figures[name], table, summary))

        return write_figures(list(figures), {n: out_dir / figure_name(stem, n, "png") for n in figures}, draw,
                             parallel=parallel)
    path = out_dir / figure_name(stem, "", "pdf")
    with atomic_path(path) as tmp:
        tmp.write_bytes(pdf_bytes(figures, table, summary))
    return [path]


def png_bytes(build: Callable[[TableLike, Mapping | None], "Figure"], table: TableLike, summary: Mapping | None) -> bytes:
    """One figure as the bytes of its PNG file (1400 x 900 pixels at :data:`PNG_DPI`; RGB, deflated
    at :data:`.png.ZLIB_LEVEL` by zlib-ng: :mod:`.png`)."""
    return figure_png(build(table, summary), PNG_DPI)


def pdf_bytes(figures: Mapping[str, Callable], table: TableLike, summary: Mapping | None) -> bytes:
    """The report as the bytes of its PDF file: the summary page, then one page per figure."""
    from matplotlib.backends.backend_pdf import PdfPages  # (imported when first drawn: see draw.new_figure)

    buf = io.BytesIO()
    with PdfPages(buf, metadata={"Creator": "orthoglide-cam", "Producer": None, "CreationDate": None}) as pdf:
        pdf.savefig(figure_summary(table, summary))
        for build in figures.values():
            pdf.savefig(_rasterize_dense(build(table, summary)), dpi=PNG_DPI)
    return buf.getvalue()


def _prepare(fmt: str) -> None:
    """What a process that will draw can do before it has the data: import matplotlib and the
    modules the figures use, and make the figures' layouts with their ticks (:data:`LAYOUTS`,
    :func:`.draw.prebuild`: a fifth of their drawing, off the wait for them; a small figure drawn
    too, to load the fonts and build the mathtext parser, was measured to save no time)."""
    from matplotlib import colormaps  # noqa: F401
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    from matplotlib.collections import LineCollection  # noqa: F401
    from matplotlib.figure import Figure  # noqa: F401
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401

    if fmt == "pdf":
        from matplotlib.backends.backend_pdf import PdfPages  # noqa: F401
    prebuild(LAYOUTS)


def _render(job: tuple) -> dict[str, bytes]:
    """In a drawing process: the files' bytes of ``(fmt, table, summary, fork)``, by figure name."""
    fmt, table, summary, fork = job
    if fmt == "pdf":
        return {"report": pdf_bytes(FIGURE_BUILDERS, table, summary)}
    return render_split(list(FIGURES), lambda n: png_bytes(FIGURE_BUILDERS[n], table, summary), fork=fork)


class EarlyPlots:
    """The figures of a conversion, drawn by a process started before the conversion ran
    (:func:`start_plots`): :meth:`write` once the table is known; :meth:`close` on every path.

    Or :meth:`add` the table's chunks as they are made, then :meth:`send` None for the table: the
    process digests them (:class:`TableDigest`, in a thread of its own while it imports
    matplotlib) and draws the figures of its digest, which this process never holds."""

    def __init__(self, fmt: str, parallel: bool | None):
        self.fmt = fmt
        self.rows = 0  #: rows sent with :meth:`add`
        self._fork = can_fork() if parallel is None else bool(parallel)
        self._digest = TableDigest()  # (the drawing process's copy takes the rows added)
        self._drawer = Drawer(lambda: _prepare(fmt), self._render, take=self._digest.add)

    def add(self, rows: np.ndarray) -> None:
        """Send the table's next rows (n, 32) to the drawing process's digest."""
        self._drawer.feed(rows)
        self.rows += rows.shape[0]

    def _render(self, job: tuple) -> dict[str, bytes]:
        fmt, table, summary, fork = job
        if table is None:  # (in the drawing process: the digest of the rows added)
            table = self._digest.take()
        return _render((fmt, table, summary, fork))

    def write(self, table: TableLike, summary: Mapping | None, out_dir: str | os.PathLike, stem: str) -> list[Path]:
        """What :func:`write_plots` writes, byte for byte: :meth:`send` then :meth:`finish`."""
        self.send(table, summary)
        return self.finish(out_dir, stem)

    def send(self, table: TableLike | None, summary: Mapping | None) -> None:
        """Hand the table (a Table or other picklable TableLike; None: the digest of the rows
        sent with :meth:`add`) and the summary to the drawing process; this one is free until
        :meth:`finish`."""
        self._drawer.send((self.fmt, table, summary, self._fork))

    def finish(self, out_dir: str | os.PathLike, stem: str) -> list[Path]:
        """Wait for the files' bytes and write them into ``out_dir``, each renamed into place only
        once all are drawn and written (on any error or interrupt: none, and no temporary left)."""
        data = self._drawer.wait()
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        names = list(FIGURES) if self.fmt == "png" else ["report"]
        targets = {n: out_dir / figure_name(stem, "" if self.fmt == "pdf" else n, self.fmt) for n in names}
        with contextlib.ExitStack() as stack:  # (on error: every temporary removed, no file renamed)
            for n in names:
                stack.enter_context(atomic_path(targets[n])).write_bytes(data[n])
        return [targets[n] for n in names]

    def close(self) -> None:
        self._drawer.close()

    def __enter__(self) -> "EarlyPlots":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def start_plots(fmt: str, *, parallel: bool | None = None) -> EarlyPlots | None:
    """Start drawing the figures of a conversion about to run: a process forked now imports and
    warms matplotlib while the conversion runs (on a machine of two CPUs or more, it is then
    free); None where no process can be forked here (:func:`.parallel.can_fork`) or ``fmt`` is
    "none": :func:`write_plots` then draws them afterwards, here."""
    if fmt not in ("png", "pdf"):
        return None
    if not (can_fork() if parallel is None else parallel and hasattr(os, "fork")):
        return None
    return EarlyPlots(fmt, parallel)


def plot_table(table: str | os.PathLike, out_dir: str | os.PathLike | None = None, fmt: str = "png",
               summary: Mapping | None = None) -> list[Path]:
    """Read a table (csv/npz/mat) and its summary, if any, and write its figures beside it.

    Backs ``orthoglide-cam plot TABLE``: ``out_dir`` defaults to the table's folder.
    """
    p = Path(table)
    rows = read_table(p)
    if summary is None:
        summary = read_summary(p)
    return write_plots(rows, summary, p.parent if out_dir is None else out_dir, p.stem, fmt)
