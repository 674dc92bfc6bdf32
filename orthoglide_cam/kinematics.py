"""Kinematic models of the Orthoglide 5-axis, vectorized over whole trajectories.

Conventions (``docs/kinematics.md``): a pose is ``(x, y, z, alpha, beta)`` with the tool tip in m
in the machine frame and the tool orientation in rad; joints are ``(theta1, theta2, rho1, rho2,
rho3)`` in rad and m. Every function takes arrays of N samples, rows are samples: poses (N, 5),
joints (N, 5); a single pose of shape (5,) is accepted and treated as N = 1.

The wrist centre is ``c = p + l d(alpha, beta)`` with ``d = [sin b, -sin a cos b, cos a cos b]``
(the tool axis from centre to tip is ``-d``). The Orthoglide 3-axis in its working mode gives
``rho_i = c_i + sqrt(L^2 - c_j^2 - c_k^2)``; the Agile Eye gives ``theta1 = alpha``,
``theta2 = atan2(sin b, cos a cos b)``.

>>> kin = Kinematics(leg_length_m=0.7764571353075622, tool_length_m=0.072)
>>> q = kin.inverse([0.140, 0.130, 0.060, math.radians(20), 0.0])
>>> (q[0, 2:] * 1e3).round(4).tolist()
[898.6075, 858.3614, 884.0849]
"""

from __future__ import annotations

import math  # noqa: F401  (the doctests use it)
from dataclasses import dataclass

import numpy as np

from ._numba import ENGINES, Kernels, use_compiled
from .errors import OrthoglideError

__all__ = ["Kinematics", "InverseSolution", "JointMotion", "UnreachableError", "DegenerateAxisError",
           "axis_of_alpha_beta", "alpha_beta_rad_of_axis", "tilt_rad_of_axis", "tilt_rad_of_alpha_beta"]


#: Rows per block in :meth:`Kinematics.joint_motion` (keeps temporaries in cache).
_BLOCK = 4096
#: What runs :meth:`Kinematics.joint_motion`: :data:`ENGINES` (``_numba``'s: "auto" tiered).


class UnreachableError(OrthoglideError, ValueError):
    """Some samples have no solution; ``indices`` says which (0-based)."""

    def __init__(self, message: str, indices: np.ndarray) -> None:
        super().__init__(message)
        self.indices = np.asarray(indices)


@dataclass(frozen=True)
class InverseSolution:
    """Inverse geometric model of N poses.

    ``q`` (N, 5) joints (NaN rows where unreachable), ``wrist_centre`` (N, 3) [m],
    ``reachable`` (N,) bool, and ``leg_margin`` (N,) = min_i (rho_i - c_i) / L, the distance to a
    serial singularity (1 at the isotropic point, 0 at the singularity; NaN where unreachable).
    """

    q: np.ndarray
    wrist_centre: np.ndarray
    reachable: np.ndarray
    leg_margin: np.ndarray


@dataclass(frozen=True)
class JointMotion:
    """Joint positions, rates and accelerations, each (N, 5): rad, m, and their /s, /s^2."""

    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    wrist_centre: np.ndarray


class DegenerateAxisError(OrthoglideError, ValueError):
    """Some tool-axis vectors are zero or not finite; ``indices`` says which (0-based)."""

    def __init__(self, message: str, indices: np.ndarray) -> None:
        super().__init__(message)
        self.indices = np.asarray(indices)


def _rows(a, width: int) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"expected an array of shape (N, {width}), got {arr.shape}")
    return arr


def _d_and_partials(a: np.ndarray, b: np.ndarray):
    """d(a, b) = [sin b, -sin a cos b, cos a cos b] and its first and second partials.

    Returns a tuple of six (3, N) arrays: d, d_a, d_b, d_aa, d_ab, d_bb.
    """
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    z = np.zeros_like(a)
    d = np.stack([sb, -sa * cb, ca * cb])
    d_a = np.stack([z, -ca * cb, -sa * cb])
    d_b = np.stack([cb, sa * sb, -ca * sb])
    d_aa = np.stack([z, sa * cb, -ca * cb])
    d_ab = np.stack([z, ca * sb, sa * sb])
    d_bb = np.stack([-sb, sa * cb, -ca * cb])
    return d, d_a, d_b, d_aa, d_ab, d_bb


