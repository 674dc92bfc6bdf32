"""The shares of the limits at a block of a planned stretch's samples.

A block of samples is sampled from the time law, evaluated along the path, projected through
the inverse models, and measured against every limit (:class:`~orthoglide_cam.limits.Ratio`):
speeds, accelerations, jerks between consecutive samples and the sampling consistency. The
compiled kernels (``_check_kernel``) give the numpy references' values
(:func:`sample_ratios_numpy`) bit for bit. :mod:`.checks` checks whole stretches with them.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics import Kinematics
from ..limits import RESIDUAL_SHARE, Limits, Ratio
from ..path import StretchKind
from ..path.primitives import use_compiled
from ._check_kernel import filtered_law as filtered_law_kernel, grid_law as grid_law_kernel
from ._check_kernel import quintic_law as quintic_law_kernel, ratios as ratios_kernel
from .grid import rowmax
from .kept import _joint_slice
from .laws import FilteredLaw, GridLaw, PlannedStretch, QuinticLaw, _f, sample_stretch

__all__ = ["sample_ratios", "sample_ratios_numpy", "sample_motion", "sample_block", "consistency_row", "JOINT_SHARES"]


def _norm(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", a, a))


def sample_motion(ps: PlannedStretch, t_local: np.ndarray, engine: str = "auto") -> tuple:
    """:func:`~.laws.sample_stretch`'s values, bit for bit: with the compiled engine (see
    ``path.ENGINES``), the path's pose and its time derivatives in one pass (``Path.motion``)."""
    if engine == "numpy" or ps.stretch.kind == StretchKind.DWELL:
        return sample_stretch(ps, t_local)
    path, law = ps.stretch.path, ps.law
    n = t_local.shape[0]
    if isinstance(law, GridLaw) and len(path) and use_compiled(engine, grid_law_kernel, n):
        u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
        grid_law_kernel(_f(law.t), _f(law.u), _f(law.x), float(law.k), float(law.k**2), _f(t_local), _f(path.u0),
                        u, ud, udd, idx)
    elif (isinstance(law, FilteredLaw) and len(path) and law.base.u.size >= 2
          and use_compiled(engine, filtered_law_kernel, n)):
        u, ud, udd, idx = _filtered_motion(law, path, np.asarray(t_local, dtype=float))
    elif isinstance(law, QuinticLaw) and len(path) and use_compiled(engine, quintic_law_kernel, n):
        u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
        quintic_law_kernel(float(law.length), float(law.tf), float(law.tf**2), float(law.start), _f(t_local),
                           _f(path.u0), u, ud, udd, idx)
    else:
        u, ud, udd = law.sample(t_local)
        idx = path.locate(u)
    X, V, Acc = path.motion(u, ud, udd, idx, engine=engine)
    return X, V, Acc, path.line[idx], idx


def _filtered_motion(law: FilteredLaw, path, t: np.ndarray) -> tuple:
    """A filtered law's u, udot, uddot at times t and the primitives holding u: the compiled
    kernel where the filter's window lies in this segment's own base (t >= tf) or, for a law
    without history, in its rest before it; the numpy reference (``FilteredLaw.sample``,
    ``Path.locate``) where it reaches into the run's earlier segments; the same values bit for
    bit."""
    n = t.shape[0]
    u, ud, udd, idx = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
    base = law.base
    if not law._chain:  # (before its base, the law stands at its start: the kernel's rest)
        filtered_law_kernel(_f(base.t), _f(base.u), _f(base.x), _f(law.area), float(base.k), float(law.tf),
                            law.u_lowest, float(law._rest_u), _f(t), _f(path.u0), u, ud, udd, idx)
        return u, ud, udd, idx
    late = ~((t - law.tf) < 0.0)  # (the reference's test: nothing before this base)
    whole = bool(late.all())
    tl = t if whole else np.ascontiguousarray(t[late])
    out = (u, ud, udd, idx) if whole else tuple(np.empty(tl.size, dtype=a.dtype) for a in (u, ud, udd, idx))
    filtered_law_kernel(_f(base.t), _f(base.u), _f(base.x), _f(law.area), float(base.k), float(law.tf),
                        law.u_lowest, math.nan, _f(tl), _f(path.u0), *out)
    if not whole:
        early = ~late
        u[late], ud[late], udd[late], idx[late] = out
        ue, ude, udde = law.sample(t[early])
        u[early], ud[early], udd[early], idx[early] = ue, ude, udde, path.locate(ue)
    return u, ud, udd, idx


