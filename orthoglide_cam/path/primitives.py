"""Primitives (lines, arcs, corner blends) laid end to end along ``u``, and their evaluation.

A :class:`Path` is the geometry of a stretch in the 5-D pose space: primitives along a parameter
``u`` [m] measured with the metric ``du^2 = |dp|^2 + (l_a |dtheta|)^2``, where ``p`` is the tip
position, ``theta = (alpha, beta)`` and ``l_a`` (``angle_scale_m``) turns radians into metres (the
tool length: tilting the tool by ``dtheta`` about its tip moves the wrist centre by about
``l_a dtheta``). Lines and arcs are parameterized by this length; a blend by ``2 d`` where ``d``
is how far it reaches back and forward along its two neighbours. All derivatives are with
respect to ``u``; the time law ``u(t)`` comes from ``planning``.

Orientation along lines and arcs: linear in ``(alpha, beta)`` (G-code A/B), or, on the rows of
a program given as tool-axis vectors (``Program.great_circle``: CL data, re-posted 5-axis
programs), the great circle between the end axes (:func:`great_circle_eval`), on the same
parameter as the tip: ``axis(s) = slerp(axis0, axis1, s / L)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .._numba import ENGINES, use_compiled
from ._kernel import blend_eval, path_eval

__all__ = ["PrimKind", "Path", "ENGINES", "use_compiled", "arc_eval", "blend_eval_numpy", "great_circle_eval",
           "great_circle_params", "line_eval"]


class PrimKind(IntEnum):
    LINE = 0
    ARC = 1
    BLEND = 2


#: The parameter arrays of each primitive kind, by Path field.
_PARAMS = ((PrimKind.LINE, "lines_p"), (PrimKind.ARC, "arcs"), (PrimKind.BLEND, "blends"))
@dataclass
class Path:
    """Primitives laid end to end along ``u`` (see module docstring). Arrays have M rows.

    ``u0`` (M + 1,) start of each primitive along the path and the total length at the end;
    ``s0`` (M,) where each primitive starts in its own parameter (a trimmed line or arc starts
    past 0); ``line`` (M,) G-code line; ``feed_tip_m_s``, ``feed_ang_rad_s`` (M,) programmed
    feeds (``inf``: none); ``cutting`` (M,) True for feed moves (G01-G03).
    """

    kind: np.ndarray
    line: np.ndarray
    u0: np.ndarray
    s0: np.ndarray
    feed_tip_m_s: np.ndarray
    feed_ang_rad_s: np.ndarray
    cutting: np.ndarray
    slowed: np.ndarray  # (M,) bool: a blend whose size bound slows the corner
    ref: np.ndarray  # (M,) row into the kind's parameter array
    lines_p: np.ndarray  # (nL, 4, 5): start, unit direction (u-metric), great circle: see line_eval
    arcs: np.ndarray  # (nA, 24): see arc_eval
    blends: np.ndarray  # (nB, 6, 5): monomial coefficients in w, and length in blend_len
    blend_len: np.ndarray  # (nB,)
    angle_scale_m: float

    @property
    def length(self) -> float:
        """Length along ``u`` [m] (a piece of a longer run starts at ``u0[0] > 0``)."""
        return float(self.u0[-1] - self.u0[0])

    @property
    def u_end(self) -> float:
        return float(self.u0[-1])

    def take(self, i0: int, i1: int) -> "Path":
        """Primitives i0..i1-1, at the same ``u``; only the parameters they use are kept."""
        sel = slice(i0, i1)
        kind, ref = self.kind[sel], self.ref[sel].copy()
        params = {}
        for k, name in _PARAMS:
            m = kind == k
            used = ref[m]
            params[name] = getattr(self, name)[used]
            ref[m] = np.arange(used.size)
        m = kind == PrimKind.BLEND
        return Path(kind=kind.copy(), line=self.line[sel].copy(), u0=self.u0[i0:i1 + 1].copy(), s0=self.s0[sel].copy(),
                    feed_tip_m_s=self.feed_tip_m_s[sel].copy(), feed_ang_rad_s=self.feed_ang_rad_s[sel].copy(),
                    cutting=self.cutting[sel].copy(), slowed=self.slowed[sel].copy(), ref=ref,
                    blend_len=self.blend_len[self.ref[sel][m]], angle_scale_m=self.angle_scale_m, **params)

    def shifted(self, offset_m: float) -> "Path":
        """The same primitives starting at ``u = offset_m`` (a shallow copy)."""
        out = Path(**{f: getattr(self, f) for f in self.__dataclass_fields__})
        out.u0 = self.u0 - self.u0[0] + offset_m
        return out

    @staticmethod
    def concat(*paths: "Path") -> "Path":
        """Paths laid end to end, each starting where the one before ends (``u0[0]`` of each
        equal to ``u0[-1]`` of the one before: see :meth:`shifted`)."""
        refs, offs = [], {name: 0 for _, name in _PARAMS}
        for p in paths:
            ref = p.ref.copy()
            for k, name in _PARAMS:
                ref[p.kind == k] += offs[name]
                offs[name] += getattr(p, name).shape[0]
            refs.append(ref)

        def cat(field):
            return np.concatenate([getattr(p, field) for p in paths])

        return Path(kind=cat("kind"), line=cat("line"), u0=np.concatenate([p.u0[:-1] for p in paths] + [paths[-1].u0[-1:]]),
                    s0=cat("s0"), feed_tip_m_s=cat("feed_tip_m_s"), feed_ang_rad_s=cat("feed_ang_rad_s"),
                    cutting=cat("cutting"), slowed=cat("slowed"), ref=np.concatenate(refs), lines_p=cat("lines_p"),
                    arcs=cat("arcs"), blends=cat("blends"), blend_len=cat("blend_len"),
                    angle_scale_m=paths[0].angle_scale_m)

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    def locate(self, u: np.ndarray) -> np.ndarray:
        """Index (n,) of the primitive holding each u (n,)."""
        idx = np.searchsorted(self.u0, u, side="right") - 1
        return np.clip(idx, 0, len(self) - 1)

    def evaluate(self, u, idx: np.ndarray | None = None, *,
                 engine: str = "auto") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose ``X`` (n, 5) and its derivatives ``X'``, ``X''`` with respect to ``u`` at u (n,).

        Derivatives are in metric units: pose units per metre of ``u``. ``idx`` (n,) names the
        primitive of each point (a point on a boundary then takes the side asked for); by
        default the one that holds it (:meth:`locate`). ``engine`` evaluates the blends (see
        :data:`ENGINES`; the two agree to round-off).
        """
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if idx is None:
            idx = self.locate(u)
        if use_compiled(engine, path_eval, u.shape[0]):
            return self._evaluate_compiled(u, idx, None, None)
        return self._evaluate_numpy(u, idx, engine)

    def _evaluate_numpy(self, u, idx, engine: str):
        """:meth:`evaluate` by the numpy references, the blends by their kernel when ``engine``
        runs it (counted: :func:`use_compiled`)."""
        s = self.s0[idx] + (u - self.u0[idx])
        n = u.shape[0]
        X = np.empty((n, 5))
        D1 = np.empty((n, 5))
        D2 = np.empty((n, 5))
        kinds = self.kind[idx]
        for kind in PrimKind:
            m = kinds == kind
            if m.any():
                r, sm = self.ref[idx[m]], s[m]
                if kind == PrimKind.LINE:
                    X[m], D1[m], D2[m] = line_eval(self.lines_p, r, sm)
                elif kind == PrimKind.ARC:
                    X[m], D1[m], D2[m] = arc_eval(self.arcs[r], sm)
                elif use_compiled(engine, blend_eval, sm.shape[0]):
                    X[m], D1[m], D2[m] = blend_eval(self.blends, self.blend_len, r, sm)
                else:
                    X[m], D1[m], D2[m] = blend_eval_numpy(self.blends[r], self.blend_len[r], sm)
        return X, D1, D2

    def motion(self, u: np.ndarray, ud: np.ndarray, udd: np.ndarray, idx: np.ndarray, *,
               engine: str = "auto") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose ``X`` (n, 5) and its time derivatives ``V = X' ud``, ``A = X' udd + X'' ud^2`` at
        u (n,) on primitives idx (n,), for a time law's rates ud, udd (n,); the compiled engine
        writes them in one pass (lines, blends), the same values bit for bit."""
        u, ud, udd = (np.ascontiguousarray(a, dtype=float) for a in (u, ud, udd))
        if use_compiled(engine, path_eval, u.shape[0]):
            return self._evaluate_compiled(u, idx, ud, udd)
        X, D1, D2 = self._evaluate_numpy(u, np.asarray(idx), engine)
        return X, D1 * ud[:, None], D1 * udd[:, None] + D2 * (ud * ud)[:, None]

    def _evaluate_compiled(self, u, idx, ud, udd):
        """:meth:`evaluate` (ud None) or :meth:`motion` by the compiled kernel; the great circles
        it leaves by the numpy references, on those points only."""
        n = u.shape[0]
        X, D1, D2 = np.empty((n, 5)), np.empty((n, 5)), np.empty((n, 5))
        u = np.ascontiguousarray(u, dtype=float)
        idx = np.ascontiguousarray(idx, dtype=np.int64)
        none = _EMPTY if ud is None else None
        rest = path_eval(np.ascontiguousarray(self.kind, dtype=np.int8), np.ascontiguousarray(self.ref, dtype=np.int64),
                         np.ascontiguousarray(self.u0, dtype=float), np.ascontiguousarray(self.s0, dtype=float),
                         np.ascontiguousarray(self.lines_p, dtype=float), np.ascontiguousarray(self.blends, dtype=float),
                         np.ascontiguousarray(self.blend_len, dtype=float),
                         np.ascontiguousarray(self.arcs, dtype=float).reshape(-1, 24), u, idx,
                         ud if none is None else none, udd if none is None else none, X, D1, D2)
        if rest.any():
            m = np.flatnonzero(rest)
            x, d1, d2 = self.evaluate(u[m], idx[m], engine="numpy")  # (no blend among them)
            if ud is not None:
                d1, d2 = d1 * ud[m, None], d1 * udd[m, None] + d2 * (ud[m] * ud[m])[:, None]
            X[m], D1[m], D2[m] = x, d1, d2
        return X, D1, D2


_EMPTY = np.zeros(0)


def line_eval(lines_p: np.ndarray, r: np.ndarray, s: np.ndarray):
    """Lines ``r`` (n,) of ``lines_p`` (nL, 4, 5) at local parameters s (n,) [m]: pose, first
    and second derivatives with respect to s (n, 5 each).

    Row layout: ``[0]`` the start pose, ``[1]`` the unit direction in the path metric (the pose
    is ``start + direction s``), ``[2]`` = axis0 (3), Theta [rad], L [m] and ``[3]`` = w (3), 0,
    0: where Theta > 0 the orientation is the great circle of :func:`great_circle_eval` instead
    (the tip stays linear in s).
    """
    p0, d = lines_p[r, 0], lines_p[r, 1]
    X, D1, D2 = p0 + d * s[:, None], d, np.zeros_like(d)
    g = lines_p[r, 2, 3] > 0
    if g.any():
        q = lines_p[r[g]]
        X[g, 3:], D1[g, 3:], D2[g, 3:] = great_circle_eval(q[:, 2, :3], q[:, 3, :3], q[:, 2, 3], s[g], q[:, 2, 4])
    return X, D1, D2


def great_circle_params(kind: np.ndarray, ref: np.ndarray, lines_p: np.ndarray,
                        arcs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The great circles of primitives (M,) of kinds ``kind`` with rows ``ref`` into ``lines_p``
    and ``arcs``: Theta (M,) [rad] (0: orientation linear in alpha, beta, or a blend), axis0 and
    w (M, 3) (see :func:`great_circle_eval`), and the length L (M,) [m] of the parameter."""
    M = kind.shape[0]
    theta, a0, w, length = np.zeros(M), np.zeros((M, 3)), np.zeros((M, 3)), np.ones(M)
    m = kind == PrimKind.LINE
    if m.any():
        q = lines_p[ref[m]]
        theta[m], a0[m], w[m], length[m] = q[:, 2, 3], q[:, 2, :3], q[:, 3, :3], q[:, 2, 4]
    m = kind == PrimKind.ARC
    if m.any():
        q = arcs[ref[m]]
        theta[m], a0[m], w[m], length[m] = q[:, 17], q[:, 18:21], q[:, 21:24], q[:, 16]
    return theta, a0, w, length


