"""The share of the joint limits in use vs time: what limits the program, and on which line.

:func:`figure_limits`: top |q̇|/q̇max of the five joints, then |q̈|/q̈max and the jerk's share
|Δq̈|/(dt jmax) (envelope bands per joint on long tables), the limit at 1, each joint's peak a
dot named with its G-code line in the legend, the approach/return moves shaded grey and each
violation's span red. The jerk panel shows at most :data:`JERK_VIEW` (a table planned without
the jerk limits reaches thousands of percent): the peaks beyond are triangles on its top edge.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..machine import JOINT_NAMES
from .draw import (
    AT_REST_SHARE, BAND_BINS, JOINT_COLOURS, JOINT_LABELS, LIMIT_STYLE, RED, TableLike, column, figure_title, grid, joint_ratios,
    grid_and_labels, layout, line_name, machine_limits, panels, plot_band, plot_line,
)  # fmt: skip
from .digest import accel_change
from .marks import mark_violations, violation_spans

__all__ = ["figure_limits", "limits_layout", "jerk_ratios", "PEAK_GID", "JERK_VIEW"]

PEAK_GID = "peak"
#: Bins of the acceleration shares' envelopes (each bin's maximum drawn as a step).
SHARE_BINS = 200
APPROACH_GID = "approach"
#: The jerk panel's top (a share): higher shares are clipped, their peaks marked on the edge.
JERK_VIEW = 1.5
DDOT_COLUMNS = tuple(f"{n}_ddot_{'rad' if n.startswith('theta') else 'm'}_s2" for n in JOINT_NAMES)


def _pct(share: float) -> str:
    """A share as a percentage: one decimal, none from 1,000 % on (the legend stays narrow)."""
    return f"{100 * share:,.0f} %" if share >= 10 else f"{100 * share:.1f} %"


def _period_s(table: TableLike, summary: Mapping | None) -> float:
    """The sampling period dt = 1 / rate [s]: the summary's rate, else the digest's period, else
    the table's median time step (NaN when none is known)."""
    rate = summary.get("rate_hz") if isinstance(summary, Mapping) else None
    if isinstance(rate, (int, float)) and not isinstance(rate, bool) and rate > 0:
        return 1.0 / float(rate)
    dt = getattr(table, "dt_s", float("nan"))
    if np.isfinite(dt) and dt > 0:
        return float(dt)
    t = column(table, "t_s")
    return float(np.median(np.diff(t))) if t.size > 1 else float("nan")


def jerk_ratios(table: TableLike, summary: Mapping | None = None) -> dict[str, np.ndarray]:
    """Per joint, per sample, the share of its jerk limit: |q̈[k] - q̈[k-1]| / dt / jmax (from
    rest before the first sample; dt = 1 / rate), the limits the summary's machine's. A
    :class:`~.digest.DigestTable`'s rows carry their change of acceleration from the whole
    table's sample before; any other table is taken as consecutive samples."""
    lim = machine_limits(summary)
    dt = _period_s(table, summary)
    da = getattr(table, "accel_change", None)
    if da is None:
        da = accel_change(np.column_stack([column(table, c) for c in DDOT_COLUMNS]))
    if not np.isfinite(dt) or dt <= 0:
        return {n: np.zeros(da.shape[0]) for n in JOINT_NAMES}
    return {n: da[:, j] / (dt * float(lim.joint_jerk[j])) for j, n in enumerate(JOINT_NAMES)}


def _approach_spans(t: np.ndarray, line: np.ndarray) -> list[tuple[float, float]]:
    """The time spans of line 0 (the inserted approach and return moves)."""
    z = np.concatenate([[False], line == 0, [False]]).astype(np.int8)
    d = np.diff(z)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends) if b > a]


def limits_layout():
    """The limits figure's panels, without data (:func:`.draw.layout`)."""
    return panels(3, 1, right=0.80, hspace=0.22, top=0.92)


