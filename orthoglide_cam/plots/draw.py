"""What every figure shares: the limits it draws, the layout and style, and small drawing helpers.

The figures take the table as a :class:`~orthoglide_cam.table.Table` (or anything indexable by
column name) and the summary as a Mapping (the summary's JSON form), or None. The limits drawn are
the machine's of ``summary["machine"]`` (the TOML layout; keys missing or unusable there keep the
default machine's), at speed scale 1.

Only matplotlib's object API is used (a ``Figure`` on an Agg canvas): no pyplot, no global state,
no display. Figures are laid out by hand (fixed margins, legends above their panel, never on the
data): matplotlib's constrained layout and its "best" legend place cost a second per figure.

>>> lim = machine_limits({"machine": {"joints": {"prismatic_accel_max_m_s2": 10.0}}})
>>> lim.joint_name_accel("rho2"), lim.joint_name_accel("theta1"), fmt_limit([-3.27, 3.27])
(10.0, 270.0, '±3.27')
>>> line_name(0), line_name(12)
('approach/return', 'line 12')
"""

from __future__ import annotations

import math
import weakref
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Mapping, TypeVar, Union

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

from ..limits import Limits
from ..machine import JOINT_NAMES, Machine, default_machine, machine_from_dict
from ..run import line_name  # (the figures name lines as the terminal does)
from ..table import Table
from .digest import decimate_indices

__all__ = [
    "TableLike", "machine_of", "machine_limits", "new_figure", "grid", "figure_title", "infeasible",
    "plot_line", "plot_band", "limit_lines", "off_scale", "fmt_limit", "fmt_g", "extent", "style_axes",
    "legend_above", "grid_and_labels", "column", "joint_ratios", "line_name", "tip_speed_mm_s", "rapid_mask",
    "layout", "prebuild", "panels",
]  # fmt: skip

#: A table the figures can draw: a Table, or any mapping of column names to 1-D arrays.
TableLike = Union[Table, Mapping[str, np.ndarray]]

#: Figure size [in] (1400 x 900 pixels at the PNG files' 100 dpi).
FIG_SIZE_IN = (14.0, 9.0)
#: A limit further than this multiple of the data's extent is named in the panel, not drawn, so
#: that the curves are not squashed flat against the axis (unless the program breaks it).
LIMIT_VIEW_FACTOR = 2.5
#: Points of a drawn curve: a panel is at most ~800 pixels wide, each bin keeps its min and max.
LINE_POINTS = 1600
#: Bins of an envelope band (a dense series drawn as its min-max band per bin).
BAND_BINS = 700
#: A program line whose peak speed exceeds this multiple of the median speed of the program's
#: samples is a rapid-like move, drawn apart from the cutting feeds (like line 0, approach/return).
RAPID_FACTOR = 3.0
#: A joint whose peak share is below this "does not move".
AT_REST_SHARE = 1e-6
JOINT_LABELS = {"theta1": "θ1", "theta2": "θ2", "rho1": "ρ1", "rho2": "ρ2", "rho3": "ρ3"}
JOINT_COLOURS = {"theta1": "C0", "theta2": "C1", "rho1": "C2", "rho2": "C3", "rho3": "C4"}
AXIS_COLOURS = {"x": "C0", "y": "C1", "z": "C2", "alpha": "C3", "beta": "C4"}
RED = "#d62728"
LIMIT_STYLE = dict(color=RED, linestyle="--", linewidth=1.2)
RAPID_COLOUR = "0.6"
#: Most intervals between ticks along the time axis and up a panel; the steps they may take.
X_TICKS, Y_TICKS, TICK_STEPS = 8, 5, (1, 2, 2.5, 5, 10)
#: Ticks made ahead on an axis of matplotlib's own locator (at most 10 in view, one beyond each end).
AUTO_TICKS = 12
#: Figure layouts made ahead of their data (:func:`prebuild`), by name.
_READY: dict[str, list] = {}
#: The tick label size each axes was given by :func:`grid_and_labels` (kept while the axes live).
_LABELSIZE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_T = TypeVar("_T")


