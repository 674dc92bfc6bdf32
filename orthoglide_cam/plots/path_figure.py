"""The tool path figure: the tip's path in 3D and seen from above, coloured by feed.

Blends and slowed corners (``summary["corners"]``) are marked; long paths are drawn through at
most :data:`MAX_PATH_POINTS` points spread along the arc length.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from .draw import TableLike, column, figure_title, new_figure

__all__ = ["figure_path", "MAX_PATH_POINTS"]

#: Most points of the drawn 3D path (picked along the arc length).
MAX_PATH_POINTS = 20000
#: The colour scale of the path ends at this percentile of the tip speed over time [%].
FEED_COLOUR_PERCENTILE = 95.0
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


def figure_path(table: TableLike, summary: Mapping | None = None):
    """The tool-tip path in 3D [mm] and seen from above (x-y), coloured by the tip speed [mm/s].

    Corner blends listed in ``summary["corners"]`` are marked (dots), the slowed ones with red
    crosses; without that list the counts ``blends`` and ``slowed_corners`` are printed. Start
    and end are marked. Returns a matplotlib Figure.
    """
    P = np.column_stack([column(table, f"{a}_m") for a in "xyz"]) * 1e3
    V = np.column_stack([column(table, f"{a}_dot_m_s") for a in "xyz"])
    speed = np.linalg.norm(V, axis=1) * 1e3
    idx = _path_indices(P, MAX_PATH_POINTS)
    Pd, sd = P[idx], speed[idx]
    fig = new_figure()
    from matplotlib import colormaps  # (imported when first drawn: see draw.new_figure)
    from matplotlib.collections import LineCollection
    from matplotlib.colors import ListedColormap, Normalize
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    gs = fig.add_gridspec(1, 2, width_ratios=[1.25, 1.0])
    ax3 = fig.add_subplot(gs[0, 0], projection="3d")
    ax2 = fig.add_subplot(gs[0, 1])
    # Colour scale up to a high percentile of the samples (= of the time), so that short rapid
    # moves do not squash the cutting feeds into one colour; faster stretches get the top colour.
    top = float(np.percentile(speed, FEED_COLOUR_PERCENTILE)) if speed.size else 0.0
    vmax = top if top > 0 else (float(speed.max()) if speed.size and speed.max() > 0 else 1.0)
    extend = "max" if speed.size and speed.max() > vmax * 1.001 else "neither"
    norm = Normalize(vmin=0.0, vmax=vmax)
    # plasma without its palest end, which vanishes on the light 3D panes
    cmap = ListedColormap(colormaps["plasma"](np.linspace(0.0, 0.88, 256)))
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
    figure_title(fig, "Tool path coloured by feed", summary)
    return fig

