"""``--origin auto``: the program zero that places every programmed pose in the workspace with the
widest margin.

The program is read at origin 0 and once more at origin ``delta``; the difference says how far
each row's end moves with the origin (1 for program coordinates, 0 for G53, G28/G30 and the
machine file's other work offsets: :func:`moved_share`). The poses are every move's end and the
arcs' extremes (where the tip reaches an in-plane extreme, at the orientation there), with each
row's tool. For a translation ``t`` [m] of the origin, a pose's wrist centre is ``c0 + s * t``
(s: the moved share, per axis), and its margin [m] is the smallest of

- its distances to the faces of the wrist-centre cube (``[workspace] wrist_centre_*_mm``),
- its sliders' distances to their strokes, ``rho_i - rho_min`` and ``rho_max - rho_i`` with
  ``rho_i = c_i + sqrt(L^2 - c_j^2 - c_k^2)``,
- ``L (m - m_min)``, its leg margin ``m = min_i sqrt(L^2 - c_j^2 - c_k^2) / L`` above the
  machine's ``singularity_margin_min``.

The cube alone bounds ``t`` to a box, axis by axis: an empty box is a program too large for the
workspace (:class:`PlacementError`, its wrist-centre extent against the cube's, in mm). The
origin is the translation in that box that maximizes the smallest margin over all poses: a
pattern search from the box's centre (which is the optimum of the cube's faces alone) over the 26
directions of a cube, halving its step from a quarter of the box down to 0.1 um. The cube's, the
lower strokes' and the leg margin's terms are concave in ``t`` (the optimum found is the global
one for them; only the upper strokes, which the default machine's cube never reaches, are not),
and for the points that move fully with the origin they hold for the whole set once they hold
at its convex hull's vertices: a long program is reduced to those first, then every pose is
checked at the origin found (and the worst ones added, if one fell short). The orientation and
the wrist's joints do not depend on the origin and are left to the run's checks. A best margin
below zero is infeasible too (the translations that keep the poses in the cube all leave one out
of a stroke or too close to a singularity).

>>> from orthoglide_cam.gcode import read_program
>>> from orthoglide_cam.machine import default_machine
>>> text = "G21 G90 G1 X0 Y0 Z0 F600\\nX100 Y50\\n"
>>> p0, p1 = (read_program(text, name="p.ngc", origin_m=o) for o in ((0, 0, 0), DELTA_M))
>>> pl = place(p0, moved_share(p0, p1, DELTA_M), default_machine())
>>> [round(v * 1e3, 1) for v in pl.origin_m]  # the middle of the translations that keep it in the cube
[-117.0, -92.0, -139.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleError
from ..gcode import PLANE_AXES, MoveKind, Program, arc_sweep_rad
from ..machine import Machine

__all__ = ["DELTA_M", "Placement", "PlacementError", "moved_share", "placement_poses", "place", "place_blocks",
           "HULL_MIN_POINTS"]

#: The second reading's origin [m]: far enough for the difference to be exact in floats.
DELTA_M = (1.0, 1.0, 1.0)
#: Above this many poses, the fully moved ones are reduced to their convex hull's vertices.
HULL_MIN_POINTS = 2000
#: The pattern search stops below this step [m].
STEP_MIN_M = 1e-7
_DIRECTIONS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                        if (i, j, k) != (0, 0, 0)], float)


class PlacementError(InfeasibleError):
    """No origin places the program in the workspace (exit code 1): one line naming the program."""


@dataclass(frozen=True)
class Placement:
    """The origin chosen [m], the smallest margin there [m] (None: no pose moves with the
    origin), and the program's wrist-centre extent (x, y, z) [m]."""

    origin_m: tuple[float, float, float]
    margin_m: float | None
    extent_m: tuple[float, float, float]

    def note(self) -> str:
        """The sentence the summary's warnings carry."""
        xyz = ",".join(f"{v * 1e3:.3f}" for v in self.origin_m)
        margin = "" if self.margin_m is None else f", the poses at least {self.margin_m * 1e3:.1f} mm inside the workspace"
        return f"--origin auto: program zero at {xyz} mm (machine frame){margin}"


def moved_share(p0: Program, p1: Program, delta_m=DELTA_M) -> np.ndarray:
    """(N, 3) how much of an origin's translation each row's end follows (1: program
    coordinates, 0: machine coordinates), from the same program read at origin 0 (``p0``) and
    at ``delta_m`` (``p1``)."""
    d = np.asarray(delta_m, float)
    return np.round((p1.end[:, :3] - p0.end[:, :3]) / d, 9)


def _tool(program: Program, machine: Machine, rows: np.ndarray) -> np.ndarray:
    t = np.asarray(program.tool_length_m)[rows]
    return np.where(np.isnan(t), machine.tool_length_m, t)


