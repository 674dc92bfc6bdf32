"""Figures of a joint table, for a person: what the program asks of the machine.

Four figures, each from the columns dict of :func:`orthoglide_cam.output.read_table` (1-D arrays
under the :data:`~orthoglide_cam.output.COLUMNS` names) and, optionally, the run's summary:

- :func:`figure_tip`: tool-tip position and orientation, their rates and accelerations vs time;
- :func:`figure_joints`: joint positions, rates and accelerations vs time;
- :func:`figure_limits`: the share of each joint's speed and acceleration limit in use vs time,
  the G-code lines of the peaks named;
- :func:`figure_path`: the 3D tool path coloured by feed, blends and slowed corners marked.

:func:`write_plots` writes them as PNG files or as one PDF report whose first page summarizes the
run (:func:`figure_summary`). matplotlib is imported only when a figure is drawn, and only its
object API is used (``matplotlib.figure.Figure`` on an Agg canvas): no pyplot, no global state,
no display. Long tables are decimated for drawing, keeping each bin's minimum and maximum, so
that peaks survive and 5 million samples draw in seconds (``docs/plots.md``).
"""

from __future__ import annotations

import math
import os
import textwrap
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Mapping

import numpy as np

from .output import atomic_path

__all__ = [
    "Limits", "limits_from_summary", "decimate", "TableDigest", "figure_tip", "figure_joints", "figure_limits",
    "figure_path", "figure_summary", "write_plots", "plot_table", "FIGURES",
]  # fmt: skip

#: Most points drawn per curve; longer series keep each bin's min and max (2 points per bin).
MAX_POINTS = 4000
#: The colour scale of the path ends at this percentile of the tip speed over time [%].
FEED_COLOUR_PERCENTILE = 95.0
#: Up to this many corners get full-size markers; more get smaller, fainter ones.
CORNER_MARKERS_FULL = 100
#: Most points of the drawn 3D path (picked along the arc length).
MAX_PATH_POINTS = 20000
#: Figure size [in] and resolution [dpi] of the PNG files (1400 x 900 pixels).
FIG_SIZE_IN = (14.0, 9.0)
PNG_DPI = 100
#: A limit further than this multiple of the data's extent is named in the panel, not drawn, so
#: that the curves are not squashed flat against the axis.
LIMIT_VIEW_FACTOR = 2.5
#: Lines of warnings and violations that fit on the report's first page.
SUMMARY_MAX_LINES = 38
#: The figures in the order of files and report pages.
FIGURES = ("tip", "joints", "limits", "path")

JOINTS = ("theta1", "theta2", "rho1", "rho2", "rho3")
JOINT_LABELS = {"theta1": "θ1", "theta2": "θ2", "rho1": "ρ1", "rho2": "ρ2", "rho3": "ρ3"}
JOINT_COLOURS = {"theta1": "C0", "theta2": "C1", "rho1": "C2", "rho2": "C3", "rho3": "C4"}
AXIS_COLOURS = {"x": "C0", "y": "C1", "z": "C2", "alpha": "C3", "beta": "C4"}
LIMIT_STYLE = dict(color="#d62728", linestyle="--", linewidth=1.2)
RAD2DEG = 180.0 / math.pi


# --------------------------------------------------------------------------------------------
# Limits
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Limits:
    """The machine limits the figures draw, in SI (rad, m, s) except where the name says."""

    wrist_speed_rad_s: float
    wrist_accel_rad_s2: float
    prismatic_speed_m_s: float
    prismatic_accel_m_s2: float
    tip_speed_m_s: float
    tip_accel_m_s2: float
    angular_speed_rad_s: float
    angular_accel_rad_s2: float
    theta1_range_rad: tuple[float, float]
    theta2_range_rad: tuple[float, float]
    rho_range_m: tuple[float, float]
    alpha_range_rad: tuple[float, float]
    beta_range_rad: tuple[float, float]

    def joint_speed(self, name: str) -> float:
        return self.wrist_speed_rad_s if name.startswith("theta") else self.prismatic_speed_m_s

    def joint_accel(self, name: str) -> float:
        return self.wrist_accel_rad_s2 if name.startswith("theta") else self.prismatic_accel_m_s2

    def joint_range(self, name: str) -> tuple[float, float]:
        return {"theta1": self.theta1_range_rad, "theta2": self.theta2_range_rad}.get(name, self.rho_range_m)