def sample_block(ps: PlannedStretch, t_local: np.ndarray, kin: Kinematics, motion=None, engine: str = "auto") -> tuple:
    """The sampled motion of a block of samples at local times t_local (n,) [s]: (t_local, X, V,
    A, lines, primitive index, joint motion), poses in m and rad and their rates (/s, /s^2). The
    one computation that both the planner's check and the table use; ``motion``: the output of
    ``sample_motion(ps, t_local)`` if already computed. Raises UnreachableError out of reach."""
    X, V, Acc, lines, idx = sample_motion(ps, t_local, engine) if motion is None else motion
    return (t_local, X, V, Acc, lines, idx, kin.joint_motion(X, V, Acc, engine=engine))


#: The ratios of :func:`sample_ratios`, in the rows of the compiled kernel's output.
_RATIOS = (Ratio.FEED, Ratio.TIP_ACCEL, Ratio.ANGULAR_FEED, Ratio.ANGULAR_SPEED, Ratio.ANGULAR_ACCEL,
           Ratio.JOINT_SPEED, Ratio.JOINT_ACCEL)
_NONE = np.zeros((0, 5))
_ZERO5 = np.zeros(5)
_NO_SPAN = np.zeros(0)


def sample_ratios(ps: PlannedStretch, t_local: np.ndarray, kin: Kinematics, lim: Limits, joints: bool = True,
                  keep: list | None = None, engine: str = "auto", rate_hz: float | None = None,
                  t_before: float | None = None) -> dict[Ratio, np.ndarray]:
    """Share of each limit at the samples at local times t_local (n,): Ratio -> (n,) (the joints'
    only with ``joints``). ``keep``, if given, receives the sampled motion (:func:`sample_block`)
    for reuse. ``engine`` (``path.ENGINES``): the compiled kernels give the values of the numpy
    references (:func:`sample_ratios_numpy`) bit for bit. With ``lim.jerk_limited`` and the
    controller's ``rate_hz``, also the jerk shares (:func:`_jerk_rows`; ``t_before``: the local
    time of the sample before the first, if not one period before it)."""
    keys, rows = _ratio_rows(ps, t_local, kin, lim, joints, keep, engine, rate_hz, t_before)
    return dict(zip(keys, rows))