@dataclass(frozen=True)
class Kinematics:
    """Models of one Orthoglide 5-axis: leg length ``L`` and tool length ``l``, in m."""

    leg_length_m: float
    tool_length_m: float

    # --- geometry -------------------------------------------------------------------------
    def wrist_centre(self, pose) -> np.ndarray:
        """Wrist centre (N, 3) [m] of poses (N, 5)."""
        p = _rows(pose, 5)
        a, b = p[:, 3], p[:, 4]
        sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
        l = self.tool_length_m
        return np.column_stack([p[:, 0] + l * sb, p[:, 1] - l * sa * cb, p[:, 2] + l * ca * cb])

    def solve_inverse(self, pose) -> InverseSolution:
        """Inverse geometric model in the machine's working mode, with reachability per sample."""
        p = _rows(pose, 5)
        c = self.wrist_centre(p)
        L2 = self.leg_length_m**2
        sq = c**2
        # arg_i = L^2 - c_j^2 - c_k^2, for (i, j, k) cyclic
        arg = L2 - (sq.sum(axis=1, keepdims=True) - sq)
        reachable = np.all(arg > 0.0, axis=1)
        s = np.sqrt(np.where(arg > 0.0, arg, np.nan))
        a, b = p[:, 3], p[:, 4]
        theta2 = np.arctan2(np.sin(b), np.cos(a) * np.cos(b))
        q = np.column_stack([a, theta2, c + s])
        q[~reachable] = np.nan
        margin = s.min(axis=1) / self.leg_length_m
        return InverseSolution(q=q, wrist_centre=c, reachable=reachable, leg_margin=margin)

    def inverse(self, pose) -> np.ndarray:
        """Joints (N, 5) of poses (N, 5); raises :class:`UnreachableError` naming the samples.

        >>> kin = Kinematics(0.7764571353075622, 0.072)
        >>> kin.inverse([0, 0, -0.072, 0, 0]).round(7).tolist()
        [[0.0, 0.0, 0.7764571, 0.7764571, 0.7764571]]
        """
        sol = self.solve_inverse(pose)
        if not sol.reachable.all():
            bad = np.flatnonzero(~sol.reachable)
            raise UnreachableError(f"{bad.size} pose(s) out of reach of the legs, first at sample {bad[0]}", bad)
        return sol.q

    def forward(self, q) -> np.ndarray:
        """Direct geometric model in the machine's assembly mode: poses (N, 5) of joints (N, 5).

        Raises :class:`UnreachableError` where the legs cannot close (D < 0).
        """
        qq = _rows(q, 5)
        th1, th2, rho = qq[:, 0], qq[:, 1], qq[:, 2:]
        S = np.sum(1.0 / rho**2, axis=1)
        R = np.sum(rho**2, axis=1)
        D = 1.0 - S * (R - 4.0 * self.leg_length_m**2)
        # A non-finite wrist angle would pass D and come out as a NaN pose: report it instead.
        ok = (D >= 0.0) & np.isfinite(th1) & np.isfinite(th2)
        if not np.all(ok):
            bad = np.flatnonzero(~ok)
            raise UnreachableError(f"{bad.size} joint vector(s) with no assembly, first at sample {bad[0]}", bad)
        t = (-1.0 - np.sqrt(D)) / (2.0 * S)
        c = rho / 2.0 + t[:, None] / rho
        alpha = th1
        beta = np.arctan(np.cos(th1) * np.tan(th2))
        d = _d_and_partials(alpha, beta)[0]
        return np.column_stack([c - self.tool_length_m * d.T, alpha, beta])

    # --- first order ----------------------------------------------------------------------
    def jacobian_inverse(self, pose) -> np.ndarray:
        """The paper's 5x5 inverse kinematic Jacobian per sample, (N, 5, 5).

        Twist order is the paper's: ``t = [alphadot, betadot, xdot, ydot, zdot]`` (tip velocity),
        and ``qdot = Jinv @ t`` in joint order. Block form
        ``[[J_A, 0], [J_O l N, J_O]]`` (``docs/kinematics.md``).
        """
        p = _rows(pose, 5)
        a, b = p[:, 3], p[:, 4]
        c = self.wrist_centre(p)
        JA, JO, N = self._blocks(a, b, c)
        n = p.shape[0]
        J = np.zeros((n, 5, 5))
        J[:, :2, :2] = JA
        J[:, 2:, :2] = self.tool_length_m * JO @ N
        J[:, 2:, 2:] = JO
        return J

    def _blocks(self, a, b, c):
        """J_A (N,2,2), J_O (N,3,3), N (N,3,2) at wrist centres c (N,3)."""
        n = a.shape[0]
        sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
        DA = 1.0 - (sa * cb) ** 2
        JA = np.zeros((n, 2, 2))
        JA[:, 0, 0] = 1.0
        JA[:, 1, 0] = sa * sb * cb / DA
        JA[:, 1, 1] = ca / DA
        s = self._leg_offsets(c)  # rho_i - c_i
        JO = np.zeros((n, 3, 3))
        for i in range(3):
            JO[:, i, i] = 1.0
            for j in ((i + 1) % 3, (i + 2) % 3):
                JO[:, i, j] = -c[:, j] / s[:, i]
        _, d_a, d_b, *_ = _d_and_partials(a, b)
        N = np.stack([d_a.T, d_b.T], axis=2)
        return JA, JO, N

    def _leg_offsets(self, c: np.ndarray) -> np.ndarray:
        sq = c**2
        arg = self.leg_length_m**2 - (sq.sum(axis=1, keepdims=True) - sq)
        if np.any(~(arg > 0.0)):
            bad = np.flatnonzero(~np.all(arg > 0.0, axis=1))
            raise UnreachableError(f"{bad.size} pose(s) out of reach of the legs, first at sample {bad[0]}", bad)
        return np.sqrt(arg)

    def jacobian_inverse_dot(self, pose, pose_dot) -> np.ndarray:
        """Time derivative of :meth:`jacobian_inverse` along a motion, (N, 5, 5).

        ``pose_dot`` (N, 5) is ``(xdot, ydot, zdot, alphadot, betadot)`` of the tip [m/s, rad/s].
        With it, ``qddot = Jinv @ tdot + Jinv_dot @ t`` (twists in the paper's order).
        """
        p, v = _rows(pose, 5), _rows(pose_dot, 5)
        a, b, ad, bd = p[:, 3], p[:, 4], v[:, 3], v[:, 4]
        l = self.tool_length_m
        sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
        d, d_a, d_b, d_aa, d_ab, d_bb = _d_and_partials(a, b)
        c = p[:, :3] + l * d.T
        cd = v[:, :3] + l * (d_a * ad + d_b * bd).T
        s = self._leg_offsets(c)
        n = p.shape[0]
        # J_A: th_a = sa sb cb / DA, th_b = ca / DA
        DA = 1.0 - (sa * cb) ** 2
        DAd = -2.0 * sa * ca * cb**2 * ad + 2.0 * sa**2 * cb * sb * bd
        num_a = sa * sb * cb
        num_a_d = ca * sb * cb * ad + sa * (cb**2 - sb**2) * bd
        Jd = np.zeros((n, 5, 5))
        Jd[:, 1, 0] = (num_a_d * DA - num_a * DAd) / DA**2
        Jd[:, 1, 1] = (-sa * ad * DA - ca * DAd) / DA**2
        # J_O[i, j] = -c_j / s_i; s_i' = -(c_j c_j' + c_k c_k') / s_i
        JO = np.zeros((n, 3, 3))
        JOd = np.zeros((n, 3, 3))
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            sd_i = -(c[:, j] * cd[:, j] + c[:, k] * cd[:, k]) / s[:, i]
            JO[:, i, i] = 1.0
            for m in (j, k):
                JO[:, i, m] = -c[:, m] / s[:, i]
                JOd[:, i, m] = -(cd[:, m] * s[:, i] - c[:, m] * sd_i) / s[:, i] ** 2
        N = np.stack([d_a.T, d_b.T], axis=2)
        Nd = np.stack([(d_aa * ad + d_ab * bd).T, (d_ab * ad + d_bb * bd).T], axis=2)
        Jd[:, 2:, :2] = l * (JOd @ N + JO @ Nd)
        Jd[:, 2:, 2:] = JOd
        return Jd

    # --- rates and accelerations, without forming matrices ---------------------------------
    def joint_motion(self, pose, pose_dot=None, pose_ddot=None, *, engine: str = "auto") -> JointMotion:
        """Joint positions, rates and accelerations of a tip motion.

        ``pose``, ``pose_dot``, ``pose_ddot``: (N, 5) in the order ``(x, y, z, alpha, beta)``
        and their first and second time derivatives [m, rad, /s, /s^2]; missing derivatives
        are zero. The same formulas serve for derivatives with respect to a path parameter.
        Raises :class:`UnreachableError` naming the samples out of reach. ``engine`` (see
        :data:`ENGINES`): the compiled kernel gives the reference's values bit for bit.
        """
        p = _rows(pose, 5)
        v = np.zeros_like(p) if pose_dot is None else _rows(pose_dot, 5)
        acc = np.zeros_like(p) if pose_ddot is None else _rows(pose_ddot, 5)
        if not (p.shape == v.shape == acc.shape):
            raise ValueError("pose, pose_dot and pose_ddot must have the same shape")
        n = p.shape[0]
        if use_compiled(engine, joint_motion_kernel, n):
            jm = self._joint_motion_compiled(p, v, acc)
            if jm is not None:
                return jm
        if n <= _BLOCK:
            return self._joint_motion(p, v, acc, 0)
        # Blocks that fit in cache are about 1.6x as fast as one whole-array pass (benchmarks/).
        parts, bad = [], []
        for i in range(0, n, _BLOCK):
            try:
                parts.append(self._joint_motion(p[i : i + _BLOCK], v[i : i + _BLOCK], acc[i : i + _BLOCK], i))
            except UnreachableError as e:  # keep going: the error names every sample, not one block's
                bad.append(e.indices)
        if bad:
            idx = np.concatenate(bad)
            raise UnreachableError(f"{idx.size} pose(s) out of reach of the legs, first at sample {idx[0]}", idx)
        return JointMotion(*(np.concatenate([getattr(r, f) for r in parts]) for f in ("q", "qdot", "qddot", "wrist_centre")))

    def _joint_motion_compiled(self, p, v, acc) -> JointMotion | None:
        """:meth:`_joint_motion` by the compiled kernel, theta2's atan2 by numpy as there (its
        and the C library's differ in the last bit; their sines and cosines agree); None where a
        sample is out of reach or has DA = 0 (the reference then says which, or divides by 0)."""
        n = p.shape[0]
        q, qd, qdd, c = np.empty((n, 5)), np.empty((n, 5)), np.empty((n, 5)), np.empty((n, 3))
        sb, m = np.empty(n), np.empty(n)
        if joint_motion_kernel(_c(p), _c(v), _c(acc), self.tool_length_m, self.leg_length_m, q, qd, qdd, c, sb, m):
            return None
        q[:, 1] = np.arctan2(sb, m)
        return JointMotion(q=q, qdot=qd, qddot=qdd, wrist_centre=c)

    def _joint_motion(self, p, v, acc, offset: int) -> JointMotion:
        l, L = self.tool_length_m, self.leg_length_m
        a, b = p[:, 3], p[:, 4]
        ad, bd = v[:, 3], v[:, 4]
        add, bdd = acc[:, 3], acc[:, 4]
        sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
        # d and its derivatives, written out per component (d_x has no alpha dependence)
        # d = [sb, -sa cb, ca cb]
        dx, dy, dz = sb, -sa * cb, ca * cb
        ddx = cb * bd
        ddy = -ca * cb * ad + sa * sb * bd
        ddz = -sa * cb * ad - ca * sb * bd
        ad2, bd2, adbd = ad * ad, bd * bd, ad * bd
        dddx = cb * bdd - sb * bd2
        dddy = -ca * cb * add + sa * sb * bdd + sa * cb * ad2 + 2.0 * ca * sb * adbd + sa * cb * bd2
        dddz = -sa * cb * add - ca * sb * bdd - ca * cb * ad2 + 2.0 * sa * sb * adbd - ca * cb * bd2
        cx, cy, cz = p[:, 0] + l * dx, p[:, 1] + l * dy, p[:, 2] + l * dz
        vx, vy, vz = v[:, 0] + l * ddx, v[:, 1] + l * ddy, v[:, 2] + l * ddz
        wx, wy, wz = acc[:, 0] + l * dddx, acc[:, 1] + l * dddy, acc[:, 2] + l * dddz
        cx2, cy2, cz2 = cx * cx, cy * cy, cz * cz
        L2 = L * L
        args = (L2 - cy2 - cz2, L2 - cz2 - cx2, L2 - cx2 - cy2)
        if not (np.all(args[0] > 0) and np.all(args[1] > 0) and np.all(args[2] > 0)):
            bad = offset + np.flatnonzero(~((args[0] > 0) & (args[1] > 0) & (args[2] > 0)))
            raise UnreachableError(f"{bad.size} pose(s) out of reach of the legs, first at sample {bad[0]}", bad)
        n = p.shape[0]
        q = np.empty((n, 5))
        qd = np.empty((n, 5))
        qdd = np.empty((n, 5))
        cs = (cx, cy, cz)
        vs = (vx, vy, vz)
        ws = (wx, wy, wz)
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            s = np.sqrt(args[i])
            q[:, 2 + i] = cs[i] + s
            # s' = -(c_j c_j' + c_k c_k') / s ; rho' = c' + s'
            sd = -(cs[j] * vs[j] + cs[k] * vs[k]) / s
            qd[:, 2 + i] = vs[i] + sd
            # s'' = -(c_j'^2 + c_k'^2 + c_j c_j'' + c_k c_k'' + s'^2) / s
            sdd = -(vs[j] * vs[j] + vs[k] * vs[k] + cs[j] * ws[j] + cs[k] * ws[k] + sd * sd) / s
            qdd[:, 2 + i] = ws[i] + sdd
        # Agile Eye: theta1 = alpha; theta2 = atan2(nn, m) with nn = sb, m = ca cb
        m = ca * cb
        md = -sa * cb * ad - ca * sb * bd
        mdd = -ca * cb * (ad2 + bd2) + 2.0 * sa * sb * adbd - sa * cb * add - ca * sb * bdd
        nn, nd, ndd = sb, cb * bd, dddx  # d_x = sin b, so its derivatives are the same
        DA = nn * nn + m * m
        num = m * nd - nn * md
        numd = m * ndd - nn * mdd
        DAd = 2.0 * (nn * nd + m * md)
        q[:, 0], qd[:, 0], qdd[:, 0] = a, ad, add
        q[:, 1] = np.arctan2(sb, m)
        qd[:, 1] = num / DA
        qdd[:, 1] = (numd * DA - num * DAd) / (DA * DA)
        return JointMotion(q=q, qdot=qd, qddot=qdd, wrist_centre=np.column_stack([cx, cy, cz]))


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a)


