"""Figures of a table against time: the tool tip, the joints, and the share of the joint limits.

- :func:`figure_tip`: tool-tip position and orientation, their rates and accelerations vs time;
- :func:`figure_joints`: joint positions, rates and accelerations vs time;
- :func:`figure_limits`: the share of each joint's speed and acceleration limit in use vs time,
  the G-code lines of the peaks named.

Each takes the table (a :class:`~orthoglide_cam.table.Table`, or anything indexable by column
name) and the summary (its JSON form, a Mapping) or None, and returns a matplotlib Figure; the
limits drawn are the summary's machine's (:func:`~orthoglide_cam.plots.draw.machine_limits`).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..limits import DEG_PER_RAD
from ..machine import JOINT_NAMES
from .draw import (
    AXIS_COLOURS, JOINT_COLOURS, JOINT_LABELS, LIMIT_STYLE, LIMIT_VIEW_FACTOR, TableLike, column, extent,
    figure_title, fmt_g, joint_ratios, limit_lines, machine_limits, new_figure, off_scale, plot_decimated,
    style_axes,
)  # fmt: skip

__all__ = ["figure_tip", "figure_joints", "figure_limits"]


def figure_tip(table: TableLike, summary: Mapping | None = None):
    """Tool-tip position [mm] and orientation [deg], their rates and accelerations vs time [s].

    Left: x, y, z with the tip speed |v| and acceleration |a| against the Cartesian limits.
    Right: alpha, beta against their range, their rates against the angular limits. Returns a
    matplotlib Figure.
    """
    lim = machine_limits(summary)
    t = column(table, "t_s")
    fig = new_figure()
    axs = fig.subplots(3, 2, sharex=True)
    # position
    ax = axs[0, 0]
    for a in "xyz":
        plot_decimated(ax, t, column(table, f"{a}_m") * 1e3, f"{a}", color=AXIS_COLOURS[a])
    style_axes(ax, "tip position [mm]")
    ax.set_title("tool tip: translation", fontsize=11)
    # velocity and acceleration, each axis and the norm against its limit
    for row, (suffix, dots, norm, limit, unit, label) in enumerate((
            ("dot_m_s", r"\dot", "|v|", lim.tip_speed, "m/s", "tip velocity [m/s]"),
            ("ddot_m_s2", r"\ddot", "|a|", lim.tip_accel, "m/s²", "tip acceleration [m/s²]")), start=1):
        ax = axs[row, 0]
        comp = np.stack([column(table, f"{a}_{suffix}") for a in "xyz"])
        for i, a in enumerate("xyz"):
            plot_decimated(ax, t, comp[i], rf"${dots} {a}$", color=AXIS_COLOURS[a])
        mag = np.sqrt((comp**2).sum(axis=0))
        plot_decimated(ax, t, mag, norm, color="k", linewidth=1.4)
        limit_lines(ax, [limit], extent(mag, comp), "limit", unit)
        style_axes(ax, label, xlabel=row == 2)
    # orientation
    ax = axs[0, 1]
    ang = {a: column(table, f"{a}_rad") for a in ("alpha", "beta")}
    for a, y in ang.items():
        plot_decimated(ax, t, y * DEG_PER_RAD, a, color=AXIS_COLOURS[a])
    rng = sorted({*lim.alpha_range_rad, *lim.beta_range_rad})
    limit_lines(ax, [rng[0] * DEG_PER_RAD, rng[-1] * DEG_PER_RAD], extent(*(y * DEG_PER_RAD for y in ang.values())),
                 "range", "deg")
    style_axes(ax, "orientation [deg]")
    ax.set_title("tool tip: orientation", fontsize=11)
    ax = axs[1, 1]
    w = [column(table, f"{a}_dot_rad_s") for a in ("alpha", "beta")]
    for a, y in zip(("alpha", "beta"), w):
        plot_decimated(ax, t, y, rf"$\dot\{a}$", color=AXIS_COLOURS[a])
    limit_lines(ax, [-lim.ang_speed, lim.ang_speed], extent(*w), "limit", "rad/s")
    style_axes(ax, "angular rate [rad/s]")
    ax = axs[2, 1]
    wd = [column(table, f"{a}_ddot_rad_s2") for a in ("alpha", "beta")]
    for a, y in zip(("alpha", "beta"), wd):
        plot_decimated(ax, t, y, rf"$\ddot\{a}$", color=AXIS_COLOURS[a])
    limit_lines(ax, [-lim.ang_accel, lim.ang_accel], extent(*wd), "limit", "rad/s²")
    style_axes(ax, "angular acceleration [rad/s²]", xlabel=True)
    figure_title(fig, "Tool tip vs time", summary)
    return fig




def figure_joints(table: TableLike, summary: Mapping | None = None):
    """Joint positions (θ [deg], ρ [mm]), rates and accelerations (SI) vs time [s], with limits.

    Left column the wrist joints θ1, θ2 (rates in rad/s, rad/s²), right column the prismatic
    joints ρ1..ρ3 (rates in m/s, m/s²). Returns a matplotlib Figure.
    """
    lim = machine_limits(summary)
    t = column(table, "t_s")
    fig = new_figure()
    axs = fig.subplots(3, 2, sharex=True)
    groups = (("theta1", "theta2"), ("rho1", "rho2", "rho3"))
    for c, names in enumerate(groups):
        wrist = c == 0
        scale, punit = (DEG_PER_RAD, "deg") if wrist else (1e3, "mm")
        vunit, aunit = ("rad/s", "rad/s²") if wrist else ("m/s", "m/s²")
        base = "rad" if wrist else "m"
        q = [column(table, f"{n}_{base}") * scale for n in names]
        qd = [column(table, f"{n}_dot_{base}_s") for n in names]
        qdd = [column(table, f"{n}_ddot_{base}_s2") for n in names]
        ax = axs[0, c]
        for n, y in zip(names, q):
            plot_decimated(ax, t, y, JOINT_LABELS[n], color=JOINT_COLOURS[n])
        ranges = [lim.joint_name_range(n) for n in names]
        lo, hi = min(r[0] for r in ranges) * scale, max(r[1] for r in ranges) * scale
        if wrist:
            limit_lines(ax, [lo, hi], extent(*q), "range", punit)
            ax.set_title("wrist joints θ1, θ2", fontsize=11)
        else:
            span = max(extent(*q), 1e-9)
            qmin = min(float(np.min(y)) for y in q) if q[0].size else 0.0
            qmax = max(float(np.max(y)) for y in q) if q[0].size else 0.0
            # positions sit far from zero: judge "off scale" on the distance to the data range
            off = [v for v in (lo, hi) if min(abs(v - qmin), abs(v - qmax)) > LIMIT_VIEW_FACTOR * max(qmax - qmin, 1e-3 * span)]
            if off:
                off_scale(ax, f"stroke {fmt_g(lo)} … {fmt_g(hi)} mm (off scale)")
            else:
                ax.axhline(lo, label=f"stroke {fmt_g(lo)} … {fmt_g(hi)} mm", **LIMIT_STYLE)
                ax.axhline(hi, **LIMIT_STYLE)
            ax.set_title("prismatic joints ρ1, ρ2, ρ3", fontsize=11)
        style_axes(ax, f"position [{punit}]")
        vl = lim.joint_name_speed(names[0])
        al = lim.joint_name_accel(names[0])
        ax = axs[1, c]
        for n, y in zip(names, qd):
            plot_decimated(ax, t, y, f"{JOINT_LABELS[n]} rate", color=JOINT_COLOURS[n])
        limit_lines(ax, [-vl, vl], extent(*qd), "limit", vunit)
        style_axes(ax, f"rate [{vunit}]")
        ax = axs[2, c]
        for n, y in zip(names, qdd):
            plot_decimated(ax, t, y, f"{JOINT_LABELS[n]} accel.", color=JOINT_COLOURS[n])
        limit_lines(ax, [-al, al], extent(*qdd), "limit", aunit)
        style_axes(ax, f"acceleration [{aunit}]", xlabel=True)
    figure_title(fig, "Joints vs time", summary)
    return fig




def _line_name(line: int) -> str:
    return "approach/return" if line == 0 else f"line {line}"




def figure_limits(table: TableLike, summary: Mapping | None = None):
    """Share of each joint's speed limit |q̇|/q̇max and acceleration limit |q̈|/q̈max vs time.

    The limit (1.0) is a red line; each joint's peak is marked and named with its G-code line
    in the legend, and the highest peak of each panel is annotated. A speed scale K < 1 from
    the summary is drawn as a dotted line (the planner's cap). Returns a matplotlib Figure.
    """
    lim = machine_limits(summary)
    t = column(table, "t_s")
    line = np.asarray(table["line"])
    rv, ra = joint_ratios(table, lim)
    fig = new_figure()
    axs = fig.subplots(2, 1, sharex=True)
    k = (summary or {}).get("speed_scale")
    for ax, ratios, what in ((axs[0], rv, "speed"), (axs[1], ra, "acceleration")):
        top = (-1.0, None, None, None)
        for n in JOINT_NAMES:
            r = ratios[n]
            plot_decimated(ax, t, r, None, color=JOINT_COLOURS[n], linewidth=0.9, alpha=0.85)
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
    figure_title(fig, "Joint limits in use", summary)
    return fig

