"""Figures of a table against time: the tool tip and the joints.

- :func:`figure_tip`: tool-tip position and orientation, the wrist centre against its workspace
  box, the legs' singularity margin, the tip speed and acceleration, the angular rates;
- :func:`figure_joints`: joint positions, rates and accelerations vs time.

Each takes the table (a :class:`~orthoglide_cam.table.Table`, or anything indexable by column
name) and the summary (its JSON form, a Mapping) or None, and returns a matplotlib Figure; the
limits drawn are the summary's machine's (:func:`~orthoglide_cam.plots.draw.machine_limits`), a
limit the program breaks always drawn, and each violation's span marked
(:mod:`~orthoglide_cam.plots.marks`). Speeds are in mm/s (rad/s for angles), accelerations in
m/s² (rad/s²).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..limits import DEG_PER_RAD, Limits
from .digest import decimate_indices
from .draw import (
    AXIS_COLOURS, JOINT_COLOURS, JOINT_LABELS, LIMIT_STYLE, LIMIT_VIEW_FACTOR, LINE_POINTS, RAPID_COLOUR, TableLike, column,
    extent, figure_title, fmt_g, layout, limit_lines, machine_of, off_scale, panels, plot_band, plot_line,
    rapid_mask, style_axes, tip_speed_mm_s,
)  # fmt: skip
from .marks import broken_quantities, mark_violations, violation_spans

__all__ = ["figure_tip", "figure_joints", "tip_layout", "joints_layout"]

#: The orientation angles' letters, in the names of their rates and accelerations.
GREEK = {"alpha": "α", "beta": "β"}
#: The tip speed panel's top is this multiple of the fastest cutting speed (faster moves: off scale).
SPEED_VIEW_FACTOR = 1.25


def range_lines(ax, lo: float, hi: float, data: list[np.ndarray], label: str, unit: str, *, force: bool = False,
                color=None) -> None:
    """A range [lo, hi] drawn as two limit lines, or named off scale when far from the data."""
    finite = [y[np.isfinite(y)] for y in data]
    finite = [y for y in finite if y.size]
    style = dict(LIMIT_STYLE, **({"color": color} if color else {}))
    text = f"{label} {fmt_g(lo)} … {fmt_g(hi)} {unit}"
    if finite and not force:
        dmin, dmax = min(float(y.min()) for y in finite), max(float(y.max()) for y in finite)
        span = dmax - dmin
        # (flat data: the range squashes nothing and is drawn)
        if span > 0.01 * (hi - lo) and min(abs(lo - dmin), abs(lo - dmax), abs(hi - dmin), abs(hi - dmax)) > LIMIT_VIEW_FACTOR * span and \
                lo < dmin and hi > dmax:
            ax.plot([], [], label=text + " (off scale)", **style)
            return
    ax.axhline(lo, label=text, **style)
    ax.axhline(hi, **style)


def _mark(axs, table, summary) -> None:
    spans = violation_spans(table, summary)
    for r, row in enumerate(axs):
        for ax in row:
            mark_violations(ax, spans, names=r == 0, legend=r == 0)


def _finish(axs, labels) -> None:
    for r, row in enumerate(axs):
        for c, ax in enumerate(row):
            style_axes(ax, labels[r][c], xlabel=r == len(axs) - 1)


def tip_layout():
    """The tip figure's panels, without data (:func:`.draw.layout`)."""
    return panels(4, 2)


def joints_layout():
    """The joints figure's panels, without data (:func:`.draw.layout`)."""
    return panels(3, 2)