def _joint_motion_kernel(p, v, acc, l, L, q, qd, qdd, c, sb, m_out):  # pragma: no cover - compiled
    """:meth:`Kinematics._joint_motion` sample by sample, the same operations in the same order
    (so the same values): fills q (but q[:, 1]), qd, qdd (n, 5), the wrist centre c (n, 3), and
    sin b, cos a cos b (n,) for theta2; returns the number of samples out of reach or with DA = 0
    (then nothing is reliable). The legs written out, on scalars (leg k with its two others k + 1,
    k + 2 mod 3, as the reference's loop takes them)."""
    L2 = L * L
    bad = 0
    for i in range(p.shape[0]):
        sai, cai, sbi, cbi = np.sin(p[i, 3]), np.cos(p[i, 3]), np.sin(p[i, 4]), np.cos(p[i, 4])
        sb[i] = sbi
        ad, bd, add, bdd = v[i, 3], v[i, 4], acc[i, 3], acc[i, 4]
        ddx = cbi * bd
        ddy = -cai * cbi * ad + sai * sbi * bd
        ddz = -sai * cbi * ad - cai * sbi * bd
        ad2, bd2, adbd = ad * ad, bd * bd, ad * bd
        dddx = cbi * bdd - sbi * bd2
        dddy = -cai * cbi * add + sai * sbi * bdd + sai * cbi * ad2 + 2.0 * cai * sbi * adbd + sai * cbi * bd2
        dddz = -sai * cbi * add - cai * sbi * bdd - cai * cbi * ad2 + 2.0 * sai * sbi * adbd - cai * cbi * bd2
        c0, c1, c2 = p[i, 0] + l * sbi, p[i, 1] + l * (-sai * cbi), p[i, 2] + l * (cai * cbi)
        v0, v1, v2 = v[i, 0] + l * ddx, v[i, 1] + l * ddy, v[i, 2] + l * ddz
        w0, w1, w2 = acc[i, 0] + l * dddx, acc[i, 1] + l * dddy, acc[i, 2] + l * dddz
        m = cai * cbi
        m_out[i] = m
        md = -sai * cbi * ad - cai * sbi * bd
        mdd = -cai * cbi * (ad2 + bd2) + 2.0 * sai * sbi * adbd - sai * cbi * add - cai * sbi * bdd
        DA = sbi * sbi + m * m
        g0 = L2 - c1 * c1 - c2 * c2
        g1 = L2 - c2 * c2 - c0 * c0
        g2 = L2 - c0 * c0 - c1 * c1
        if not (DA != 0.0 and g0 > 0.0 and g1 > 0.0 and g2 > 0.0):
            bad += 1
            continue
        s = np.sqrt(g0)
        q[i, 2] = c0 + s
        sd = -(c1 * v1 + c2 * v2) / s
        qd[i, 2] = v0 + sd
        qdd[i, 2] = w0 + -(v1 * v1 + v2 * v2 + c1 * w1 + c2 * w2 + sd * sd) / s
        s = np.sqrt(g1)
        q[i, 3] = c1 + s
        sd = -(c2 * v2 + c0 * v0) / s
        qd[i, 3] = v1 + sd
        qdd[i, 3] = w1 + -(v2 * v2 + v0 * v0 + c2 * w2 + c0 * w0 + sd * sd) / s
        s = np.sqrt(g2)
        q[i, 4] = c2 + s
        sd = -(c0 * v0 + c1 * v1) / s
        qd[i, 4] = v2 + sd
        qdd[i, 4] = w2 + -(v0 * v0 + v1 * v1 + c0 * w0 + c1 * w1 + sd * sd) / s
        c[i, 0], c[i, 1], c[i, 2] = c0, c1, c2
        nd = cbi * bd
        num = m * nd - sbi * md
        numd = m * dddx - sbi * mdd
        DAd = 2.0 * (sbi * nd + m * md)
        q[i, 0], qd[i, 0], qdd[i, 0] = p[i, 3], ad, add
        qd[i, 1] = num / DA
        qdd[i, 1] = (numd * DA - num * DAd) / (DA * DA)
    return bad