def _ratio_rows(ps: PlannedStretch, t_local: np.ndarray, kin: Kinematics, lim: Limits, joints: bool,
                keep: list | None, engine: str, rate_hz: float | None = None,
                t_before: float | None = None) -> tuple[tuple[Ratio, ...], np.ndarray]:
    """:func:`sample_ratios` as the ratios and their rows (k, n)."""
    if not use_compiled(engine, ratios_kernel, t_local.shape[0]):
        r = sample_ratios_numpy(ps, t_local, kin, lim, joints, keep, rate_hz, t_before)
        return tuple(r), np.array(list(r.values())).reshape(len(r), t_local.shape[0])
    q_before = end = q_end = None
    n = t_local.shape[0]
    jerk_on = bool(lim.jerk_limited and rate_hz is not None and n)
    f = _factors(lim, rate_hz if jerk_on else None)
    if jerk_on:
        # the sample before the first (see _jerk_rows) sampled and projected with the others, and
        # so is the end of a law at rest after it, where the last sample is near it
        rest = _at_rest(ps.law)
        tail = rest[1] and float(t_local[-1]) + 1.0 / rate_hz >= ps.duration
        t_ext = np.empty(n + (2 if tail else 1))
        t_ext[0] = _time_before(ps, t_local, rate_hz, t_before, rest)
        t_ext[1:n + 1] = t_local
        if tail:
            t_ext[-1] = ps.duration
        ext = sample_motion(ps, t_ext, engine)
        inner = slice(1, n + 1)
        motion = tuple(a[inner] for a in ext)
        end = tuple(a[-1:] for a in ext) if tail else None
    else:
        motion = sample_motion(ps, t_local, engine)
    _, V, Acc, _, idx = motion
    qd = qdd = _NONE
    qd_before = None
    if joints:
        if not jerk_on:
            block = sample_block(ps, t_local, kin, motion, engine)
        else:
            jm = kin.joint_motion(*ext[:3], engine=engine)
            q_before, qd_before = jm.qddot[0], jm.qdot[0]
            q_end = jm.qddot[-1] if end is not None else None
            block = (t_local, *motion, _joint_slice(jm, inner))
        qd, qdd = block[-1].qdot, block[-1].qddot
        if keep is not None:
            keep.append(block)
    path = ps.stretch.path
    k = 7 if joints else 5
    nj = (3 if joints else 2) if jerk_on else 0
    # (the jerk's rows after the ratios, the consistency's last)
    out = np.empty((k + nj + (1 if jerk_on else 0), n))
    if jerk_on:  # (the jerks and the consistency in the same pass, from the sample before the first)
        a0, q0 = _f(ext[2][0]), (_f(q_before) if joints else _ZERO5)
        jerk_args = (_kernel_spans(t_local, rate_hz, rest), *f[1][:3], _f(ext[1][0]),
                     _f(qd_before) if joints else _ZERO5, *f[1][3:])
        cons = out[-1]
    else:
        a0, q0, cons = _ZERO5, _ZERO5, _NO_SPAN
        jerk_args = _NO_JERKS
    ratios_kernel(V, Acc, qd, qdd, np.ascontiguousarray(path.feed_tip_m_s, dtype=float),
                  np.ascontiguousarray(path.feed_ang_rad_s, dtype=float), np.ascontiguousarray(idx, dtype=np.int64),
                  *f[0], a0, q0, *jerk_args, out[:k + nj], cons)
    if not jerk_on:
        return _RATIOS[:k], out
    if tail:  # (the last sample's change to the rest at the end: _jerk_rows' part after the kernel's rows)
        _jerk_rows(ps, t_local, Acc, qdd if joints else None, kin, lim, rate_hz, engine, rows=out[k:k + nj], end=end,
                   q_end=q_end)
    return _RATIOS[:k] + _JERKS[:nj] + (Ratio.CONSISTENCY,), out


#: The ratios kernel's arguments without the jerks.
_NO_JERKS = (_NO_SPAN, 0.0, 0.0, _ZERO5, _ZERO5, _ZERO5, 0.0, 0.0, _ZERO5, 0.0)
#: The jerk shares, in the rows of the compiled kernel's output after the ratios.
_JERKS = (Ratio.TIP_JERK, Ratio.ANGULAR_JERK, Ratio.JOINT_JERK)
#: The ratios kernel's factors of a run's limits (and its rate, for the jerks), made once each:
#: (limits, rate) -> (the limits, (the ratios' factors, the jerks' and the consistency's)).
_FACTORS: dict = {}


def _factors(lim: Limits, rate_hz: float | None) -> tuple:
    """The ratios kernel's factors of ``lim`` (its speed scale and tip speed, inverse limits) and,
    with ``rate_hz``, those of the jerks and of the consistency (:func:`consistency_factors`);
    kept per limits object (its arrays are not changed: Limits is frozen)."""
    key = (id(lim), rate_hz)
    hit = _FACTORS.get(key)
    if hit is not None and hit[0] is lim:
        return hit[1]
    ratios = (float(lim.speed_scale), float(lim.tip_speed), 1.0 / lim.tip_accel, 1.0 / lim.ang_speed,
              1.0 / lim.ang_accel, np.ascontiguousarray(1.0 / lim.joint_speed, dtype=float),
              np.ascontiguousarray(1.0 / lim.joint_accel, dtype=float))
    jerks = () if rate_hz is None else (1.0 / lim.tip_jerk, 1.0 / lim.ang_jerk, _f(1.0 / lim.joint_jerk),
                                        *consistency_factors(lim, rate_hz))
    if len(_FACTORS) >= 64:  # (a few runs' limits at most in a process; bounded all the same)
        _FACTORS.clear()
    _FACTORS[key] = (lim, (ratios, jerks))
    return ratios, jerks