def figure_tip(table: TableLike, summary: Mapping | None = None):
    """The tool tip and the workspace vs time [s], against the machine's limits.

    Left: tip position x, y, z [mm]; the wrist centre [mm] against the workspace box; the tip
    speed |v| [mm/s] (cutting in black, rapid and approach/return moves in grey; the scale is
    the cutting feeds'); |a| [m/s²]. Right: orientation α, β [deg] against their ranges; the
    legs' singularity margin against its minimum; the angular rates [rad/s] and accelerations.
    Returns a matplotlib Figure.
    """
    m = machine_of(summary)
    lim = Limits.from_machine(m)
    broken = broken_quantities(summary)
    t = column(table, "t_s")
    P = {a: column(table, f"{a}_m") for a in "xyz"}
    al, be = column(table, "alpha_rad"), column(table, "beta_rad")
    fig, axs = layout("tip", tip_layout)
    # mark first: the spans sit under the curves
    for ax in axs.ravel():
        ax.set_xlim(*((float(t[0]), float(t[-1])) if t.size > 1 and t[-1] > t[0] else (0.0, 1.0)))
    _mark(axs, table, summary)
    # position
    ax = axs[0, 0]
    for a in "xyz":
        plot_line(ax, t, P[a] * 1e3, a, color=AXIS_COLOURS[a])
    ax = axs[0, 1]
    ang = {"alpha": al * DEG_PER_RAD, "beta": be * DEG_PER_RAD}
    for a, y in ang.items():
        plot_line(ax, t, y, a, color=AXIS_COLOURS[a])
    ra, rb = (np.array(lim.alpha_range_rad) * DEG_PER_RAD, np.array(lim.beta_range_rad) * DEG_PER_RAD)
    if np.allclose(ra, rb):
        range_lines(ax, ra[0], ra[1], list(ang.values()), "range", "deg", force=bool({"alpha", "beta"} & broken))
    else:
        for a, r in (("alpha", ra), ("beta", rb)):
            range_lines(ax, r[0], r[1], [ang[a]], f"{a} range", "deg", force=a in broken, color=AXIS_COLOURS[a])
    # the wrist centre against its box; the legs' margin from the singularity
    sa, ca, sb, cb = np.sin(al), np.cos(al), np.sin(be), np.cos(be)
    lt = m.tool_length_m
    C = {"x": P["x"] + lt * sb, "y": P["y"] - lt * sa * cb, "z": P["z"] + lt * ca * cb}
    ax = axs[1, 0]
    for a in "xyz":
        plot_line(ax, t, C[a] * 1e3, f"centre {a}", color=AXIS_COLOURS[a])
    lo, hi = np.array(m.wrist_centre_min_m) * 1e3, np.array(m.wrist_centre_max_m) * 1e3
    wc = {f"wrist centre {a}" for a in "xyz"} & broken
    if np.allclose(lo, lo[0]) and np.allclose(hi, hi[0]):
        range_lines(ax, lo[0], hi[0], [C[a] * 1e3 for a in "xyz"], "workspace box", "mm", force=bool(wc))
    else:
        for i, a in enumerate("xyz"):
            range_lines(ax, lo[i], hi[i], [C[a] * 1e3], f"box {a}", "mm", force=f"wrist centre {a}" in wc,
                        color=AXIS_COLOURS[a])
    ax = axs[1, 1]
    with np.errstate(invalid="ignore"):
        legs = np.column_stack([column(table, f"rho{i}_m") - C[a] for i, a in zip((1, 2, 3), "xyz")])
        margin = np.nanmin(legs, axis=1) / m.leg_length_m if legs.size else np.zeros(0)
    plot_line(ax, t, margin, "leg margin (shortest leg projection / leg length)", color="C5")
    mmin = m.singularity_margin_min
    if "singularity margin" in broken or not margin.size or \
            np.nanmin(margin) - mmin <= LIMIT_VIEW_FACTOR * max(float(np.nanmax(margin) - np.nanmin(margin)), 1e-3):
        ax.axhline(mmin, label=f"minimum {fmt_g(mmin)}", **LIMIT_STYLE)
    else:
        off_scale(ax, f"minimum {fmt_g(mmin)} (off scale)")
    # tip speed, cutting and rapid apart, on the cutting feeds' scale
    ax = axs[2, 0]
    v = tip_speed_mm_s(table)
    rapid = rapid_mask(table, v)
    edges = np.flatnonzero(np.diff(rapid.astype(np.int8)))
    idx = np.unique(np.concatenate([decimate_indices(v, LINE_POINTS), edges, edges + 1])).astype(np.int64)
    vc, vr = np.where(rapid[idx], np.nan, v[idx]), np.where(rapid[idx], v[idx], np.nan)
    top_cut = float(np.nanmax(vc)) if np.isfinite(vc).any() else extent(v)
    top = SPEED_VIEW_FACTOR * top_cut if top_cut > 0 else 1.0
    vmax = extent(v)
    if np.isfinite(vr).any():
        ax.plot(t[idx], vr, color=RAPID_COLOUR, linewidth=1.0,
                label=f"rapid, approach/return: ≤ {vmax:.0f} mm/s{' (off scale)' if vmax > top * 1.001 else ''}")
    ax.plot(t[idx], vc, color="k", linewidth=1.2, label=f"cutting: ≤ {top_cut:.1f} mm/s")
    vlim = lim.tip_speed * 1e3
    if vlim <= top or vmax <= top * 1.001:
        ax.axhline(vlim, label=f"limit {fmt_g(vlim)} mm/s", **LIMIT_STYLE)
        top = max(top, vlim * 1.05) if vmax > top * 1.001 else max(top, vmax * 1.05, vlim * 1.05)
    else:
        off_scale(ax, f"limit {fmt_g(vlim)} mm/s (off scale)")
    ax.set_ylim(0.0, top)
    ax = axs[3, 0]
    acc = np.sqrt(sum(column(table, f"{a}_ddot_m_s2") ** 2 for a in "xyz"))
    plot_band(ax, t, acc, "|a| (band: min-max)", color="k", alpha=0.55)
    limit_lines(ax, [lim.tip_accel], extent(acc), "limit", "m/s²")
    ax.set_ylim(bottom=0.0)
    # angular rates
    ax = axs[2, 1]
    w = {a: column(table, f"{a}_dot_rad_s") for a in ("alpha", "beta")}
    for a, y in w.items():
        plot_line(ax, t, y, f"{GREEK[a]} rate", color=AXIS_COLOURS[a])  # (as the joints': no mathtext to parse)
    limit_lines(ax, [-lim.ang_speed, lim.ang_speed], extent(*w.values()), "limit", "rad/s")
    ax = axs[3, 1]
    for a in ("alpha", "beta"):
        plot_band(ax, t, column(table, f"{a}_ddot_rad_s2"), f"{GREEK[a]} accel.", color=AXIS_COLOURS[a], alpha=0.45)
    limit_lines(ax, [-lim.ang_accel, lim.ang_accel],
                extent(*(column(table, f"{a}_ddot_rad_s2") for a in ("alpha", "beta"))), "limit", "rad/s²")
    _finish(axs, (("tip position [mm]", "orientation [deg]"), ("wrist centre [mm]", "leg margin [share of leg]"),
                  ("tip speed [mm/s]", "angular rate [rad/s]"), ("tip acceleration [m/s²]",
                                                                 "angular acceleration [rad/s²]")))
    fig.text(0.28, 0.918, "tool tip: translation, workspace, speed", ha="center", fontsize=11)
    fig.text(0.77, 0.918, "tool tip: orientation, singularity, angular rates", ha="center", fontsize=11)
    figure_title(fig, "Tool tip vs time", summary)
    return fig