def placement_poses(program: Program, machine: Machine, share: np.ndarray):
    """(poses (K, 5) [m, rad], their tool lengths (K,) [m], moved shares (K, 3)): every move's end
    and every arc's in-plane extremes, at origin 0."""
    parts = _pose_parts(program, machine, share)
    return tuple(np.concatenate([part[i] for part in parts.values()]) for i in range(3))


def _pose_parts(program: Program, machine: Machine, share: np.ndarray) -> dict:
    """placement_poses's (poses, tools, shares) by kind, in its order: the ends, then each plane's
    arcs' extremes at 0, 90, 180 and 270 degrees (the parts of blocks concatenated kind by kind
    are those of the program they make)."""
    kind = np.asarray(program.kind)
    rows = np.flatnonzero(kind != MoveKind.DWELL)
    parts = {"ends": (program.end[rows], _tool(program, machine, rows), share[rows])}
    sweep = arc_sweep_rad(program)
    starts = program.starts
    for plane, (p, q, nrm) in PLANE_AXES.items():
        arc = np.flatnonzero(np.isfinite(sweep) & (np.asarray(program.plane) == plane))
        if not arc.size:
            continue
        s, e, c = starts[arc], program.end[arc], program.centre[arc]
        phi0 = np.arctan2(s[:, q] - c[:, q], s[:, p] - c[:, p])
        r0 = np.hypot(s[:, p] - c[:, p], s[:, q] - c[:, q])
        r1 = np.hypot(e[:, p] - c[:, p], e[:, q] - c[:, q])
        sign = np.where(kind[arc] == MoveKind.ARC_CCW, 1.0, -1.0)
        for k in range(4):  # the in-plane extremes at 0, 90, 180 and 270 degrees
            theta = k * math.pi / 2
            ahead = np.mod(sign * (theta - phi0), 2 * math.pi)  # angle travelled to reach it
            hit = ahead <= sweep[arc]
            if not hit.any():
                continue
            f = (ahead / sweep[arc])[hit]
            a = arc[hit]
            pose = s[hit] + f[:, None] * (e[hit] - s[hit])  # the normal axis and A, B: linear
            r = r0[hit] + f * (r1[hit] - r0[hit])
            pose[:, p] = c[hit, p] + r * math.cos(theta)
            pose[:, q] = c[hit, q] + r * math.sin(theta)
            parts[plane, k] = (pose, _tool(program, machine, a), share[a])
    return parts


def place_blocks(pairs, machine: Machine, source: str, delta_m=DELTA_M) -> Placement:
    """:func:`place` of a program given as pairs of blocks (the same rows read at origin 0 and at
    ``delta_m``: ``gcode.stream.ProgramStream.paired_blocks``), never whole: the same placement."""
    parts: dict = {}
    for p0, p1 in pairs:
        for key, part in _pose_parts(p0, machine, moved_share(p0, p1, delta_m)).items():
            parts.setdefault(key, []).append(part)
    keys = ["ends", *(k for k in ((pl, k) for pl in PLANE_AXES for k in range(4)) if k in parts)]
    if "ends" not in parts:
        parts["ends"] = [(np.zeros((0, 5)), np.zeros(0), np.zeros((0, 3)))]
    return _place(*(np.concatenate([part[i] for k in keys for part in parts[k]]) for i in range(3)), source, machine)


def _wrist_centres(poses: np.ndarray, tool: np.ndarray) -> np.ndarray:
    a, b = poses[:, 3], poses[:, 4]
    d = np.column_stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)])
    return poses[:, :3] + tool[:, None] * d


class _Margin:
    """The margins [m] of wrist centres ``c0 + share * t`` (K, 3) for translations t [m]."""

    def __init__(self, machine: Machine, c0: np.ndarray, share: np.ndarray):
        self.c0, self.share = c0, share
        self.lo, self.hi = np.array(machine.wrist_centre_min_m), np.array(machine.wrist_centre_max_m)
        self.L = machine.leg_length_m
        self.rho = machine.rho_range_m
        self.leg_min = machine.singularity_margin_min * machine.leg_length_m

    def poses(self, t: np.ndarray) -> np.ndarray:
        """Each pose's margin (K,) [m] at the translation t (3,)."""
        c = self.c0 + self.share * t[None]
        box = np.where(self.share > 0, np.minimum(c - self.lo, self.hi - c), np.inf).min(axis=1)
        sq = c**2
        arg = self.L**2 - (sq.sum(axis=1, keepdims=True) - sq)
        root = np.sqrt(np.maximum(arg, 0.0))
        rho = c + root
        terms = np.minimum(np.minimum(rho - self.rho[0], self.rho[1] - rho), root - self.leg_min)
        terms = np.where(arg > 0, terms, -self.L).min(axis=1)  # (-L: out of reach of the legs)
        return np.minimum(box, np.where((self.share > 0).any(axis=1), terms, np.inf))

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """The smallest margin (C,) [m] at each translation of t (C, 3) (a few dozen at a time)."""
        return np.array([self.poses(ti).min() for ti in t])