_F2 = "float64[:, ::1]"
_F1 = "float64[::1]"
#: Tiered (``_numba``): compiled past 4 M rows, about what the reference does in the kernel's
#: compile time (0.8 s of CPU at 0.22 us a row, measured together on a loaded machine).
_KERNELS = Kernels(globals(), {"_joint_motion_kernel": f"({_F2}, {_F2}, {_F2}, float64, float64, {_F2}, {_F2}, "
                                                       f"{_F2}, {_F2}, {_F1}, {_F1})"},
                   "the kinematics' kernel", tiers={"_joint_motion_kernel": 4e6})
joint_motion_kernel = _KERNELS.get("_joint_motion_kernel")


def to_paper_twist(pose_dot) -> np.ndarray:
    """Reorder (N, 5) ``(xdot, ydot, zdot, alphadot, betadot)`` into the paper's twist order."""
    v = _rows(pose_dot, 5)
    return v[:, [3, 4, 0, 1, 2]]


# --- the tool axis ----------------------------------------------------------------------------
# The tool axis as CAM systems give it (APT's GOTO/x,y,z,i,j,k, a tool-axis vector i,j,k): the unit
# vector from the tool tip towards the spindle, d = [sin b, -sin a cos b, cos a cos b] (the
# opposite of the paper's p_tt, which points from the wrist centre to the tip). It covers the
# sphere once for alpha in (-90, 90] deg and beta in [-90, 90] deg; the wrist's +-45 deg lie well
# inside, where the inverse below is unique.