def _at_rest(law) -> tuple[bool, bool]:
    """Whether a law stands still before it starts and after it ends (a rest-to-rest law, a
    run's first and last segments); a segment of a run planned window by window moves across
    its joins, where the law of the segment beside it is its own (the filter's history)."""
    if isinstance(law, FilteredLaw):
        return not law._chain and float(law.base.x[0]) == 0.0, law.tail
    if isinstance(law, QuinticLaw):
        return True, True
    return float(law.x[0]) == 0.0, float(law.x[-1]) == 0.0


def _time_before(ps: PlannedStretch, t_local: np.ndarray, rate_hz: float, t_before: float | None,
                 rest: tuple[bool, bool] | None = None) -> float:
    """The local time of the sample :func:`_jerk_rows` measures the first one's change from
    (``rest``: ``_at_rest(ps.law)`` if known)."""
    dt = 1.0 / rate_hz
    t_first = float(t_local[0])
    if (_at_rest(ps.law) if rest is None else rest)[0] and t_first - dt < 0.0:
        return 0.0
    return t_first - dt if t_before is None else t_before


def _spans(ps: PlannedStretch, t_local: np.ndarray, rate_hz: float,
           rest: tuple[bool, bool] | None = None) -> np.ndarray:
    """The time (n,) [s] over which :func:`_jerk_rows` measures each sample's change: one period,
    but the first sample's from the rest before the law, over the time since its start
    (``rest``: ``_at_rest(ps.law)`` if known)."""
    dt = 1.0 / rate_hz
    span = np.full(t_local.size, dt)
    t_first = float(t_local[0])
    if (_at_rest(ps.law) if rest is None else rest)[0] and t_first - dt < 0.0:
        span[0] = max(t_first, 1e-300)  # (a sample at the very start: no change from the rest)
    return span


#: One period per sample at each rate [s] (rate -> (m,)), for :func:`_kernel_spans`: sliced, never
#: written (numba's signatures take writable arrays only, so it is not marked read-only).
_PERIODS: dict = {}


def _kernel_spans(t_local: np.ndarray, rate_hz: float, rest: tuple[bool, bool]) -> np.ndarray:
    """:func:`_spans`' values for the ratios kernel, which only reads them: where no sample is
    measured from the rest before the law (all but a law's first block), a slice of one array of
    periods kept per rate, not an array filled again for every piece (a check's jerk-limited
    pieces are three times as many as its pieces without the jerks)."""
    n, dt = t_local.size, 1.0 / rate_hz
    if rest[0] and float(t_local[0]) - dt < 0.0:
        return _spans(None, t_local, rate_hz, rest)
    periods = _PERIODS.get(rate_hz)
    if periods is None or periods.size < n:
        if len(_PERIODS) >= 8:  # (a rate or two in a process; bounded all the same)
            _PERIODS.clear()
        periods = _PERIODS[rate_hz] = np.full(max(n, 1 << 16), dt)
    return periods[:n]