def figure_joints(table: TableLike, summary: Mapping | None = None):
    """Joint positions (θ [deg], ρ [mm]), rates (rad/s, mm/s) and accelerations (rad/s², m/s²)
    vs time [s], with their limits.

    Left column the wrist joints θ1, θ2, right column the prismatic joints ρ1..ρ3. Returns a
    matplotlib Figure.
    """
    lim = Limits.from_machine(machine_of(summary))
    broken = broken_quantities(summary)
    t = column(table, "t_s")
    fig, axs = layout("joints", joints_layout)
    for ax in axs.ravel():
        ax.set_xlim(*((float(t[0]), float(t[-1])) if t.size > 1 and t[-1] > t[0] else (0.0, 1.0)))
    _mark(axs, table, summary)
    groups = (("theta1", "theta2"), ("rho1", "rho2", "rho3"))
    labels = []
    for c, names in enumerate(groups):
        wrist = c == 0
        scale, punit = (DEG_PER_RAD, "deg") if wrist else (1e3, "mm")
        vscale, vunit, aunit = (1.0, "rad/s", "rad/s²") if wrist else (1e3, "mm/s", "m/s²")
        base = "rad" if wrist else "m"
        q = [column(table, f"{n}_{base}") * scale for n in names]
        ax = axs[0, c]
        for n, y in zip(names, q):
            plot_line(ax, t, y, JOINT_LABELS[n], color=JOINT_COLOURS[n])
        ranges = [np.array(lim.joint_name_range(n)) * scale for n in names]
        hit = {f"{n} range" for n in names} & broken
        if all(np.allclose(r, ranges[0]) for r in ranges):
            range_lines(ax, ranges[0][0], ranges[0][1], q, "range" if wrist else "stroke", punit, force=bool(hit))
        else:
            for n, r, y in zip(names, ranges, q):
                range_lines(ax, r[0], r[1], [y], f"{JOINT_LABELS[n]} range", punit, force=f"{n} range" in hit,
                            color=JOINT_COLOURS[n])
        vl = lim.joint_name_speed(names[0]) * vscale
        al = lim.joint_name_accel(names[0])
        ax = axs[1, c]
        qd = [column(table, f"{n}_dot_{base}_s") * vscale for n in names]
        for n, y in zip(names, qd):
            plot_line(ax, t, y, f"{JOINT_LABELS[n]} rate", color=JOINT_COLOURS[n])
        limit_lines(ax, [-vl, vl], extent(*qd), "limit", vunit, force=bool({f"{n} speed" for n in names} & broken))
        ax = axs[2, c]
        qdd = [column(table, f"{n}_ddot_{base}_s2") for n in names]
        for n, y in zip(names, qdd):
            plot_band(ax, t, y, f"{JOINT_LABELS[n]} accel.", color=JOINT_COLOURS[n], alpha=0.4)
        limit_lines(ax, [-al, al], extent(*qdd), "limit", aunit,
                    force=bool({f"{n} acceleration" for n in names} & broken))
        labels.append((f"position [{punit}]", f"rate [{vunit}]", f"acceleration [{aunit}]"))
    _finish(axs, tuple(zip(*labels)))
    fig.text(0.28, 0.918, "wrist joints θ1, θ2", ha="center", fontsize=11)
    fig.text(0.77, 0.918, "prismatic joints ρ1, ρ2, ρ3", ha="center", fontsize=11)
    figure_title(fig, "Joints vs time", summary)
    return fig