def figure_limits(table: TableLike, summary: Mapping | None = None):
    """Share of each joint's speed limit |q̇|/q̇max, acceleration limit |q̈|/q̈max and jerk limit
    (:func:`jerk_ratios`) vs time.

    The limit (1.0) is a red line; each joint's peak is a dot, named with its G-code line in the
    legend ("approach/return" for line 0, "does not move" for a joint at rest), the highest peak
    of each panel annotated. The jerk panel shows up to :data:`JERK_VIEW` (150 %): a peak beyond
    is a triangle on its top edge, its share in the legend. A speed scale K < 1 from the summary
    is a dotted line (the planner's cap). Returns a matplotlib Figure.
    """
    lim = machine_limits(summary)
    t = column(table, "t_s")
    line = np.asarray(table["line"])
    rv, ra = joint_ratios(table, lim)
    rj = jerk_ratios(table, summary)
    fig, axs = layout("limits", limits_layout)
    axs = axs[:, 0]
    k = (summary or {}).get("speed_scale") if isinstance(summary, Mapping) else None
    t0, t1 = (float(t[0]), float(t[-1])) if t.size > 1 and t[-1] > t[0] else (0.0, 1.0)
    spans = violation_spans(table, summary)
    approach = _approach_spans(t, line)
    for r, (ax, ratios, what) in enumerate(((axs[0], rv, "speed"), (axs[1], ra, "acceleration"),
                                            (axs[2], rj, "jerk"))):
        view = JERK_VIEW if what == "jerk" else np.inf
        ax.set_xlim(t0, t1)
        for i, (a, b) in enumerate(approach):
            ax.axvspan(a, b, color="0.85", alpha=0.6, linewidth=0, zorder=0.4, gid=APPROACH_GID,
                       label="approach/return (line 0)" if i == 0 else None)
        mark_violations(ax, spans, names=r == 0)
        top = (-1.0, None, None, None)
        for n in JOINT_NAMES:
            y = ratios[n]
            if what != "speed":
                plot_band(ax, t, y, None, color=JOINT_COLOURS[n], alpha=0.12, edge=True,
                          bins=SHARE_BINS if y.size > 2 * BAND_BINS else BAND_BINS)
            else:
                plot_line(ax, t, y, None, color=JOINT_COLOURS[n], linewidth=0.9, alpha=0.85)
            if not y.size or not np.nanmax(y) > AT_REST_SHARE:
                ax.plot([], [], color=JOINT_COLOURS[n], label=f"{JOINT_LABELS[n]}: does not move")
                continue
            i = int(np.nanargmax(y))
            ln = int(line[i])
            # peaks on top of every band, with a white rim: each dot stays visible (beyond the
            # panel's top: a triangle on its edge)
            off = y[i] > view
            ax.plot([t[i]], [min(y[i], view)], marker="^" if off else "o", markersize=8 if off else 7,
                    color=JOINT_COLOURS[n], markeredgecolor="white", markeredgewidth=1.2, linestyle="none",
                    zorder=10, clip_on=False, gid=PEAK_GID,
                    label=f"{JOINT_LABELS[n]}: peak {_pct(y[i])} at {line_name(ln)}")
            if y[i] > top[0]:
                top = (float(y[i]), float(t[i]), ln, n)
        ax.axhline(1.0, label="limit (1.0 = 100 %)", **LIMIT_STYLE)
        if isinstance(k, (int, float)) and 0 < k < 1 and what == "speed":
            ax.axhline(k, color="0.4", linestyle=":", linewidth=1.2, label=f"speed scale K = {k:g}")
        if top[1] is not None:
            right = t1 > t0 and (top[1] - t0) > 0.6 * (t1 - t0)  # near the right edge: text on the left
            ax.annotate(f"{line_name(top[2])}\n{JOINT_LABELS[top[3]]} {_pct(top[0])}", xy=(top[1], min(top[0], view)),
                        xytext=(-14 if right else 14, -22), textcoords="offset points", fontsize=9,
                        ha="right" if right else "left", arrowprops=dict(arrowstyle="->", color="0.3"), zorder=11,
                        bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.6", alpha=0.9))
        ax.set_ylim(0, min(view, max(1.1, top[0] * 1.12 if top[0] > 0 else 1.1)))
        if top[0] > view:
            ax.text(0.995, 0.97, f"clipped at {100 * view:.0f} %: up to {100 * top[0]:,.0f} % (▲)", transform=ax.transAxes,
                    ha="right", va="top", fontsize=8.5, color=RED, zorder=12,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec=RED, alpha=0.9))
        sym = {"speed": "|q̇|", "acceleration": "|q̈|", "jerk": "|Δq̈|/dt"}[what]
        ax.set_ylabel(f"{what}: share of limit  {sym} / limit", fontsize=10)
        ax.set_title(f"share of the joint {what} limits", fontsize=11, loc="left")
        grid_and_labels(ax)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.005, 1.0), framealpha=0.9)
    axs[-1].set_xlabel("time t [s]", fontsize=10)
    figure_title(fig, "Joint limits in use", summary)
    return fig