def _reduce(c0: np.ndarray, share: np.ndarray) -> np.ndarray:
    """Indices of the poses the search needs: the convex hull's vertices of those that move
    fully with the origin, and every other one that moves at all."""
    full = np.flatnonzero((share == 1.0).all(axis=1))
    part = np.flatnonzero(~(share == 1.0).all(axis=1) & (share > 0).any(axis=1))
    if full.size <= HULL_MIN_POINTS:
        return np.concatenate([full, part])
    from scipy.spatial import ConvexHull, QhullError  # (only long programs)
    try:
        hull = full[ConvexHull(c0[full], qhull_options="QJ").vertices]
    except (QhullError, ValueError):  # flat or degenerate: a box of extremes instead
        pts = c0[full]
        hull = full[np.unique(np.concatenate([pts.argmin(axis=0), pts.argmax(axis=0)]))]
    return np.concatenate([hull, part])


def _search(margin: _Margin, lo_t: np.ndarray, hi_t: np.ndarray, t0: np.ndarray) -> tuple[np.ndarray, float]:
    t, best = t0.copy(), float(margin(t0[None])[0])
    step = max(float((hi_t - lo_t).max()) / 4.0, 1e-3)
    while step >= STEP_MIN_M:
        cand = np.clip(t[None] + step * _DIRECTIONS, lo_t, hi_t)
        values = margin(cand)
        k = int(np.argmax(values))
        if values[k] > best + 1e-12:
            t, best = cand[k], float(values[k])
        else:
            step /= 2.0
    return t, best


def place(program: Program, share: np.ndarray, machine: Machine) -> Placement:
    """The origin [m] that places ``program`` (read at origin 0; ``share`` from
    :func:`moved_share`) in ``machine``'s workspace with the widest margin (module docstring).

    Raises :class:`PlacementError` for a program too large for the workspace, or one that no
    origin keeps within the strokes and the singularity margin.
    """
    return _place(*placement_poses(program, machine, np.asarray(share, float)), program.source, machine)


def _place(poses: np.ndarray, tool: np.ndarray, sh: np.ndarray, source: str, machine: Machine) -> Placement:
    c0 = _wrist_centres(poses, tool)
    lo, hi = np.array(machine.wrist_centre_min_m), np.array(machine.wrist_centre_max_m)
    moving = sh > 0
    if not moving.any():
        return Placement((0.0, 0.0, 0.0), None, (0.0, 0.0, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lo_t = np.where(moving, (lo - c0) / sh, -np.inf).max(axis=0)
        hi_t = np.where(moving, (hi - c0) / sh, np.inf).min(axis=0)
    full = (sh == 1.0).all(axis=1)
    pts = c0[full] if full.any() else c0
    extent = pts.max(axis=0) - pts.min(axis=0)
    if np.any(lo_t > hi_t):
        tips = poses[full, :3] if full.any() else poses[:, :3]
        tip = tips.max(axis=0) - tips.min(axis=0)
        too = ", ".join("xyz"[a] for a in range(3) if lo_t[a] > hi_t[a])
        mm = " x ".join
        raise PlacementError(
            f"{source}: --origin auto: the program is too large for the workspace: its wrist-centre extent "
            f"is {mm(f'{v * 1e3:.1f}' for v in extent)} mm (tip {mm(f'{v * 1e3:.1f}' for v in tip)} mm), the "
            f"workspace's {mm(f'{v * 1e3:.1f}' for v in hi - lo)} mm (too large along {too})")
    free = ~np.isfinite(lo_t)  # no pose moves along that axis
    lo_t, hi_t = np.where(free, 0.0, lo_t), np.where(free, 0.0, hi_t)
    t = 0.5 * (lo_t + hi_t)
    keep = _reduce(c0, sh)
    best = -math.inf
    for _ in range(4):
        t, best = _search(_Margin(machine, c0[keep], sh[keep]), lo_t, hi_t, t)
        everyone = _Margin(machine, c0, sh)
        all_best = float(everyone(t[None])[0])
        if all_best >= best - 1e-9:
            break
        worst = np.argsort(everyone.poses(t))[:1000]  # the upper strokes: add the worst poses
        keep = np.unique(np.concatenate([keep, worst]))
        best = all_best
    if best < 0:
        raise PlacementError(
            f"{source}: --origin auto: no origin keeps every programmed pose within the sliders' strokes "
            f"and the singularity margin (the best leaves one {-best * 1e3:.1f} mm beyond); wrist-centre extent "
            f"{' x '.join(f'{v * 1e3:.1f}' for v in extent)} mm")
    return Placement(tuple(float(v) for v in t), best, tuple(float(v) for v in extent))