def _default_machine() -> dict:
    text = resources.files("orthoglide_cam").joinpath("data/orthoglide5.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def limits_from_summary(summary: Mapping | None) -> Limits:
    """The limits in ``summary["machine"]`` (TOML layout), key by key over the default machine."""
    base = _default_machine()
    m = (summary or {}).get("machine") if isinstance(summary, Mapping) else None

    def get(section: str, key: str):
        if isinstance(m, Mapping) and isinstance(m.get(section), Mapping) and key in m[section]:
            v = m[section][key]
            try:  # a malformed value falls back to the default machine's
                return float(v) if not isinstance(v, (list, tuple)) else (float(v[0]), float(v[1]))
            except (TypeError, ValueError, IndexError):
                pass
        return base[section][key]

    def rng(section, key, scale):
        lo, hi = get(section, key)
        return (float(lo) * scale, float(hi) * scale)

    d2r, mm = math.pi / 180.0, 1e-3
    return Limits(
        wrist_speed_rad_s=float(get("joints", "wrist_speed_max_rad_s")),
        wrist_accel_rad_s2=float(get("joints", "wrist_accel_max_rad_s2")),
        prismatic_speed_m_s=float(get("joints", "prismatic_speed_max_m_s")),
        prismatic_accel_m_s2=float(get("joints", "prismatic_accel_max_m_s2")),
        tip_speed_m_s=float(get("cartesian", "speed_max_m_s")),
        tip_accel_m_s2=float(get("cartesian", "accel_max_m_s2")),
        angular_speed_rad_s=float(get("cartesian", "angular_speed_max_rad_s")),
        angular_accel_rad_s2=float(get("cartesian", "angular_accel_max_rad_s2")),
        theta1_range_rad=rng("joints", "theta1_range_deg", d2r),
        theta2_range_rad=rng("joints", "theta2_range_deg", d2r),
        rho_range_m=rng("joints", "rho_range_mm", mm),
        alpha_range_rad=rng("workspace", "alpha_range_deg", d2r),
        beta_range_rad=rng("workspace", "beta_range_deg", d2r),
    )


# --------------------------------------------------------------------------------------------
# Decimation
# --------------------------------------------------------------------------------------------


def decimate(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``max_points`` (t, y) points that draw like the full series.

    The samples are cut into max_points/2 bins of consecutive indices; each bin keeps its
    minimum and its maximum, in time order, so that every peak is drawn. Shorter series are
    returned as they are. t, y: 1-D arrays of equal length n.

    >>> t = np.arange(10_000.0); y = np.zeros(10_000); y[4321] = 5.0
    >>> td, yd = decimate(t, y, 100)
    >>> len(td) <= 102, float(yd.max()), float(td[yd.argmax()])
    (True, 5.0, 4321.0)
    """
    n = y.size
    if n <= max_points:
        return t, y
    bins = max(1, max_points // 2)
    k = -(-n // bins)  # samples per bin
    nb = n // k
    body = y[: nb * k].reshape(nb, k)
    offs = np.arange(nb) * k
    parts = [body.argmin(axis=1) + offs, body.argmax(axis=1) + offs, np.array([0, n - 1])]
    if nb * k < n:  # the last, partial bin
        tail = y[nb * k:]
        parts.append(np.array([nb * k + int(tail.argmin()), nb * k + int(tail.argmax())]))
    idx = np.unique(np.concatenate(parts))
    return t[idx], y[idx]


class TableDigest:
    """A bounded summary of a streamed table that draws like the whole table.

    Feed it the same (n, 32) chunks as the table writer (:meth:`add`); :meth:`columns` then gives
    a columns dict of at most a few rows per bin that keeps, for every bin of consecutive samples,
    its first row and the rows holding each column's minimum and maximum: every peak, and so
    every peak share of a limit and its G-code line, survives. Bins start one sample wide and
    are merged in pairs whenever there are more than ``max_bins``, so memory stays bounded
    (typically ~3 rows per bin, at most 65) however long the table. Use it to plot a long
    conversion without reading the table back.

    >>> d = TableDigest(max_bins=64)
    >>> rows = np.zeros((10_000, 32)); rows[:, 0] = np.arange(10_000) / 1500; rows[6543, 25] = 9.0
    >>> for i in range(0, 10_000, 3000):
    ...     d.add(rows[i:i + 3000])
    >>> c = d.columns(); (d.rows, len(c["t_s"]) < 400, float(c["rho2_dot_m_s"].max()))
    (10000, True, 9.0)
    """

    def __init__(self, max_bins: int = 2048):
        self.max_bins = int(max_bins)
        self.rows = 0
        self._k = 1  # samples per new bin
        self._R = np.zeros((0, 32))  # kept rows, in time order
        self._first = np.zeros(0, dtype=np.int64)  # per bin: index into _R of its first row
        self._imin = np.zeros((0, 32), dtype=np.int64)  # per bin and column: row of the minimum
        self._imax = np.zeros((0, 32), dtype=np.int64)
        self._carry = np.zeros((0, 32))

    def add(self, chunk: np.ndarray) -> None:
        """Take the next rows: a float64 array (n, 32) in COLUMNS order."""
        a = np.asarray(chunk, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 32:
            raise ValueError(f"a table chunk has shape (n, 32); got {a.shape}")
        self.rows += a.shape[0]
        if self._carry.shape[0]:
            a = np.concatenate([self._carry, a])
        # bins wide enough that a chunk makes at most max_bins of them (the temporaries stay
        # small): widen the bins kept so far to match, so that all bins have the same width
        while a.shape[0] // self._k > self.max_bins:
            if self._first.size:
                self._merge()
            else:
                self._k *= 2
        k = self._k
        nb = a.shape[0] // k
        if nb:
            body = a[: nb * k].reshape(nb, k, 32)
            offs = (np.arange(nb) * k)[:, None]
            imin = body.argmin(axis=1) + offs
            imax = body.argmax(axis=1) + offs
            sel = np.unique(np.concatenate([offs[:, 0], imin.ravel(), imax.ravel()]))
            base = self._R.shape[0]
            self._R = np.concatenate([self._R, a[sel]])
            self._first = np.concatenate([self._first, base + np.searchsorted(sel, offs[:, 0])])
            self._imin = np.concatenate([self._imin, base + np.searchsorted(sel, imin)])
            self._imax = np.concatenate([self._imax, base + np.searchsorted(sel, imax)])
        self._carry = a[nb * k:].copy()
        while self._first.size > self.max_bins:
            self._merge()

    def _merge(self) -> None:
        """Merge bins in pairs (an odd last bin stays) and drop the rows no bin needs."""
        R, nb = self._R, self._first.size
        m = nb // 2
        cols = np.arange(32)
        lo_a, lo_b = self._imin[0:2 * m:2], self._imin[1:2 * m:2]
        hi_a, hi_b = self._imax[0:2 * m:2], self._imax[1:2 * m:2]
        imin = np.where(R[lo_b, cols] < R[lo_a, cols], lo_b, lo_a)
        imax = np.where(R[hi_b, cols] > R[hi_a, cols], hi_b, hi_a)
        first = self._first[0:2 * m:2]
        if nb % 2:
            imin = np.concatenate([imin, self._imin[-1:]])
            imax = np.concatenate([imax, self._imax[-1:]])
            first = np.concatenate([first, self._first[-1:]])
        keep = np.unique(np.concatenate([first, imin.ravel(), imax.ravel()]))
        self._R = R[keep]
        self._first = np.searchsorted(keep, first)
        self._imin = np.searchsorted(keep, imin)
        self._imax = np.searchsorted(keep, imax)
        self._k *= 2

    def columns(self) -> dict[str, np.ndarray]:
        """The kept rows as a columns dict (COLUMNS names; ``line`` int64), in time order."""
        from .output import COLUMNS, LINE_COLUMN

        R = np.concatenate([self._R, self._carry]) if self._carry.shape[0] else self._R
        return {c: (R[:, j].astype(np.int64) if j == LINE_COLUMN else R[:, j].copy()) for j, c in enumerate(COLUMNS)}


# --------------------------------------------------------------------------------------------
# Drawing helpers
# --------------------------------------------------------------------------------------------


def _new_figure(size=FIG_SIZE_IN):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _title(fig, what: str, summary: Mapping | None) -> None:
    prog = Path(str((summary or {}).get("program") or "")).name
    fig.suptitle(f"{what}" + (f" — {prog}" if prog else ""), fontsize=13, fontweight="bold")


def _plot(ax, t, y, label=None, **kw):
    td, yd = decimate(t, y)
    ax.plot(td, yd, label=label, linewidth=kw.pop("linewidth", 1.1), **kw)


def _limit_lines(ax, values: list[float], data_extent: float, label: str, unit: str) -> None:
    """Draw horizontal limit lines, or name them in the panel if far off the data."""
    if not values:
        return
    reach = max(abs(v) for v in values)
    if data_extent > 0 and reach > LIMIT_VIEW_FACTOR * data_extent:
        _off_scale(ax, f"{label} {_fmt_limit(values)} {unit} (off scale)")
        return
    for i, v in enumerate(values):
        ax.axhline(v, label=f"{label} {_fmt_limit(values)} {unit}" if i == 0 else None, **LIMIT_STYLE)


def _off_scale(ax, text: str) -> None:
    """A legend entry for a limit too far from the data to draw."""
    ax.plot([], [], label=text, **LIMIT_STYLE)


def _fmt_limit(values: list[float]) -> str:
    if len(values) == 2 and math.isclose(values[0], -values[1]):
        return f"±{_g(abs(values[1]))}"
    return " / ".join(_g(v) for v in values)


def _g(v: float) -> str:
    return f"{v:.4g}"


def _extent(*arrays: np.ndarray) -> float:
    ext = 0.0
    for a in arrays:
        if a.size:
            ext = max(ext, float(np.nanmax(np.abs(a))))
    return ext


def _style(ax, ylabel: str, *, xlabel: bool = False, legend: bool = True) -> None:
    ax.set_ylabel(ylabel, fontsize=10)
    if xlabel:
        ax.set_xlabel("time t [s]", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=9)
    if legend:
        ax.legend(fontsize=8, loc="best", ncols=2, framealpha=0.85, borderaxespad=0.3)


def _col(columns: Mapping[str, np.ndarray], name: str) -> np.ndarray:
    return np.asarray(columns[name], dtype=np.float64)


# --------------------------------------------------------------------------------------------
# (a) tool tip
# --------------------------------------------------------------------------------------------


def figure_tip(columns: Mapping[str, np.ndarray], summary: Mapping | None = None):
    """Tool-tip position [mm] and orientation [deg], their rates and accelerations vs time [s].

    Left: x, y, z with the tip speed |v| and acceleration |a| against the Cartesian limits.
    Right: alpha, beta against their range, their rates against the angular limits. Returns a
    matplotlib Figure.
    """
    lim = limits_from_summary(summary)
    t = _col(columns, "t_s")
    fig = _new_figure()
    axs = fig.subplots(3, 2, sharex=True)
    # position
    ax = axs[0, 0]
    for a in "xyz":
        _plot(ax, t, _col(columns, f"{a}_m") * 1e3, f"{a}", color=AXIS_COLOURS[a])
    _style(ax, "tip position [mm]")
    ax.set_title("tool tip: translation", fontsize=11)
    # velocity and acceleration, each axis and the norm against its limit
    for row, (suffix, dots, norm, limit, unit, label) in enumerate((
            ("dot_m_s", r"\dot", "|v|", lim.tip_speed_m_s, "m/s", "tip velocity [m/s]"),
            ("ddot_m_s2", r"\ddot", "|a|", lim.tip_accel_m_s2, "m/s²", "tip acceleration [m/s²]")), start=1):
        ax = axs[row, 0]
        comp = np.stack([_col(columns, f"{a}_{suffix}") for a in "xyz"])
        for i, a in enumerate("xyz"):
            _plot(ax, t, comp[i], rf"${dots} {a}$", color=AXIS_COLOURS[a])
        mag = np.sqrt((comp**2).sum(axis=0))
        _plot(ax, t, mag, norm, color="k", linewidth=1.4)
        _limit_lines(ax, [limit], _extent(mag, comp), "limit", unit)
        _style(ax, label, xlabel=row == 2)
    # orientation
    ax = axs[0, 1]
    ang = {a: _col(columns, f"{a}_rad") for a in ("alpha", "beta")}
    for a, y in ang.items():
        _plot(ax, t, y * RAD2DEG, a, color=AXIS_COLOURS[a])
    rng = sorted({*lim.alpha_range_rad, *lim.beta_range_rad})
    _limit_lines(ax, [rng[0] * RAD2DEG, rng[-1] * RAD2DEG], _extent(*(y * RAD2DEG for y in ang.values())),
                 "range", "deg")
    _style(ax, "orientation [deg]")
    ax.set_title("tool tip: orientation", fontsize=11)
    ax = axs[1, 1]
    w = [_col(columns, f"{a}_dot_rad_s") for a in ("alpha", "beta")]
    for a, y in zip(("alpha", "beta"), w):
        _plot(ax, t, y, rf"$\dot\{a}$", color=AXIS_COLOURS[a])
    _limit_lines(ax, [-lim.angular_speed_rad_s, lim.angular_speed_rad_s], _extent(*w), "limit", "rad/s")
    _style(ax, "angular rate [rad/s]")
    ax = axs[2, 1]
    wd = [_col(columns, f"{a}_ddot_rad_s2") for a in ("alpha", "beta")]
    for a, y in zip(("alpha", "beta"), wd):
        _plot(ax, t, y, rf"$\ddot\{a}$", color=AXIS_COLOURS[a])
    _limit_lines(ax, [-lim.angular_accel_rad_s2, lim.angular_accel_rad_s2], _extent(*wd), "limit", "rad/s²")
    _style(ax, "angular acceleration [rad/s²]", xlabel=True)
    _title(fig, "Tool tip vs time", summary)
    return fig


# --------------------------------------------------------------------------------------------
# (b) joints
# --------------------------------------------------------------------------------------------


def figure_joints(columns: Mapping[str, np.ndarray], summary: Mapping | None = None):
    """Joint positions (θ [deg], ρ [mm]), rates and accelerations (SI) vs time [s], with limits.

    Left column the wrist joints θ1, θ2 (rates in rad/s, rad/s²), right column the prismatic
    joints ρ1..ρ3 (rates in m/s, m/s²). Returns a matplotlib Figure.
    """
    lim = limits_from_summary(summary)
    t = _col(columns, "t_s")
    fig = _new_figure()
    axs = fig.subplots(3, 2, sharex=True)
    groups = (("theta1", "theta2"), ("rho1", "rho2", "rho3"))
    for c, names in enumerate(groups):
        wrist = c == 0
        scale, punit = (RAD2DEG, "deg") if wrist else (1e3, "mm")
        vunit, aunit = ("rad/s", "rad/s²") if wrist else ("m/s", "m/s²")
        base = "rad" if wrist else "m"
        q = [_col(columns, f"{n}_{base}") * scale for n in names]
        qd = [_col(columns, f"{n}_dot_{base}_s") for n in names]
        qdd = [_col(columns, f"{n}_ddot_{base}_s2") for n in names]
        ax = axs[0, c]
        for n, y in zip(names, q):
            _plot(ax, t, y, JOINT_LABELS[n], color=JOINT_COLOURS[n])
        if wrist:
            lo = min(lim.theta1_range_rad[0], lim.theta2_range_rad[0]) * scale
            hi = max(lim.theta1_range_rad[1], lim.theta2_range_rad[1]) * scale
            _limit_lines(ax, [lo, hi], _extent(*q), "range", punit)
            ax.set_title("wrist joints θ1, θ2", fontsize=11)
        else:
            lo, hi = lim.rho_range_m[0] * scale, lim.rho_range_m[1] * scale
            span = max(_extent(*q), 1e-9)
            qmin = min(float(np.min(y)) for y in q) if q[0].size else 0.0
            qmax = max(float(np.max(y)) for y in q) if q[0].size else 0.0
            # positions sit far from zero: judge "off scale" on the distance to the data range
            off = [v for v in (lo, hi) if min(abs(v - qmin), abs(v - qmax)) > LIMIT_VIEW_FACTOR * max(qmax - qmin, 1e-3 * span)]
            if off:
                _off_scale(ax, f"stroke {_g(lo)} … {_g(hi)} mm (off scale)")
            else:
                ax.axhline(lo, label=f"stroke {_g(lo)} … {_g(hi)} mm", **LIMIT_STYLE)
                ax.axhline(hi, **LIMIT_STYLE)
            ax.set_title("prismatic joints ρ1, ρ2, ρ3", fontsize=11)
        _style(ax, f"position [{punit}]")
        vl = lim.joint_speed(names[0])
        al = lim.joint_accel(names[0])
        ax = axs[1, c]
        for n, y in zip(names, qd):
            _plot(ax, t, y, f"{JOINT_LABELS[n]} rate", color=JOINT_COLOURS[n])
        _limit_lines(ax, [-vl, vl], _extent(*qd), "limit", vunit)
        _style(ax, f"rate [{vunit}]")
        ax = axs[2, c]
        for n, y in zip(names, qdd):
            _plot(ax, t, y, f"{JOINT_LABELS[n]} accel.", color=JOINT_COLOURS[n])
        _limit_lines(ax, [-al, al], _extent(*qdd), "limit", aunit)
        _style(ax, f"acceleration [{aunit}]", xlabel=True)
    _title(fig, "Joints vs time", summary)
    return fig


# --------------------------------------------------------------------------------------------
# (c) share of the limits
# --------------------------------------------------------------------------------------------


def _line_name(line: int) -> str:
    return "approach/return" if line == 0 else f"line {line}"


def _ratios(columns, lim: Limits) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    rv, ra = {}, {}
    for n in JOINTS:
        base = "rad" if n.startswith("theta") else "m"
        rv[n] = np.abs(_col(columns, f"{n}_dot_{base}_s")) / lim.joint_speed(n)
        ra[n] = np.abs(_col(columns, f"{n}_ddot_{base}_s2")) / lim.joint_accel(n)
    return rv, ra


def figure_limits(columns: Mapping[str, np.ndarray], summary: Mapping | None = None):
    """Share of each joint's speed limit |q̇|/q̇max and acceleration limit |q̈|/q̈max vs time.

    The limit (1.0) is a red line; each joint's peak is marked and named with its G-code line
    in the legend, and the highest peak of each panel is annotated. A speed scale K < 1 from
    the summary is drawn as a dotted line (the planner's cap). Returns a matplotlib Figure.
    """
    lim = limits_from_summary(summary)
    t = _col(columns, "t_s")
    line = np.asarray(columns["line"])
    rv, ra = _ratios(columns, lim)
    fig = _new_figure()
    axs = fig.subplots(2, 1, sharex=True)
    k = (summary or {}).get("speed_scale")
    for ax, ratios, what in ((axs[0], rv, "speed"), (axs[1], ra, "acceleration")):
        top = (-1.0, None, None, None)
        for n in JOINTS:
            r = ratios[n]
            _plot(ax, t, r, None, color=JOINT_COLOURS[n], linewidth=0.9, alpha=0.85)
            if not r.size or not np.nanmax(r) > 0:
                ax.plot([], [], color=JOINT_COLOURS[n], label=f"{JOINT_LABELS[n]}: does not move")
                continue
            i = int(np.nanargmax(r))
            ln = int(line[i])
            ax.plot([t[i]], [r[i]], marker="o", markersize=6, color=JOINT_COLOURS[n], linestyle="none",
                    label=f"{JOINT_LABELS[n]}: peak {100 * r[i]:.1f} % at {_line_name(ln)}")
            if r[i] > top[0]:
                top = (float(r[i]), float(t[i]), ln, n)
        ax.axhline(1.0, label="limit (1.0)", **LIMIT_STYLE)
        if isinstance(k, (int, float)) and 0 < k < 1 and what == "speed":
            ax.axhline(k, color="0.4", linestyle=":", linewidth=1.2, label=f"speed scale K = {k:g}")
        if top[1] is not None:
            t0, t1 = (float(t[0]), float(t[-1])) if t.size else (0.0, 1.0)
            right = t1 > t0 and (top[1] - t0) > 0.6 * (t1 - t0)  # near the right edge: text on the left
            ax.annotate(f"{_line_name(top[2])}\n{JOINT_LABELS[top[3]]} {100 * top[0]:.1f} %", xy=(top[1], top[0]),
                        xytext=(-12 if right else 12, 6), textcoords="offset points", fontsize=9,
                        ha="right" if right else "left", arrowprops=dict(arrowstyle="->", color="0.3"),
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.6", alpha=0.9))
        hi = max(1.1, top[0] * 1.15 if top[0] > 0 else 1.1)
        ax.set_ylim(0, hi)
        sym = r"$|\dot q|\,/\,\dot q_{max}$" if what == "speed" else r"$|\ddot q|\,/\,\ddot q_{max}$"
        ax.set_ylabel(f"{sym}  [1]", fontsize=10)
        ax.set_title(f"share of the joint {what} limits", fontsize=11)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=9)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.005, 1.0), framealpha=0.9)
    axs[1].set_xlabel("time t [s]", fontsize=10)
    _title(fig, "Joint limits in use", summary)
    return fig


# --------------------------------------------------------------------------------------------
# (d) the path
# --------------------------------------------------------------------------------------------


def _path_indices(P: np.ndarray, max_points: int) -> np.ndarray:
    """Indices of at most ~max_points samples spread evenly along the arc length (and time)."""
    n = P.shape[0]
    if n <= max_points:
        return np.arange(n)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    half = max_points // 2
    by_len = np.searchsorted(s, np.linspace(0.0, s[-1], half)) if s[-1] > 0 else np.array([], dtype=np.int64)
    by_time = np.linspace(0, n - 1, half).astype(np.int64)
    return np.unique(np.clip(np.concatenate([by_len, by_time, [0, n - 1]]), 0, n - 1))


def figure_path(columns: Mapping[str, np.ndarray], summary: Mapping | None = None):
    """The tool-tip path in 3D [mm] and seen from above (x-y), coloured by the tip speed [mm/s].

    Corner blends listed in ``summary["corners"]`` are marked (dots), the slowed ones with red
    crosses; without that list the counts ``blends`` and ``slowed_corners`` are printed. Start
    and end are marked. Returns a matplotlib Figure.
    """
    from matplotlib.collections import LineCollection
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    P = np.column_stack([_col(columns, f"{a}_m") for a in "xyz"]) * 1e3
    V = np.column_stack([_col(columns, f"{a}_dot_m_s") for a in "xyz"])
    speed = np.linalg.norm(V, axis=1) * 1e3
    idx = _path_indices(P, MAX_PATH_POINTS)
    Pd, sd = P[idx], speed[idx]
    fig = _new_figure()
    gs = fig.add_gridspec(1, 2, width_ratios=[1.25, 1.0])
    ax3 = fig.add_subplot(gs[0, 0], projection="3d")
    ax2 = fig.add_subplot(gs[0, 1])
    import matplotlib

    # Colour scale up to a high percentile of the samples (= of the time), so that short rapid
    # moves do not squash the cutting feeds into one colour; faster stretches get the top colour.
    top = float(np.percentile(speed, FEED_COLOUR_PERCENTILE)) if speed.size else 0.0
    vmax = top if top > 0 else (float(speed.max()) if speed.size and speed.max() > 0 else 1.0)
    extend = "max" if speed.size and speed.max() > vmax * 1.001 else "neither"
    norm = matplotlib.colors.Normalize(vmin=0.0, vmax=vmax)
    # plasma without its palest end, which vanishes on the light 3D panes
    cmap = matplotlib.colors.ListedColormap(matplotlib.colormaps["plasma"](np.linspace(0.0, 0.88, 256)))
    if Pd.shape[0] >= 2:
        seg_speed = 0.5 * (sd[1:] + sd[:-1])
        segs3 = np.stack([Pd[:-1], Pd[1:]], axis=1)
        lc3 = Line3DCollection(segs3, cmap=cmap, norm=norm, linewidths=1.6)
        lc3.set_array(seg_speed)
        ax3.add_collection3d(lc3)
        lc2 = LineCollection(segs3[:, :, :2], cmap=cmap, norm=norm, linewidths=1.6)
        lc2.set_array(seg_speed)
        ax2.add_collection(lc2)
        cb = fig.colorbar(lc2, ax=[ax3, ax2], location="bottom", shrink=0.6, aspect=40, pad=0.02, extend=extend)
        cb.set_label("tip speed (feed) [mm/s]", fontsize=10)
        cb.ax.tick_params(labelsize=9)
    if P.shape[0]:
        lo, hi = P.min(axis=0), P.max(axis=0)
        mid, half = 0.5 * (lo + hi), 0.5 * max(float((hi - lo).max()), 1e-3) * 1.05
        ax3.set_xlim(mid[0] - half, mid[0] + half)
        ax3.set_ylim(mid[1] - half, mid[1] + half)
        ax3.set_zlim(mid[2] - half, mid[2] + half)
        ax2.update_datalim(P[:, :2][[np.argmin(P[:, 0]), np.argmax(P[:, 0]), np.argmin(P[:, 1]), np.argmax(P[:, 1])]])
        ax2.margins(0.05)
        ax2.autoscale_view()
        for ax, pts in ((ax3, P[[0, -1]]), (ax2, P[[0, -1], :2])):
            args = pts.T
            ax.scatter(*[a[:1] for a in args], marker="^", s=60, color="k", label="start", zorder=5)
            ax.scatter(*[a[1:] for a in args], marker="s", s=50, facecolor="none", edgecolor="k", label="end",
                       zorder=5)
    corners = (summary or {}).get("corners")
    nb, ns = (summary or {}).get("blends"), (summary or {}).get("slowed_corners")
    if isinstance(corners, list) and corners:
        C = np.array([[c.get("x_m", np.nan), c.get("y_m", np.nan), c.get("z_m", np.nan)] for c in corners],
                     dtype=float) * 1e3
        slowed = np.array([bool(c.get("slowed", False)) for c in corners])
        nb_, ns_ = int((~slowed).sum()), int(slowed.sum())
        # thousands of corners would hide the path: markers shrink and fade with their number
        sb = 14.0 * min(1.0, math.sqrt(CORNER_MARKERS_FULL / max(nb_, 1)))
        ss = 40.0 * min(1.0, math.sqrt(CORNER_MARKERS_FULL / max(ns_, 1)))
        for ax, dims in ((ax3, 3), (ax2, 2)):
            if nb_:
                ax.scatter(*C[~slowed, :dims].T, s=max(sb, 2.0), color="#1f77b4", linewidth=0,
                           alpha=1.0 if nb_ <= CORNER_MARKERS_FULL else 0.5, label=f"blend ({nb_})", zorder=4)
            if ns_:
                ax.scatter(*C[slowed, :dims].T, s=max(ss, 8.0), marker="x", color="#d62728",
                           linewidth=1.5 if ns_ <= CORNER_MARKERS_FULL else 0.8,
                           label=f"slowed corner ({ns_})", zorder=6)
    note = []
    if nb is not None:
        note.append(f"blends: {nb}")
    if ns is not None:
        note.append(f"slowed corners: {ns}")
    if (summary or {}).get("path_length_m") is not None:
        note.append(f"path: {summary['path_length_m'] * 1e3:.1f} mm")
    if note:
        ax2.text(0.01, 0.01, "   ".join(note), transform=ax2.transAxes, fontsize=9, va="bottom",
                 bbox=dict(boxstyle="round,pad=0.25", fc="white", ec="0.7", alpha=0.9))
    ax3.set_xlabel("x [mm]", fontsize=10)
    ax3.set_ylabel("y [mm]", fontsize=10)
    ax3.set_zlabel("z [mm]", fontsize=10)
    ax3.tick_params(labelsize=8)
    ax3.set_title("3D tool path", fontsize=11)
    ax2.set_xlabel("x [mm]", fontsize=10)
    ax2.set_ylabel("y [mm]", fontsize=10)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, alpha=0.3)
    ax2.tick_params(labelsize=9)
    ax2.set_title("seen from above (x-y)", fontsize=11)
    leg = ax2.legend(fontsize=8, loc="upper right", framealpha=0.9)
    for h in getattr(leg, "legend_handles", getattr(leg, "legendHandles", [])):
        if hasattr(h, "set_sizes"):  # legend markers at full size, however small on the plot
            h.set_sizes([30.0])
            h.set_alpha(1.0)
    _title(fig, "Tool path coloured by feed", summary)
    return fig


# --------------------------------------------------------------------------------------------
# Report page
# --------------------------------------------------------------------------------------------


def _overview_lines(columns: Mapping[str, np.ndarray], summary: Mapping | None) -> list[str]:
    s = dict(summary or {})
    t = np.asarray(columns.get("t_s", np.zeros(0)))
    out = []

    def row(k, v):
        out.append(f"{k:<17}{v}")

    prog = str(s.get("program") or "(unknown)")
    row("program", prog if len(prog) <= 44 else "…" + prog[-43:])
    if "planner" in s:
        row("planner", s["planner"])
    if "feasible" in s:
        row("verdict", "feasible" if s["feasible"] else "NOT FEASIBLE")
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
        lim = limits_from_summary(summary)
        rv, ra = _ratios(columns, lim)
        line = np.asarray(columns["line"])
        pr = {}
        for j in JOINTS:
            if not rv[j].size:
                continue
            iv, ia = int(np.argmax(rv[j])), int(np.argmax(ra[j]))
            pr[j] = dict(speed=float(rv[j][iv]), speed_line=int(line[iv]), acceleration=float(ra[j][ia]),
                         acceleration_line=int(line[ia]))
    out.append(f"  {'joint':<7}{'speed':>9}{'line':>7}{'accel.':>10}{'line':>7}")
    for j in JOINTS:
        d = pr.get(j, {}) if isinstance(pr, Mapping) else {}
        sp, ac = d.get("speed"), d.get("acceleration")
        out.append(f"  {JOINT_LABELS[j]:<7}{'' if sp is None else f'{100 * sp:.1f} %':>9}{d.get('speed_line', ''):>7}"
                   f"{'' if ac is None else f'{100 * ac:.1f} %':>10}{d.get('acceleration_line', ''):>7}")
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
            out.append(f"  line {v.get('line', '?')}: {v.get('quantity', '?')} {'' if val is None else _g(val)}"
                       f" {u} > {'' if limv is None else _g(limv)} {u}" + ("" if tt is None else f" at {tt:.3f} s"))
        else:
            out.append(f"  {v}")
    if not viol:
        out.append("  none: every sample is within the machine's limits")
    return out


def figure_summary(columns: Mapping[str, np.ndarray], summary: Mapping | None = None):
    """A text page: program, verdict, cycle time, peak ratios, feed adherence, warnings, violations."""
    fig = _new_figure((11.69, 8.27))  # A4 landscape
    fig.text(0.04, 0.95, "orthoglide-cam report", fontsize=18, fontweight="bold", va="top")
    fig.text(0.04, 0.88, "\n".join(_overview_lines(columns, summary)), fontsize=10, family="monospace", va="top",
             linespacing=1.4)
    fig.text(0.47, 0.88, "\n".join(_issue_lines(summary)), fontsize=9, family="monospace", va="top",
             linespacing=1.35)
    fig.text(0.04, 0.03, "Pages: 2 tool tip vs time · 3 joints vs time · 4 share of the joint limits · "
             "5 tool path coloured by feed.  Units: SI unless an axis says otherwise.", fontsize=8, color="0.35")
    return fig


# --------------------------------------------------------------------------------------------
# Files
# --------------------------------------------------------------------------------------------

_BUILDERS = {"tip": figure_tip, "joints": figure_joints, "limits": figure_limits, "path": figure_path}


def write_plots(columns: Mapping[str, np.ndarray], summary: Mapping | None, out_dir: str | os.PathLike, stem: str,
                fmt: str = "png") -> list[Path]:
    """Draw every figure of a table and write it into ``out_dir``; returns the paths written.

    ``fmt="png"``: STEM.tip.png, STEM.joints.png, STEM.limits.png, STEM.path.png. ``fmt="pdf"``:
    one STEM.report.pdf, a summary page then the four figures. ``"none"`` writes nothing.
    Each file is written to a temporary and renamed into place (no partial file on error).
    """
    if fmt == "none":
        return []
    if fmt not in ("png", "pdf"):
        raise ValueError(f"unknown plot format {fmt!r}; expected png, pdf or none")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if fmt == "png":
        for name in FIGURES:
            fig = _BUILDERS[name](columns, summary)
            path = out_dir / f"{stem}.{name}.png"
            with atomic_path(path) as tmp:
                fig.savefig(tmp, format="png", dpi=PNG_DPI, metadata={"Software": None})
            written.append(path)
        return written
    from matplotlib.backends.backend_pdf import PdfPages

    path = out_dir / f"{stem}.report.pdf"
    with atomic_path(path) as tmp:
        with PdfPages(tmp, metadata={"Creator": "orthoglide-cam", "Producer": None, "CreationDate": None}) as pdf:
            pdf.savefig(figure_summary(columns, summary))
            for name in FIGURES:
                pdf.savefig(_BUILDERS[name](columns, summary))
    written.append(path)
    return written


def plot_table(table: str | os.PathLike, out_dir: str | os.PathLike | None = None, fmt: str = "png",
               summary: Mapping | None = None) -> list[Path]:
    """Read a table (csv/npz/mat) and its summary, if any, and write its figures beside it.

    Backs ``orthoglide-cam plot TABLE``: ``out_dir`` defaults to the table's folder.
    """
    from .output import read_summary, read_table

    p = Path(table)
    cols = read_table(p)
    if summary is None:
        summary = read_summary(p)
    return write_plots(cols, summary, p.parent if out_dir is None else out_dir, p.stem, fmt)