def _jerk_rows(ps: PlannedStretch, t_local: np.ndarray, Acc: np.ndarray, qdd: np.ndarray | None, kin: Kinematics,
               lim: Limits, rate_hz: float | None, engine: str = "auto",
               t_before: float | None = None, before: tuple | None = None,
               q_before: np.ndarray | None = None, rows: np.ndarray | None = None, end: tuple | None = None,
               q_end: np.ndarray | None = None) -> dict[Ratio, np.ndarray]:
    """The jerk shares at the samples (empty without ``lim.jerk_limited`` or ``rate_hz``): the
    change of the tip's, the angles' and (``qdd`` given) each joint's acceleration from the
    sample one period before to this one, over the period, against its jerk limit.

    Where the law stands still before it starts, the first sample is measured from that rest
    over the time since, and the last, where it stands still after it ends, to that rest over
    the time left: the written sample before the first (or after the last) is another stretch's,
    which does the same on its side; so the change between the two, over the period, is within
    the limit too (each is within its limit times its part of the period). The sample before the
    first is at ``t_before`` if given (a block's first sample inside a stretch: the sample before
    it, at its own time, so that a check in blocks gives the values of a check whole), else one
    period before. ``before``, ``q_before``: that sample's motion and (with ``qdd``) its joints'
    accelerations, if sampled already (at :func:`_time_before`); ``end``, ``q_end``: the same of
    the law's end, where the last sample is measured to it. ``rows``: the changes over the
    period (k, n) computed already (by the compiled ratios kernel, ``_check_kernel._ratios``: the
    same values), to which only the last sample's change to the rest at the end is added (the
    values returned are its rows); without, numpy computes them (the reference)."""
    if not (lim.jerk_limited and rate_hz is not None and t_local.size):
        return {}
    dt = 1.0 / rate_hz
    rest_after = _at_rest(ps.law)[1]
    if rows is not None:
        out = dict(zip((Ratio.TIP_JERK, Ratio.ANGULAR_JERK, Ratio.JOINT_JERK), rows))
    else:
        if before is None:
            before = sample_motion(ps, np.array([_time_before(ps, t_local, rate_hz, t_before)]), engine)
        span = _spans(ps, t_local, rate_hz)
        dA = np.concatenate([before[2], Acc[:-1]])
        np.subtract(Acc, dA, out=dA)
        dA /= span[:, None]
        out = {Ratio.TIP_JERK: _norm(dA[:, :3]) * (1.0 / lim.tip_jerk),
               Ratio.ANGULAR_JERK: rowmax(np.abs(dA[:, 3:])) * (1.0 / lim.ang_jerk)}
        if qdd is not None:
            if q_before is None:
                q_before = kin.joint_motion(*before[:3], engine=engine).qddot
            dq = np.concatenate([q_before, qdd[:-1]])
            np.subtract(qdd, dq, out=dq)
            dq /= span[:, None]
            out[Ratio.JOINT_JERK] = rowmax(np.abs(dq) * (1.0 / lim.joint_jerk))
    tail = rest_after and float(t_local[-1]) + dt >= ps.duration
    if tail:  # the last sample to the rest at the end
        if end is None:
            end = sample_motion(ps, np.array([ps.duration]), engine)
        left = max(ps.duration - float(t_local[-1]), 1e-300)
        dA_end = np.abs(end[2][0] - Acc[-1]) / left
        out[Ratio.TIP_JERK][-1] = max(out[Ratio.TIP_JERK][-1], float(np.linalg.norm(dA_end[:3])) / lim.tip_jerk)
        out[Ratio.ANGULAR_JERK][-1] = max(out[Ratio.ANGULAR_JERK][-1], float(dA_end[3:].max()) / lim.ang_jerk)
    if qdd is not None:
        if tail:
            if q_end is None:
                q_end = kin.joint_motion(*end[:3], engine=engine).qddot[0]
            last = float((np.abs(q_end - qdd[-1]) / left / lim.joint_jerk).max())
            out[Ratio.JOINT_JERK][-1] = max(out[Ratio.JOINT_JERK][-1], last)
    return out


def sample_ratios_numpy(ps: PlannedStretch, t_local: np.ndarray, kin: Kinematics, lim: Limits, joints: bool = True,
                        keep: list | None = None, rate_hz: float | None = None,
                        t_before: float | None = None) -> dict[Ratio, np.ndarray]:
    """:func:`sample_ratios` by numpy alone (the reference of the compiled kernels)."""
    motion = sample_stretch(ps, t_local)
    X, V, Acc, lines, idx = motion
    path = ps.stretch.path
    feed = np.minimum(path.feed_tip_m_s[idx] * lim.speed_scale, lim.tip_speed)
    out = {
        Ratio.FEED: _norm(V[:, :3]) / feed,
        Ratio.TIP_ACCEL: _norm(Acc[:, :3]) * (1.0 / lim.tip_accel),
        Ratio.ANGULAR_FEED: _norm(V[:, 3:]) / (path.feed_ang_rad_s[idx] * lim.speed_scale),
        Ratio.ANGULAR_SPEED: rowmax(np.abs(V[:, 3:])) * (1.0 / lim.ang_speed),
        Ratio.ANGULAR_ACCEL: rowmax(np.abs(Acc[:, 3:])) * (1.0 / lim.ang_accel),
    }
    if joints:
        block = sample_block(ps, t_local, kin, motion, "numpy")
        jm = block[-1]
        out[Ratio.JOINT_SPEED] = rowmax(np.abs(jm.qdot) * (1.0 / lim.joint_speed))
        out[Ratio.JOINT_ACCEL] = rowmax(np.abs(jm.qddot) * (1.0 / lim.joint_accel))
        if keep is not None:
            keep.append(block)
    if not (lim.jerk_limited and rate_hz is not None and t_local.size):
        return out
    before = sample_stretch(ps, np.array([_time_before(ps, t_local, rate_hz, t_before)]))
    jb = kin.joint_motion(*before[:3], engine="numpy") if joints else None
    out.update(_jerk_rows(ps, t_local, Acc, block[-1].qddot if joints else None, kin, lim, rate_hz, "numpy", t_before,
                          before, None if jb is None else jb.qddot))
    out[Ratio.CONSISTENCY] = consistency_row(V, Acc, block[-1].qdot if joints else None,
                                             block[-1].qddot if joints else None, before,
                                             None if jb is None else jb.qdot, None if jb is None else jb.qddot,
                                             0.5 * _spans(ps, t_local, rate_hz), lim, rate_hz)
    return out


