"""The tool path figure: the tip's path in 3D and seen from above, coloured by feed.

The colour scale spans the cutting feeds: rapid and approach/return moves
(:func:`~orthoglide_cam.plots.draw.rapid_mask`) are drawn apart, thin and grey. Blends and slowed
corners (``summary["corners"]``) are marked, and each violation where its worst sample is; long
paths are drawn through at most :data:`MAX_PATH_POINTS` points spread along the arc length.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from .draw import (
    RAPID_COLOUR, RED, TableLike, column, figure_title, layout, line_name, new_figure, rapid_mask, tip_speed_mm_s,
)

__all__ = ["figure_path", "path_layout", "MAX_PATH_POINTS"]

#: Most points of the drawn 3D path (picked along the arc length).
MAX_PATH_POINTS = 5000
#: Violations marked on the path, at most (the first in time).
MAX_PATH_VIOLATIONS = 12
#: Up to this many corners get full-size markers; more get smaller, fainter ones.
CORNER_MARKERS_FULL = 100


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


def _segments(P: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The segments (m, 2, 3) between consecutive points whose both ends are kept."""
    both = keep[1:] & keep[:-1]
    return np.stack([P[:-1][both], P[1:][both]], axis=1)


def path_layout():
    """The path figure's figure, 3D axes and axes seen from above, without data, their ticks'
    style set (:func:`.draw.layout`)."""
    fig = new_figure()
    ax3 = fig.add_axes((0.0, 0.13, 0.54, 0.78), projection="3d")
    ax2 = fig.add_axes((0.585, 0.13, 0.395, 0.77))
    ax3.tick_params(labelsize=8)
    ax2.grid(True, alpha=0.3)
    ax2.tick_params(labelsize=9)
    return fig, ax3, ax2