def great_circle_eval(axis0: np.ndarray, w: np.ndarray, theta: np.ndarray, s: np.ndarray, length: np.ndarray):
    """Orientation (n, 2) [rad] and its first two derivatives w.r.t. s [rad/m, rad/m^2] along
    great circles: the tool axis ``a(s) = cos(phi) axis0 + sin(phi) w``, ``phi = Theta s / L``.

    ``axis0`` (n, 3) the unit start axis, ``w`` (n, 3) the unit vector orthogonal to it towards
    the end axis, ``theta`` (n,) the angle between the end axes [rad], ``s`` (n,) [m] and
    ``length`` (n,) L [m]: ``slerp(axis0, axis1, s / L)``. With ``a = [sin b, -sin a cos b,
    cos a cos b]`` (kinematics.axis_of_alpha_beta) and ``N = a_y^2 + a_z^2 = cos^2 b``:
    ``alpha = atan2(-a_y, a_z)``, ``alpha' = (a_y a_z' - a_z a_y') / N``,
    ``alpha'' = ((a_y a_z'' - a_z a_y'') N - (a_y a_z' - a_z a_y') N') / N^2``,
    ``beta = atan2(a_x, sqrt N)``, ``beta' = a_x' / sqrt N``,
    ``beta'' = a_x'' / sqrt N + a_x a_x'^2 / N^(3/2)``; ``a' = k (-sin(phi) axis0 + cos(phi) w)``,
    ``a'' = -k^2 a`` with ``k = Theta / L`` (so ``alpha' = k n_x / N`` with ``n = axis0 x w``:
    alpha is monotonic along a great circle).
    """
    k = theta / length
    phi = k * s
    c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
    a = c * axis0 + sn * w
    a1 = k[:, None] * (c * w - sn * axis0)
    a2 = -(k * k)[:, None] * a
    ax, ay, az = a[:, 0], a[:, 1], a[:, 2]
    N = ay * ay + az * az
    r = np.sqrt(N)
    num = ay * a1[:, 2] - az * a1[:, 1]
    dN = 2.0 * (ay * a1[:, 1] + az * a1[:, 2])
    ab = np.column_stack([np.arctan2(0.0 - ay, az), np.arctan2(ax, r)])
    d1 = np.column_stack([num / N, a1[:, 0] / r])
    d2 = np.column_stack([((ay * a2[:, 2] - az * a2[:, 1]) * N - num * dN) / (N * N),
                          a2[:, 0] / r + ax * a1[:, 0] ** 2 / (N * r)])
    return ab, d1, d2


