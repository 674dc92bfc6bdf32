"""What every figure shares: the limits it draws, the style, and small drawing helpers.

The figures take the table as a :class:`~orthoglide_cam.table.Table` (or anything indexable by
column name) and the summary as a Mapping (the summary's JSON form), or None. The limits drawn are
the machine's of ``summary["machine"]`` (the TOML layout; keys missing or unusable there keep the
default machine's), at speed scale 1.

Only matplotlib's object API is used (a ``Figure`` on an Agg canvas): no pyplot, no global state,
no display.

>>> lim = machine_limits({"machine": {"joints": {"prismatic_accel_max_m_s2": 10.0}}})
>>> lim.joint_name_accel("rho2"), lim.joint_name_accel("theta1"), fmt_limit([-3.27, 3.27])
(10.0, 270.0, '±3.27')
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Union

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

from ..limits import Limits
from ..machine import JOINT_NAMES, default_machine, machine_from_dict
from ..table import Table
from .digest import decimate

__all__ = [
    "TableLike", "machine_limits", "new_figure", "figure_title", "plot_decimated", "limit_lines",
    "off_scale", "fmt_limit", "fmt_g", "extent", "style_axes", "column", "joint_ratios",
]  # fmt: skip

#: A table the figures can draw: a Table, or any mapping of column names to 1-D arrays.
TableLike = Union[Table, Mapping[str, np.ndarray]]

#: Figure size [in] (1400 x 900 pixels at the PNG files' 100 dpi).
FIG_SIZE_IN = (14.0, 9.0)
#: A limit further than this multiple of the data's extent is named in the panel, not drawn, so
#: that the curves are not squashed flat against the axis.
LIMIT_VIEW_FACTOR = 2.5
JOINT_LABELS = {"theta1": "θ1", "theta2": "θ2", "rho1": "ρ1", "rho2": "ρ2", "rho3": "ρ3"}
JOINT_COLOURS = {"theta1": "C0", "theta2": "C1", "rho1": "C2", "rho2": "C3", "rho3": "C4"}
AXIS_COLOURS = {"x": "C0", "y": "C1", "z": "C2", "alpha": "C3", "beta": "C4"}
LIMIT_STYLE = dict(color="#d62728", linestyle="--", linewidth=1.2)


def machine_limits(summary: Mapping | None) -> Limits:
    """The limits of ``summary["machine"]`` (TOML layout) over the default machine, speed scale 1."""
    m = summary.get("machine") if isinstance(summary, Mapping) else None
    machine = default_machine() if m is None else machine_from_dict(m, "<summary>", lenient=True)
    return Limits.from_machine(machine)


def new_figure(size: tuple[float, float] = FIG_SIZE_IN) -> "Figure":
    """An empty figure on its own Agg canvas (constrained layout)."""
    # matplotlib is imported when a figure is first drawn: importing it takes most of a second,
    # which every command would pay otherwise
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_title(fig: Figure, what: str, summary: Mapping | None) -> None:
    """The figure's title: ``what`` and the program's file name, if the summary has one."""
    prog = Path(str((summary or {}).get("program") or "")).name
    fig.suptitle(f"{what}" + (f" — {prog}" if prog else ""), fontsize=13, fontweight="bold")


def plot_decimated(ax, t: np.ndarray, y: np.ndarray, label: str | None = None, **kw) -> None:
    """Plot y(t) decimated (each bin's extremes kept); ``linewidth`` defaults to 1.1."""
    td, yd = decimate(t, y)
    ax.plot(td, yd, label=label, linewidth=kw.pop("linewidth", 1.1), **kw)


def limit_lines(ax, values: list[float], data_extent: float, label: str, unit: str) -> None:
    """Draw horizontal limit lines, or name them in the panel if far off the data."""
    if not values:
        return
    reach = max(abs(v) for v in values)
    if data_extent > 0 and reach > LIMIT_VIEW_FACTOR * data_extent:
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
        if a.size:
            ext = max(ext, float(np.nanmax(np.abs(a))))
    return ext


def style_axes(ax, ylabel: str, *, xlabel: bool = False) -> None:
    """The y label, a grid, and the legend; the time label on the bottom row (``xlabel``)."""
    ax.set_ylabel(ylabel, fontsize=10)
    if xlabel:
        ax.set_xlabel("time t [s]", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=9)
    ax.legend(fontsize=8, loc="best", ncols=2, framealpha=0.85, borderaxespad=0.3)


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