def figure_path(table: TableLike, summary: Mapping | None = None):
    """The tool-tip path in 3D [mm] and seen from above (x-y), coloured by the tip speed [mm/s].

    The colour scale runs from 0 to the fastest cutting speed; rapid and approach/return moves
    are thin grey lines. Corner blends listed in ``summary["corners"]`` are marked (dots), the
    slowed ones with red crosses; without that list the counts ``blends`` and ``slowed_corners``
    are printed. Each violation is a red marker named with its line, at its worst sample. Start
    and end are marked. Returns a matplotlib Figure.
    """
    s = summary if isinstance(summary, Mapping) else {}
    t = column(table, "t_s")
    P = np.column_stack([column(table, f"{a}_m") for a in "xyz"]) * 1e3
    speed = tip_speed_mm_s(table)
    rapid = rapid_mask(table, speed)
    idx = _path_indices(P, MAX_PATH_POINTS)
    edges = np.flatnonzero(np.diff(rapid.astype(np.int8)))  # keep the joins of cutting and rapid
    idx = np.unique(np.concatenate([idx, edges, edges + 1])).astype(np.int64)
    idx = idx[idx < P.shape[0]]
    Pd, sd, rd = P[idx], speed[idx], rapid[idx]
    fig, ax3, ax2 = layout("path", path_layout)
    from matplotlib import colormaps  # (imported when first drawn: see draw.new_figure)
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap, Normalize
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    # the colour scale: the cutting feeds (rapids, far faster, would squash them into one colour)
    cut = speed[~rapid]
    vmax = float(cut.max()) if cut.size and cut.max() > 0 else (float(speed.max()) if speed.size and speed.max() > 0
                                                                  else 1.0)
    norm = Normalize(vmin=0.0, vmax=vmax)
    # plasma without its palest end, which vanishes on the light 3D panes
    cmap = ListedColormap(colormaps["plasma"](np.linspace(0.0, 0.88, 256)))
    if Pd.shape[0] >= 2:
        seg_speed = 0.5 * (sd[1:] + sd[:-1])[~rd[1:] & ~rd[:-1]]
        segs = _segments(Pd, ~rd)
        lc2 = LineCollection(segs[:, :, :2], cmap=cmap, norm=norm, linewidths=1.6, gid="cutting")
        lc2.set_array(seg_speed)
        ax2.add_collection(lc2)
        if segs.shape[0]:
            lc3 = Line3DCollection(segs, cmap=cmap, norm=norm, linewidths=1.6)
            lc3.set_array(seg_speed)
            ax3.add_collection3d(lc3)
        rsegs = _segments(Pd, rd)
        if rsegs.shape[0]:
            ax3.add_collection3d(Line3DCollection(rsegs, colors=RAPID_COLOUR, linewidths=0.8))
            ax2.add_collection(LineCollection(rsegs[:, :, :2], colors=RAPID_COLOUR, linewidths=0.8, gid="rapid",
                                              label=f"rapid, approach/return (up to {speed.max():.0f} mm/s)"))
        cax = fig.add_axes((0.05, 0.06, 0.45, 0.022))
        cb = fig.colorbar(lc2, cax=cax, orientation="horizontal")
        cb.set_label("tip speed while cutting [mm/s] (the scale's top: the fastest cutting speed)", fontsize=10)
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
    corners = s.get("corners")
    nb, ns = s.get("blends"), s.get("slowed_corners")
    if isinstance(corners, Sequence) and corners and all(isinstance(c, Mapping) for c in corners):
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
                ax.scatter(*C[slowed, :dims].T, s=max(ss, 8.0), marker="x", color=RED,
                           linewidth=1.5 if ns_ <= CORNER_MARKERS_FULL else 0.8,
                           label=f"slowed corner ({ns_})", zorder=6)
    _mark_violations(ax3, ax2, t, P, s)
    note = []
    if nb is not None:
        note.append(f"blends: {nb}")
    if ns is not None:
        note.append(f"slowed corners: {ns}")
    if s.get("path_length_m") is not None:
        note.append(f"path: {s['path_length_m'] * 1e3:.1f} mm")
    if note:
        ax2.text(0.01, 0.01, "   ".join(note), transform=ax2.transAxes, fontsize=9, va="bottom",
                 bbox=dict(boxstyle="round,pad=0.25", fc="white", ec="0.7", alpha=0.9))
    ax3.set_xlabel("x [mm]", fontsize=10)
    ax3.set_ylabel("y [mm]", fontsize=10)
    ax3.set_zlabel("z [mm]", fontsize=10)
    ax3.set_title("3D tool path", fontsize=11)
    ax2.set_xlabel("x [mm]", fontsize=10)
    ax2.set_ylabel("y [mm]", fontsize=10)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_title("seen from above (x-y)", fontsize=11, loc="left")
    handles, labels = ax2.get_legend_handles_labels()
    leg = fig.legend(handles, labels, fontsize=8.5, loc="lower right", bbox_to_anchor=(0.995, 0.005), ncols=3,
                     frameon=False, columnspacing=1.2)
    for h in getattr(leg, "legend_handles", getattr(leg, "legendHandles", [])):
        if hasattr(h, "set_sizes"):  # legend markers at full size, however small on the plot
            h.set_sizes([30.0])
            h.set_alpha(1.0)
    figure_title(fig, "Tool path coloured by feed", summary)
    return fig


def _mark_violations(ax3, ax2, t: np.ndarray, P: np.ndarray, s: Mapping) -> None:
    """A red marker at each violation's worst sample, named with its line and what it breaks."""
    viol = [v for v in (s.get("violations") or []) if isinstance(v, Mapping)
            and isinstance(v.get("time_s"), (int, float)) and np.isfinite(v["time_s"])]
    if not viol or not t.size:
        return
    viol = viol[:MAX_PATH_VIOLATIONS]
    i = np.clip(np.searchsorted(t, [float(v["time_s"]) for v in viol]), 0, t.size - 1)
    Q = P[i]
    for ax, dims in ((ax3, 3), (ax2, 2)):
        ax.scatter(*Q[:, :dims].T, s=110, marker="X", color=RED, edgecolor="white", linewidth=0.8, zorder=8,
                   label=f"violation ({len(viol)})", gid="violation")
    seen = set()
    for v, q in zip(viol, Q):
        key = (round(float(q[0]), 1), round(float(q[1]), 1))
        text = f"{line_name(v.get('line'))}: {v.get('quantity', '?')}"
        if (key, text) in seen:
            continue
        seen.add((key, text))
        ax2.annotate(text, xy=(q[0], q[1]), xytext=(8, 8 + 12 * (len(seen) - 1) % 48), textcoords="offset points",
                     fontsize=8, color=RED, fontweight="bold", zorder=9,
                     bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=RED, alpha=0.85, linewidth=0.6))