def consistency_factors(lim: Limits, rate_hz: float) -> tuple:
    """The consistency share's factors: 1 / (the tip's, the angles' and each joint's acceleration
    limit x the period), and 1 / :data:`~orthoglide_cam.limits.RESIDUAL_SHARE`."""
    dt = 1.0 / rate_hz
    return (1.0 / (lim.tip_accel * dt), 1.0 / (lim.ang_accel * dt), _f(1.0 / (lim.joint_accel * dt)),
            1.0 / RESIDUAL_SHARE)


def consistency_row(V: np.ndarray, Acc: np.ndarray, qd: np.ndarray | None, qdd: np.ndarray | None, before: tuple,
                    qd_before: np.ndarray | None, qdd_before: np.ndarray | None, half: np.ndarray, lim: Limits,
                    rate_hz: float) -> np.ndarray:
    """The sampling consistency at each sample (:data:`Ratio.CONSISTENCY`), by whole arrays: how
    far the change of the tip's, the angles' and (``qd`` given) each joint's rate from the sample
    before (``before``, ``qd_before``, ``qdd_before``: as :func:`_jerk_rows` takes them, at
    :func:`_time_before`) is from the trapezoid of their accelerations over that time, against
    (the acceleration limit x the period), over :data:`~orthoglide_cam.limits.RESIDUAL_SHARE`. A
    geometric feature crossed between two samples (a short blend at speed) leaves the
    accelerations at both smooth, and their jerk within its limit, but not this: the table must
    not hide an acceleration pulse between its rows. At a stretch's start from rest the first
    sample is measured from that rest over the time since (the written table's interval there
    holds that, the stretch before standing still): ``half`` (n,) is half of each sample's time
    from the one before (:func:`_spans`). The reference of the compiled ratios kernel's
    consistency (``_check_kernel._ratios``), which gives its values bit for bit."""
    return _consistency_numpy(V, Acc, qd, qdd, before, qd_before, qdd_before, half, *consistency_factors(lim, rate_hz))


def _consistency_numpy(V, Acc, qd, qdd, before, qd_before, qdd_before, half, inv_tip, inv_ang, inv_joint, inv_rule):
    """:func:`consistency_row`'s shares, its factors given."""
    half = half[:, None]

    def residual(v, a, v0, a0):
        dv = np.concatenate([v0, v[:-1]])
        np.subtract(v, dv, out=dv)
        a_mean = np.concatenate([a0, a[:-1]])
        a_mean += a
        a_mean *= half
        dv -= a_mean
        return dv

    r = residual(V, Acc, before[1], before[2])
    share = np.maximum(_norm(r[:, :3]) * inv_tip, rowmax(np.abs(r[:, 3:])) * inv_ang)
    if qd is not None:
        share = np.maximum(share, rowmax(np.abs(residual(qd, qdd, qd_before, qdd_before)) * inv_joint))
    share *= inv_rule
    return share


#: The shares of the joints' own limits (the rest are the tip's and the orientation's).
JOINT_SHARES = (Ratio.JOINT_SPEED, Ratio.JOINT_ACCEL, Ratio.JOINT_JERK)