def machine_of(summary: Mapping | None) -> Machine:
    """The machine of ``summary["machine"]`` (TOML layout) over the default machine."""
    m = summary.get("machine") if isinstance(summary, Mapping) else None
    return default_machine() if m is None else machine_from_dict(m, "<summary>", lenient=True)


def machine_limits(summary: Mapping | None) -> Limits:
    """The limits of ``summary["machine"]`` (TOML layout) over the default machine, speed scale 1."""
    return Limits.from_machine(machine_of(summary))


def new_figure(size: tuple[float, float] = FIG_SIZE_IN) -> "Figure":
    """An empty figure on its own Agg canvas (laid out by hand: see :func:`grid`)."""
    # matplotlib is imported when a figure is first drawn: importing it takes most of a second,
    # which every command would pay otherwise
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def layout(name: str, make: Callable[[], _T]) -> _T:
    """The layout of a figure (a new figure and its axes, styled, without data: ``make()``), or
    the one :func:`prebuild` made ahead under ``name``: the same objects, made earlier."""
    ready = _READY.get(name)
    return ready.pop() if ready else make()


def prebuild(makes: Mapping[str, Callable[[], tuple]]) -> None:
    """Make one layout of each figure ahead, for :func:`layout` (a drawing process, while the
    conversion runs, before it has the data): ``makes[name]()`` returns the figure first, and
    each of its axes is given the ticks it may draw (each tick three lines and two texts, made
    at the first draw otherwise: a quarter of a figure's building and first draw)."""
    for name, make in makes.items():
        made = make()
        for ax in made[0].axes:
            for axis in (getattr(ax, n) for n in ("xaxis", "yaxis", "zaxis") if hasattr(ax, n)):
                nbins = getattr(axis.get_major_locator(), "_nbins", None)
                axis.get_major_ticks(nbins + 1 if isinstance(nbins, int) else AUTO_TICKS)
        _READY.setdefault(name, []).append(made)


def panels(rows: int, cols: int, **kw) -> tuple["Figure", np.ndarray]:
    """A new figure and its :func:`grid` of panels, each with its grid and tick labels
    (:func:`grid_and_labels`). Sharing the time axis (the default), the panels above the bottom
    row have no time label: its place is fixed (matplotlib would place it at every draw below the
    tick labels of every panel sharing the axis, each panel's tick labels laid out again)."""
    fig = new_figure()
    axs = grid(fig, rows, cols, **kw)
    for ax in axs.ravel():
        grid_and_labels(ax)
    if kw.get("sharex", True):
        for ax in axs[:-1].ravel():
            ax.xaxis.set_label_coords(0.5, 0.0)
    return fig, axs


def grid(fig: "Figure", rows: int, cols: int, *, right: float = 0.985, hspace: float = 0.42,
         top: float = 0.87, sharex: bool = True):
    """Panels in fixed margins (room above each for its legend); a 2-D array of Axes, with at most
    :data:`X_TICKS` ticks along the time and :data:`Y_TICKS` up each panel (matplotlib's default
    puts up to 9 on a short panel: each tick is three lines and two texts to make and draw)."""
    axs = fig.subplots(rows, cols, sharex=sharex, squeeze=False, gridspec_kw=dict(
        left=0.055, right=right, top=top, bottom=0.06, hspace=hspace, wspace=0.17))
    for ax in axs.ravel():
        ax.xaxis.set_major_locator(in_view_locator(X_TICKS))
        ax.yaxis.set_major_locator(in_view_locator(Y_TICKS))
    return axs


def in_view_locator(nbins: int):
    """matplotlib's MaxNLocator (at most ``nbins`` intervals, steps :data:`TICK_STEPS`) giving only
    the ticks inside the view: MaxNLocator adds one beyond each end, which is never drawn but
    still built (three lines and two texts) and laid out at every draw."""
    from matplotlib.ticker import MaxNLocator

    class InView(MaxNLocator):
        def tick_values(self, vmin, vmax):
            locs = super().tick_values(vmin, vmax)
            lo, hi = min(vmin, vmax), max(vmin, vmax)
            tol = 1e-10 * max(hi - lo, abs(hi), abs(lo), 1e-300)
            return locs[(locs >= lo - tol) & (locs <= hi + tol)]

    return InView(nbins=nbins, steps=TICK_STEPS)


