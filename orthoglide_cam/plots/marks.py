"""Where a program breaks the machine's limits, marked on the figures against time.

Each violation of the summary (``line``, ``quantity``, ``time_s``: its worst sample) becomes a
red span over the samples of its G-code line around that time, a solid red line at the worst
sample, and, on the top panels, the line's name: what to edit is read off the time axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .draw import RED, TableLike, column, line_name

__all__ = ["Span", "violation_spans", "mark_violations", "broken_quantities", "MAX_SPANS"]

#: At most this many spans are drawn (the worst first); the summary lists them all.
MAX_SPANS = 60
#: Line names written over the spans of a panel, at most.
MAX_SPAN_LABELS = 8
#: A span narrower than this share of the time axis is widened to it, so that it shows.
MIN_SPAN_SHARE = 0.004
SPAN_GID = "violation"
WORST_GID = "violation-worst"


@dataclass(frozen=True)
class Span:
    """The samples of one G-code line that break limits: [t0_s, t1_s], the worst samples' times."""

    line: int
    t0_s: float
    t1_s: float
    worst_s: tuple[float, ...]
    quantities: tuple[str, ...]


def _violations(summary: Mapping | None) -> list[Mapping]:
    v = summary.get("violations") if isinstance(summary, Mapping) else None
    return [x for x in (v or []) if isinstance(x, Mapping)]


def broken_quantities(summary: Mapping | None) -> set[str]:
    """The quantities the program breaks ("rho1 speed", "wrist centre x", "alpha", ...)."""
    return {str(v.get("quantity")) for v in _violations(summary)}


def violation_spans(table: TableLike, summary: Mapping | None) -> list[Span]:
    """The spans of the violations that have a time, one per run of samples of a line."""
    t = column(table, "t_s")
    viol = [v for v in _violations(summary) if isinstance(v.get("time_s"), (int, float)) and np.isfinite(v["time_s"])]
    if not viol or not t.size:
        return []
    line = np.asarray(table["line"]).astype(np.int64)
    change = np.flatnonzero(np.diff(line) != 0) + 1
    starts, ends = np.concatenate([[0], change]), np.concatenate([change, [t.size]])
    run_line = line[starts]
    runs: dict[int, list[Mapping]] = {}
    for v in viol:
        i = int(np.clip(np.searchsorted(t, float(v["time_s"])), 0, t.size - 1))
        r = int(np.searchsorted(starts, i, side="right") - 1)
        mine = np.flatnonzero(run_line == v.get("line"))  # the violation's line's runs: the nearest
        if mine.size and run_line[r] != v.get("line"):
            gap = np.maximum(starts[mine] - i, i - (ends[mine] - 1))
            r = int(mine[np.argmin(gap)])
        runs.setdefault(r, []).append(v)
    spans = []
    for r, vs in sorted(runs.items())[:MAX_SPANS]:
        quantities = tuple(dict.fromkeys(str(v.get("quantity", "?")) for v in vs))
        spans.append(Span(int(line[starts[r]]), float(t[starts[r]]), float(t[ends[r] - 1]),
                          tuple(sorted({float(v["time_s"]) for v in vs}))[:3], quantities))
    return spans


def mark_violations(ax, spans: list[Span], *, names: bool = False, legend: bool = True) -> None:
    """Shade each span, draw its worst samples, and (``names``) write its line over the panel."""
    if not spans:
        return
    x0, x1 = ax.get_xlim() if ax.get_xlim() != (0.0, 1.0) else (spans[0].t0_s, spans[-1].t1_s)
    wmin = MIN_SPAN_SHARE * max(x1 - x0, 1e-9)
    for k, s in enumerate(spans):
        a, b = s.t0_s, s.t1_s
        if b - a < wmin:
            c = 0.5 * (a + b)
            a, b = c - wmin / 2, c + wmin / 2
        ax.axvspan(a, b, color=RED, alpha=0.13, linewidth=0, zorder=0.5, gid=SPAN_GID,
                   label="violation (its line)" if legend and k == 0 else None)
        for w in s.worst_s:
            ax.axvline(w, color=RED, linewidth=0.9, alpha=0.8, zorder=0.6, gid=WORST_GID)
        if names and k < MAX_SPAN_LABELS:
            ax.text(0.5 * (a + b), 0.97, line_name(s.line), transform=ax.get_xaxis_transform(), ha="center",
                    va="top", fontsize=8, color=RED, fontweight="bold",
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=RED, alpha=0.85, linewidth=0.6))