def arc_eval(a: np.ndarray, s: np.ndarray):
    """Arc rows ``a`` (n, 24) at local parameter s (n,) [m].

    Row layout: centre (3), axis indices i, j, k (3), r0, dr, phi0, dphi, h0, dh, theta0 (2),
    dtheta (2), length, Theta, axis0 (3), w (3). With sigma = s / length: radius r0 + dr sigma,
    angle phi0 + dphi sigma in the (i, j) plane, axial coordinate h0 + dh sigma, orientation
    linear, or where Theta > 0 the great circle of :func:`great_circle_eval`.
    """
    C = a[:, 0:3]
    ii, jj, kk = a[:, 3].astype(int), a[:, 4].astype(int), a[:, 5].astype(int)
    r0, dr, phi0, dphi, h0, dh = (a[:, 6 + k] for k in range(6))
    th0, dth, length = a[:, 12:14], a[:, 14:16], a[:, 16]
    sig = s / length
    r = r0 + dr * sig
    phi = phi0 + dphi * sig
    c, sn = np.cos(phi), np.sin(phi)
    n = s.shape[0]
    rows = np.arange(n)
    X = np.empty((n, 5))
    D1 = np.zeros((n, 5))
    D2 = np.zeros((n, 5))
    X[:, :3] = C
    X[rows, ii] += r * c
    X[rows, jj] += r * sn
    X[rows, kk] = h0 + dh * sig
    X[:, 3:] = th0 + dth * sig[:, None]
    inv = 1.0 / length
    D1[rows, ii] = (dr * c - r * dphi * sn) * inv
    D1[rows, jj] = (dr * sn + r * dphi * c) * inv
    D1[rows, kk] = dh * inv
    D1[:, 3:] = dth * inv[:, None]
    inv2 = inv * inv
    D2[rows, ii] = (-2 * dr * dphi * sn - r * dphi**2 * c) * inv2
    D2[rows, jj] = (2 * dr * dphi * c - r * dphi**2 * sn) * inv2
    g = a[:, 17] > 0
    if g.any():
        q = a[g]
        X[g, 3:], D1[g, 3:], D2[g, 3:] = great_circle_eval(q[:, 18:21], q[:, 21:24], q[:, 17], s[g], q[:, 16])
    return X, D1, D2


def blend_eval_numpy(coef: np.ndarray, length: np.ndarray, s: np.ndarray):
    """Blend rows: coef (n, 6, 5) monomials in w = s / length; derivatives w.r.t. s (the
    reference of the compiled ``_kernel.blend_eval``)."""
    w = s / length
    one, zero = np.ones_like(w), np.zeros_like(w)
    w2 = w * w
    w3 = w2 * w
    w4 = w3 * w
    # powers of w and their derivatives, contracted with the coefficients in one pass each
    P0 = np.stack([one, w, w2, w3, w4, w4 * w], axis=1)
    P1 = np.stack([zero, one, 2 * w, 3 * w2, 4 * w3, 5 * w4], axis=1)
    P2 = np.stack([zero, zero, 2 * one, 6 * w, 12 * w2, 20 * w3], axis=1)
    inv = (1.0 / length)[:, None]
    return (np.einsum("nk,nkd->nd", P0, coef), np.einsum("nk,nkd->nd", P1, coef) * inv,
            np.einsum("nk,nkd->nd", P2, coef) * inv * inv)