def infeasible(summary: Mapping | None) -> bool:
    """Whether the summary says the program cannot run."""
    return isinstance(summary, Mapping) and summary.get("feasible") is False


def figure_title(fig: "Figure", what: str, summary: Mapping | None) -> None:
    """The figure's title: ``what`` and the program's file name; INFEASIBLE and what breaks first,
    in red, for a program that cannot run."""
    s = summary if isinstance(summary, Mapping) else {}
    prog = Path(str(s.get("program") or "")).name
    title = f"{what}" + (f" — {prog}" if prog else "")
    if not infeasible(s):
        fig.suptitle(title, fontsize=13, fontweight="bold", y=0.985)
        return
    fig.suptitle(f"INFEASIBLE — {title}", fontsize=13, fontweight="bold", color=RED, y=0.985)
    viol = [v for v in (s.get("violations") or []) if isinstance(v, Mapping)]
    n = s.get("violating_samples")
    seen: list[str] = []
    for v in viol:
        txt = f"{v.get('quantity', '?')} at {line_name(v.get('line'))}"
        if txt not in seen:
            seen.append(txt)
    more = f" and {len(seen) - 4} more" if len(seen) > 4 else ""
    sub = ("limits broken: " + "; ".join(seen[:4]) + more + " (red spans)") if seen else "limits broken"
    if n:
        sub += f" — {n} violating samples"
    fig.text(0.5, 0.958, sub, ha="center", va="top", fontsize=9.5, color=RED)


def plot_line(ax, t: np.ndarray, y: np.ndarray, label: str | None = None, **kw):
    """Plot y(t) decimated (each bin's extremes kept); ``linewidth`` defaults to 1.1."""
    idx = decimate_indices(y, LINE_POINTS)
    return ax.plot(t[idx], y[idx], label=label, linewidth=kw.pop("linewidth", 1.1), **kw)


