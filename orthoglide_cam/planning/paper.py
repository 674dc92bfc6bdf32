"""The paper's planner (after Caro et al. 2015): the quintic rest-to-rest law with the corrected
duration of the notes, and the time scaling that brings a stretch within the joint limits."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..limits import Limits
from ..path import Path, PrimKind, Stretch, tip_curvature
from .checks import CHECK_SLACK, JOINT_SHARES, SampleCheck
from .laws import PlannedStretch, PlanningError, QuinticLaw, guard_duration

__all__ = ["quintic_duration", "paper_rest_law", "gamma_scale", "cartesian_excess", "GAMMA_ROUNDS"]

#: Rounds of time scaling before a stretch is given up (PlanningError). From the third round on,
#: each overshoots by 1e-5 x 4^(round - 2) of the time, so the last ones add 4 % and 16 %: a
#: narrow peak of jerk between samples, which each new phase of the samples meets higher, ends
#: there. (With 8, a run of the corpus' LHchips4 planned from 512-row pieces was given up with
#: its jerk still 0.2 % over after rounds of 8.8, 3.6, 0.2, 1.0, 0.14 and 0.07 %.)
GAMMA_ROUNDS = 10
#: Points along u at which the quintic's lengths and curvature are taken (:func:`paper_rest_law`).
LENGTH_POINTS = 65


def quintic_duration(D_T: float, D_R: float, kV_T: float, kA_T: float, kV_R: float, kA_R: float,
                     kappa_max: float = 0.0) -> float:
    """Rest-to-rest duration [s] of the quintic law within Cartesian limits (notes, corrected).

    ``t_f = max(15 D_T / (8 kV_T), 15 D_R / (8 kV_R), sqrt(10 D_T / (sqrt 3 kA_T)),
    sqrt(10 D_R / (sqrt 3 kA_R)))``, and on a curved path also ``15 D_T / 8 sqrt(kappa / kA_T)``,
    which keeps the normal acceleration at the peak speed within kA_T.

    >>> round(quintic_duration(0.2003, 0.349, 1.2, 11.77, 3.27, 270.0), 4)
    0.3135
    """
    terms = [
        15.0 * D_T / (8.0 * kV_T),
        15.0 * D_R / (8.0 * kV_R),
        math.sqrt(10.0 * D_T / (math.sqrt(3.0) * kA_T)),
        math.sqrt(10.0 * D_R / (math.sqrt(3.0) * kA_R)),
    ]
    if kappa_max > 0:
        terms.append(15.0 * D_T / 8.0 * math.sqrt(kappa_max / kA_T))
    return max(terms)


def paper_rest_law(stretch: Stretch, lim: Limits, curvature: bool = True) -> QuinticLaw:
    """The quintic law of a rest-to-rest stretch within the Cartesian limits (the feed's, or the
    rapid limits for G00); without ``curvature``, the paper's literal duration (no term for the
    normal acceleration on a curved path: `paper-literal`)."""
    path = stretch.path
    tip_len, ang_len, kappa = _line_lengths(path) or _sampled_lengths(path)
    if stretch.rapid:
        vT, vR = lim.tip_speed, lim.ang_speed
    else:
        vT = min(float(path.feed_tip_m_s[0]) * lim.speed_scale, lim.tip_speed)
        vR = min(float(path.feed_ang_rad_s[0]) * lim.speed_scale, lim.ang_speed)
    tf = quintic_duration(tip_len, ang_len, vT, lim.tip_accel, vR, lim.ang_accel, kappa if curvature else 0.0)
    # D_R is the norm of the angular motion: the per-angle limits then hold as well.
    return QuinticLaw(path.length, tf, float(path.u0[0]))


def _sampled_lengths(path: Path) -> tuple[float, float, float]:
    """The tip's and the orientation's lengths along a path (trapezoids over 65 points evenly
    spaced in u) and its largest tip curvature at those points."""
    uu = path.u0[0] + np.linspace(0.0, path.length, LENGTH_POINTS)
    _, D1, D2 = path.evaluate(uu)
    tip_len = float(np.trapezoid(np.linalg.norm(D1[:, :3], axis=1), uu))
    ang_len = float(np.trapezoid(np.linalg.norm(D1[:, 3:], axis=1), uu))
    return tip_len, ang_len, float(tip_curvature(D1, D2).max())


def _line_lengths(path: Path) -> tuple[float, float, float] | None:
    """:func:`_sampled_lengths` of a path of one line (the orientation linear in alpha, beta: no
    great circle), the same floats without evaluating it: its derivative along u is its
    direction at every point, and its second derivative zero (no curvature). The norms are
    numpy's of a row (its squares summed in order), and the trapezoids of a constant c over the
    intervals d are the sums of the products d c (d (c + c) / 2 is d c to the bit), summed as
    numpy sums them; None for any other path."""
    if len(path) != 1 or path.kind[0] != PrimKind.LINE:
        return None
    row = path.lines_p[path.ref[0]]
    if row[2, 3] > 0:  # (a great circle: the orientation's rate varies along it)
        return None
    x, y, z, a, b = (float(v) for v in row[1])
    tip, ang = math.sqrt((x * x + y * y) + z * z), math.sqrt(a * a + b * b)
    du = np.diff(path.u0[0] + np.linspace(0.0, path.length, LENGTH_POINTS))
    return float(np.add.reduce(du * tip)), float(np.add.reduce(du * ang)), 0.0


def gamma_scale(ps: PlannedStretch, check: Callable[[PlannedStretch], SampleCheck],
                first: SampleCheck | None = None, joints_only: bool = False) -> None:
    """The paper's time scaling, repeated until every sample of the stretch is within limits.

    ``check`` checks the samples of a planned stretch (``first``: the check of ``ps`` as it is,
    if done already). Scaling time by k divides rates by k and accelerations by k^2 on the same
    path, so one step is exact at the old samples; the new samples fall elsewhere, hence the
    check again. Where the new samples keep landing a little higher (a peak between samples),
    the later rounds overshoot by a growing margin (1e-5, 4e-5, ... of the time), so that it ends.
    """
    chk = first
    for rnd in range(GAMMA_ROUNDS):
        if chk is None:
            chk = check(ps)
        gamma = chk.gamma(joints_only)
        if not gamma > 1.0 + CHECK_SLACK:
            ps.samples = chk.blocks()  # checked at exactly the final law's samples
            if joints_only:
                ps.excess = cartesian_excess(ps, chk)
            return
        gamma = gamma * (1.0 + 1e-9 + (1e-5 * 4.0 ** (rnd - 2) if rnd >= 2 else 0.0)) + 1e-12
        ps.law = ps.law.scaled(gamma)
        ps.duration = ps.law.duration
        ps.gamma *= gamma
        guard_duration(ps.stretch, ps.duration)
        chk = None
    raise PlanningError("time scaling did not converge", line=ps.stretch.first_line)


def cartesian_excess(ps: PlannedStretch, chk: SampleCheck) -> dict[str, tuple[float, int]]:
    """The shares of the tip's and the orientation's limits over 1 that a stretch planned by the
    paper's literal method keeps (its gamma looks at the joints alone): share -> (peak, the
    G-code line of the worst sample over a limit)."""
    over = {str(k): v for k, v in chk.peak.items() if k not in JOINT_SHARES and v > 1.0 + CHECK_SLACK}
    if not over or chk.bad_t.size == 0:
        return {}
    t = chk.bad_t[np.argmax(chk.bad_worst)]
    u = ps.law.sample(np.array([t]))[0]
    line = int(ps.stretch.path.line[ps.stretch.path.locate(u)][0])
    return {k: (v, line) for k, v in over.items()}