def axis_of_alpha_beta(alpha_beta_rad) -> np.ndarray:
    """Unit tool axes (N, 3) (tip towards spindle) of orientations (N, 2) or (2,) [rad].

    >>> axis_of_alpha_beta([0.0, 0.0]).tolist()
    [[0.0, -0.0, 1.0]]
    >>> axis_of_alpha_beta([0.0, math.radians(30)]).round(12).tolist()
    [[0.5, -0.0, 0.866025403784]]
    """
    ab = _rows(alpha_beta_rad, 2)
    return _d_and_partials(ab[:, 0], ab[:, 1])[0].T.copy()


def _unit_axes(axis) -> np.ndarray:
    """(N, 3) axes normalized; DegenerateAxisError for zero or non-finite rows."""
    u = _rows(axis, 3)
    norm = np.sqrt(np.einsum("ij,ij->i", u, u))
    bad = ~(np.isfinite(norm) & (norm > 0.0))
    if bad.any():
        idx = np.flatnonzero(bad)
        raise DegenerateAxisError(f"{idx.size} tool axis vector(s) zero or not finite, first at row {idx[0]}", idx)
    return u / norm[:, None]


def alpha_beta_rad_of_axis(axis) -> np.ndarray:
    """Orientations (N, 2) [rad] of tool axes (N, 3) or (3,) (any length, tip towards spindle).

    ``alpha = atan2(-u_y, u_z)``, ``beta = asin(u_x)`` of the normalized axis u: the inverse of
    :func:`axis_of_alpha_beta` for alpha in (-90, 90) deg and |beta| < 90 deg, so unique within
    the wrist's reach. An axis pointing down (u_z <= 0) gives |alpha| >= 90 deg; a horizontal axis
    along x (beta = +-90 deg) gives alpha = 0; alpha is in (-180, 180] deg. Raises :class:`DegenerateAxisError` for a zero or
    non-finite vector.

    >>> np.degrees(alpha_beta_rad_of_axis([0.0, -0.5, 0.8660254037844386])).round(9).tolist()
    [[30.0, 0.0]]
    """
    u = _unit_axes(axis)
    return np.column_stack([np.arctan2(0.0 - u[:, 1], u[:, 2]),  # 0 - 0 = +0: alpha(0, 0, -1) = +pi
                            np.arcsin(np.clip(u[:, 0], -1.0, 1.0))])


def tilt_rad_of_axis(axis) -> np.ndarray:
    """Tilt (N,) [rad] of tool axes (N, 3) from the vertical +z: ``acos(u_z)`` of the unit axis."""
    u = _unit_axes(axis)
    return np.arccos(np.clip(u[:, 2], -1.0, 1.0))


def tilt_rad_of_alpha_beta(alpha_beta_rad) -> np.ndarray:
    """Tilt (N,) [rad] of orientations (N, 2) [rad]: ``acos(cos a cos b)``."""
    ab = _rows(alpha_beta_rad, 2)
    return np.arccos(np.clip(np.cos(ab[:, 0]) * np.cos(ab[:, 1]), -1.0, 1.0))