def plot_band(ax, t: np.ndarray, y: np.ndarray, label: str | None = None, *, color, alpha: float = 0.45,
              bins: int = BAND_BINS, edge: bool = False, **kw):
    """A dense series as its envelope: the min-max band of each of ``bins`` bins (one polygon,
    readable where thousands of oscillations would be a wall of colour), with ``edge`` its upper
    edge as a line, else both its edges as thin lines (where the series is steady the band has
    no height: its edges still show the value); a short series is drawn as a line."""
    n = y.size
    if n <= 2 * bins:
        return plot_line(ax, t, y, label, color=color, linewidth=kw.pop("linewidth", 1.0), **kw)
    k = -(-n // bins)
    nb = -(-n // k)
    pad = nb * k - n
    yy = np.concatenate([y, np.full(pad, y[-1])]).reshape(nb, k)
    lo, hi = yy.min(axis=1), yy.max(axis=1)
    tb = t[np.minimum(np.arange(nb) * k, n - 1)]
    tb = np.append(tb, t[-1])
    lo, hi = np.append(lo, lo[-1]), np.append(hi, hi[-1])
    band = ax.fill_between(tb, lo, hi, step="post", color=color, alpha=alpha, linewidth=0,
                           label=None if edge else label, **kw)
    if edge:
        ax.step(tb, hi, where="post", color=color, linewidth=0.8, label=label, **kw)
    else:  # both edges, one artist (a NaN between them)
        ax.plot(np.concatenate([tb, [np.nan], tb]), np.concatenate([hi, [np.nan], lo]), drawstyle="steps-post",
                color=color, linewidth=0.7, alpha=min(1.0, alpha + 0.35), **kw)
    return band


def limit_lines(ax, values: list[float], data_extent: float, label: str, unit: str, *, force: bool = False) -> None:
    """Draw horizontal limit lines, or name them in the legend if far off the data (never when
    ``force``: a broken limit is always drawn)."""
    if not values:
        return
    reach = max(abs(v) for v in values)
    if not force and data_extent > 0 and reach > LIMIT_VIEW_FACTOR * data_extent:
        off_scale(ax, f"{label} {fmt_limit(values)} {unit} (off scale)")
        return
    for i, v in enumerate(values):
        ax.axhline(v, label=f"{label} {fmt_limit(values)} {unit}" if i == 0 else None, **LIMIT_STYLE)


def off_scale(ax, text: str) -> None:
    """A legend entry for a limit too far from the data to draw."""
    ax.plot([], [], label=text, **LIMIT_STYLE)


def fmt_limit(values: list[float]) -> str:
    """Limit values as a legend gives them: ``±v`` for a symmetric pair, else ``a / b``."""
    if len(values) == 2 and math.isclose(values[0], -values[1]):
        return f"±{fmt_g(abs(values[1]))}"
    return " / ".join(fmt_g(v) for v in values)


def fmt_g(v: float) -> str:
    """A number with 4 significant digits."""
    return f"{v:.4g}"


def extent(*arrays: np.ndarray) -> float:
    """The largest magnitude in the arrays (0 if all are empty)."""
    ext = 0.0
    for a in arrays:
        if a.size and np.isfinite(a).any():
            ext = max(ext, float(np.nanmax(np.abs(a))))
    return ext


def legend_above(ax, ncols: int | None = None) -> None:
    """The panel's legend in one row above it, off the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=ncols or len(handles),
                  fontsize=8, frameon=False, borderaxespad=0.15, handlelength=1.5, columnspacing=1.0,
                  handletextpad=0.4)


def style_axes(ax, ylabel: str, *, xlabel: bool = False) -> None:
    """The y label, a grid, and the legend above the panel; the time label on the bottom row."""
    ax.set_ylabel(ylabel, fontsize=10)
    if xlabel:
        ax.set_xlabel("time t [s]", fontsize=10)
    grid_and_labels(ax)
    legend_above(ax)


def grid_and_labels(ax, labelsize: float = 9) -> None:
    """The grid (alpha 0.3) and the tick labels' size, as ``ax.grid(True, alpha=0.3)`` then
    ``ax.tick_params(labelsize=...)`` set them, in one pass over the ticks instead of two; once
    (a panel of :func:`panels` has them from its layout, made before its ticks)."""
    if _LABELSIZE.get(ax) == labelsize:
        return
    ax.tick_params(which="major", labelsize=labelsize, gridOn=True, grid_alpha=0.3)
    _LABELSIZE[ax] = labelsize


def column(table: TableLike, name: str) -> np.ndarray:
    """One column as float64."""
    return np.asarray(table[name], dtype=np.float64)


def joint_ratios(table: TableLike, lim: Limits) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per joint, the share of its speed limit |q̇|/q̇max and of its acceleration limit, per sample."""
    rv, ra = {}, {}
    for n in JOINT_NAMES:
        base = "rad" if n.startswith("theta") else "m"
        rv[n] = np.abs(column(table, f"{n}_dot_{base}_s")) / lim.joint_name_speed(n)
        ra[n] = np.abs(column(table, f"{n}_ddot_{base}_s2")) / lim.joint_name_accel(n)
    return rv, ra


def tip_speed_mm_s(table: TableLike) -> np.ndarray:
    """The tip speed |v| per sample [mm/s]."""
    return np.sqrt(sum(column(table, f"{a}_dot_m_s") ** 2 for a in "xyz")) * 1e3


def rapid_mask(table: TableLike, speed: np.ndarray | None = None) -> np.ndarray:
    """The samples drawn apart from the cutting feeds: line 0 (approach/return) and the program
    lines whose peak speed exceeds :data:`RAPID_FACTOR` times the median speed of the program's
    moving samples (rapid moves; the table does not say which moves are G00)."""
    v = tip_speed_mm_s(table) if speed is None else speed
    line = np.asarray(table["line"]).astype(np.int64)
    rapid = line == 0
    prog = ~rapid & (v > 1e-6)
    if not prog.any():
        return rapid
    ref = float(np.median(v[prog]))
    lines, inv = np.unique(line, return_inverse=True)
    peak = np.zeros(lines.size)
    np.maximum.at(peak, inv, v)
    fast = (peak > RAPID_FACTOR * ref) & (lines != 0)
    return rapid | fast[inv]

