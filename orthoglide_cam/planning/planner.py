"""Planning whole stretches: one alone (either planner), or consecutive rest-to-rest stretches
together (the optimal planner), each checked at its controller samples and repaired.

The optimal planner's law is sampled at the controller's instants and checked there; any sample
over a limit tightens the grid intervals around it and the stretch is planned again (at most
:data:`REPAIR_ROUNDS` rounds), and a last exact time scaling guarantees every limit at every
written sample.
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import numpy as np

from ..kinematics import Kinematics, UnreachableError
from ..limits import Limits
from ..path import Path, Stretch, StretchKind, use_compiled
from ._check_kernel import grid_law as grid_law_kernel
from ._check_kernel import repair_fill
from .checks import CHECK_SLACK, SampleCheck, check_samples
from .grid import MAX_GRID_INTERVALS, GridProblem, build_problem, make_grid, refine_problem, slice_problem
from .jerk import jerk_bounds
from .laws import FilteredLaw, GridLaw, PlannedStretch, PlanningError, _f, filter_time, guard_duration
from .paper import gamma_scale, paper_rest_law
from .topp import Passes, topp

__all__ = ["grid_law", "faster_rest", "plan_stretch", "plan_within_reach", "plan_rests", "optimal_problem", "join_paths", "groupable",
           "joins_group", "repair_factors", "stop_after", "PLAN_MARGIN", "REPAIR_ROUNDS", "STOP_AFTER_S", "PARTIAL_ROUNDS",
           "GROUP_STRETCHES", "GROUP_PRIMITIVES"]

#: The optimal planner plans to this fraction of each acceleration limit and joint speed limit,
#: to absorb what varies between grid points; samples are then checked against the full limits.
PLAN_MARGIN = 0.998
#: Rounds of local tightening before the exact time scaling is applied.
REPAIR_ROUNDS = 6
#: A check after a repair stops this long [s] after its first sample over a limit (the rest
#: would be checked again after the next repair: it moves them in time), at most
#: :data:`PARTIAL_ROUNDS` times per stretch; only a complete check counts as a round.
STOP_AFTER_S = 5.0
PARTIAL_ROUNDS = 48
#: Rounds of refinement of the grid (each reaches 64 times finer; a second round gains 0.03 % of
#: cycle time on the finishing sample for 12 % more planning time).
REFINE_ROUNDS = 1
#: At most this many rest-to-rest stretches, and this many primitives, are planned together.
GROUP_STRETCHES = 64
GROUP_PRIMITIVES = 4096


def grid_law(u: np.ndarray, x: np.ndarray, lim: Limits, like: GridLaw | FilteredLaw | None = None) -> GridLaw | FilteredLaw:
    """The law of a grid solution ``x`` on nodes ``u`` of a rest-to-rest stretch: as it is, or,
    with ``lim.jerk_limited``, through the moving average of ``lim.filter_time_s`` that makes it
    jerk-limited (:class:`~.laws.FilteredLaw`). ``like``: the law it repairs (on the same nodes:
    what did not change taken over, :meth:`~.laws.GridLaw.with_speeds`)."""
    base = like.base if isinstance(like, FilteredLaw) else like
    law = GridLaw(u, x) if base is None else base.with_speeds(u, x)
    tf = filter_time(lim)
    return FilteredLaw(law, tf) if tf > 0.0 else law


def plan_stretch(stretch: Stretch, *, planner: str, lim: Limits, rate_hz: float, t0: float, leg_length_m: float,
                 joints: bool = True, engine: str = "auto",
                 max_grid_intervals: int = MAX_GRID_INTERVALS) -> PlannedStretch:
    """Time law of one stretch starting at global time t0, checked at its controller samples.

    ``planner`` is "optimal", "paper" or "paper-literal" (the paper's method as published: its
    quintic's duration without the curvature term, its time scaling on the joints' limits alone;
    the Cartesian excess it keeps is in ``PlannedStretch.excess``). ``joints=False`` plans with the Cartesian limits only
    (for a stretch that leaves the reach of the legs: it is infeasible anyway, but still gets a
    time law for the report). ``engine`` runs the planner's kernels (see
    :data:`~orthoglide_cam.path.ENGINES`); a stretch whose grid needs more than
    ``max_grid_intervals`` intervals is refused. Raises UnreachableError where the legs cannot
    reach the path with ``joints``.
    """
    if stretch.kind == StretchKind.DWELL:
        guard_duration(stretch, stretch.dwell_s)
        return PlannedStretch(stretch, None, stretch.dwell_s)
    kin = Kinematics(leg_length_m, stretch.tool_length_m)
    check = partial(check_samples, t0=t0, rate_hz=rate_hz, kin=kin, lim=lim, joints=joints)
    path = stretch.path
    if planner in ("paper", "paper-literal"):
        literal = planner == "paper-literal"
        if stretch.kind == StretchKind.REST:
            law = paper_rest_law(stretch, lim, curvature=not literal)
        else:
            u = make_grid(path, max_intervals=max_grid_intervals)
            prob = build_problem(path, u, None, lim, 1.0, engine=engine)
            jerk_bounds(prob, path, None, lim, rounds=0)
            law = grid_law(u, topp(prob, engine=engine), lim)
        guard_duration(stretch, law.duration)
        ps = PlannedStretch(stretch, law, law.duration)
        gamma_scale(ps, check, joints_only=literal)
        guard_duration(stretch, ps.duration)
        return ps
    if planner != "optimal":
        raise ValueError(f"unknown planner {planner!r}")
    prob, x = optimal_problem(path, kin if joints else None, lim, engine=engine, max_grid_intervals=max_grid_intervals)
    return _checked_rest(stretch, prob, x, check, engine, lim)


def faster_rest(ps: PlannedStretch, lim: Limits, check, quintic: "_Quintic | None" = None) -> PlannedStretch:
    """With the jerk limited, a rest-to-rest move takes the paper's quintic law instead where
    that is faster, time-scaled within every limit: the filtered law pays the filter's width on
    every move, and on a short move the quintic's smooth bell can be quicker. ``quintic``: the
    quintic of this move as far as :func:`_checked` looked at it (its check, its scaling)."""
    stretch = ps.stretch
    if not lim.jerk_limited or stretch.kind != StretchKind.REST:
        return ps
    q = _Quintic(stretch, lim, check) if quintic is None else quintic
    if not q.law.duration < ps.duration:
        return ps
    alt = q.scaled(ps)
    return alt if alt is not None and alt.duration < ps.duration else ps


class _Quintic:
    """The quintic of a rest-to-rest move (:func:`faster_rest`), checked and scaled when first
    needed: while the optimal law is repaired (:func:`_checked`), once the optimal law is slower
    than the quintic unscaled, the quintic is checked and scaled, and if it is faster than the
    optimal law as it stands, the repairs stop there. Repairs and time scaling only slow a law
    (its limits tightened, its time stretched), so the optimal law would end slower still, and
    :func:`faster_rest` would take the quintic: the same choice, the optimal law's last rounds
    left undone."""

    def __init__(self, stretch: Stretch, lim: Limits, check):
        self.law, self.stretch, self.check = paper_rest_law(stretch, lim), stretch, check
        self._first: SampleCheck | None = None
        self.alt: PlannedStretch | None = None  #: scaled to the end (None: not yet, or it failed)
        self._failed = False  # (its scaling did not converge: faster_rest's own order decides)

    def first_check(self) -> SampleCheck:
        if self._first is None:
            self._first = self.check(PlannedStretch(self.stretch, self.law, self.law.duration))
        return self._first

    def scaled(self, ps: PlannedStretch) -> PlannedStretch | None:
        """The quintic checked and time-scaled within every limit (kept once made); None where
        its first check shows that, scaled by its gamma at least, it is no faster than ``ps``
        (then it is neither scaled nor checked again). Raises PlanningError where the scaling
        fails."""
        if self.alt is None:
            first = self.first_check()
            gamma = first.gamma()
            if gamma > 1.0 + CHECK_SLACK and self.law.duration * gamma >= ps.duration:
                return None
            alt = PlannedStretch(self.stretch, self.law, self.law.duration)
            gamma_scale(alt, self.check, first=first)
            self.alt = alt
        return self.alt

    def beats(self, ps: PlannedStretch) -> bool:
        """Whether the quintic, checked and scaled, is faster than ``ps`` (scaled when it may be)."""
        if self._failed or not self.law.duration < ps.duration:
            return False
        try:
            alt = self.scaled(ps)
        except PlanningError:
            self._failed, self._first = True, None  # (faster_rest checks it again, as it would)
            return False
        return alt is not None and alt.duration < ps.duration


def plan_within_reach(stretch: Stretch, **plan_args) -> PlannedStretch:
    """:func:`plan_stretch` within every limit; a stretch that leaves the legs' reach is planned
    on the Cartesian limits alone (it is infeasible, and still gets a time law for the report)."""
    try:
        return plan_stretch(stretch, joints=True, **plan_args)
    except UnreachableError:
        return plan_stretch(stretch, joints=False, **plan_args)


def optimal_problem(path: Path, kin: Kinematics | None, lim: Limits, *, rests: np.ndarray | None = None,
                    engine: str = "auto", max_grid_intervals: int = MAX_GRID_INTERVALS):
    """The grid problem of a path and its fastest law, refined; ``rests`` (k,) are values of u
    (grid nodes) where the law must stand still (the ends of stretches planned together)."""

    rates = None

    def stop(prob):
        nonlocal rates
        at = None if rests is None else np.searchsorted(prob.u, rests)
        rates = jerk_bounds(prob, path, kin, lim, breaks=at, known=rates)  # (nothing without jerk limits)
        if at is not None:
            prob.xmax[at] = 0.0
        return prob

    u = make_grid(path, max_intervals=max_grid_intervals)
    prob = stop(build_problem(path, u, kin, lim, PLAN_MARGIN, engine=engine))
    x = topp(prob, engine=engine)
    for _ in range(REFINE_ROUNDS):
        finer = refine_problem(prob, x, path, kin, lim, PLAN_MARGIN, engine=engine)
        if finer is None:
            break
        prob = stop(finer)  # (the jerk bounds of the intervals it did not split taken over)
        x = topp(prob, engine=engine)
    return prob, x


def repair_factors(law: GridLaw | FilteredLaw, u: np.ndarray, chk: SampleCheck, engine: str = "auto") -> np.ndarray:
    """Per grid interval (u.size - 1,), the factor on its limits that clears the samples over a
    limit in it (and, less, in its neighbours: a violation near a node may belong to either).
    Through a moving average, a sample depends on the base law over the filter's width before it:
    the factor then applies to every interval the base crosses in that time. ``engine``: the
    compiled kernels (``_check_kernel``: the grid law's u and its interval in one loop, the
    factors filled in another) give the numpy's values bit for bit."""
    t = chk.bad_t
    factor = 1.0 / chk.bad_repair * 0.999
    filtered = isinstance(law, FilteredLaw)
    base = law.base if filtered else law
    ts = np.concatenate([t, np.maximum(t - law.tf, 0.0)]) if filtered else t  # (the base at t and at t - tf)
    if t.size and u.size >= 2 and use_compiled(engine, repair_fill) and use_compiled(engine, grid_law_kernel, ts.size):
        n = ts.size  # the base's u at ts and the interval of u holding it (Path.locate's, on the nodes u)
        w, wd, wdd, at = np.empty(n), np.empty(n), np.empty(n), np.empty(n, np.int64)
        grid_law_kernel(_f(base.t), _f(base.u), _f(base.x), float(base.k), float(base.k**2), _f(ts), _f(u),
                        w, wd, wdd, at)
        hi, lo = (at[:t.size], at[t.size:]) if filtered else (at, at)
        f = np.ones(u.size - 1)
        repair_fill(np.ascontiguousarray(lo), np.maximum(hi, lo), _f(factor), f)
        return f
    if filtered:
        at = np.searchsorted(u, base.sample_u(ts), side="right") - 1
        hi, lo = at[:t.size], at[t.size:]
    else:
        lo = hi = np.searchsorted(u, law.sample(t)[0], side="right") - 1
    lo, hi = np.clip(lo, 0, u.size - 2), np.clip(hi, 0, u.size - 2)
    hi = np.maximum(hi, lo)
    n = hi - lo + 1
    iv = np.repeat(lo, n) + (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n))
    f = np.ones(u.size - 1)
    np.minimum.at(f, iv, np.repeat(factor, n))
    f[1:] = np.minimum(f[1:], f[:-1] ** 0.5)
    f[:-1] = np.minimum(f[:-1], f[1:] ** 0.5)
    return f


def stop_after(rounds: int, partial: int, local_rounds: int = REPAIR_ROUNDS) -> float | None:
    """``stop_after`` of the check after a repair (:func:`~.checks.check_samples`): after
    ``rounds`` complete checks and ``partial`` stopped ones, while local repairs go on."""
    return STOP_AFTER_S if rounds < local_rounds and partial < PARTIAL_ROUNDS else None


def _checked_rest(stretch: Stretch, prob: GridProblem, x: np.ndarray, check, engine: str, lim: Limits) -> PlannedStretch:
    """:func:`faster_rest` of :func:`_checked`: the optimal law's repairs stopped where the
    quintic is faster already (:class:`_Quintic`), the same choice."""
    quintic = _Quintic(stretch, lim, check) if lim.jerk_limited and stretch.kind == StretchKind.REST else None
    ps = _checked(stretch, prob, x, check, engine, lim, quintic)
    return ps if quintic is not None and ps is quintic.alt else faster_rest(ps, lim, check, quintic)


def _checked(stretch: Stretch, prob: GridProblem, x: np.ndarray, check, engine: str, lim: Limits,
             quintic: _Quintic | None = None) -> PlannedStretch:
    """The law x of a stretch, checked at its controller samples (``check``, see
    :func:`plan_stretch`), repaired where a sample exceeds a limit, and time-scaled exactly if
    anything remains. ``quintic``: a rest-to-rest move's quintic (:func:`faster_rest`), returned
    as soon as it is faster than the law repaired so far: a repaired law is not checked where
    the quintic beats it (clean, faster_rest would take the quintic; over a limit, the next
    round would), and the quintic sees the same laws in the same order either way."""
    u = prob.u
    scale = np.ones(u.size - 1)
    law = grid_law(u, x, lim)
    guard_duration(stretch, law.duration)
    ps = PlannedStretch(stretch, law, law.duration)
    chk = check(ps)
    rounds = partial = 0
    passes = Passes()  # (each repair's passes made again where its scale changed only)
    while chk.bad_t.size and rounds < REPAIR_ROUNDS:
        if quintic is not None and quintic.beats(ps):
            return quintic.alt
        scale = scale * repair_factors(law, u, chk)
        rounds, partial = (rounds + 1, partial) if chk.complete else (rounds, partial + 1)
        law = grid_law(u, topp(prob, scale=scale, engine=engine, state=passes), lim, like=law)
        ps = PlannedStretch(stretch, law, law.duration, repairs=rounds + partial)
        if quintic is not None and quintic.beats(ps):
            return quintic.alt  # (before its check: whatever it finds, the quintic is chosen)
        chk = check(ps, previous=chk, stop_after=stop_after(rounds, partial))
    if quintic is not None and chk.bad_t.size and quintic.beats(ps):
        return quintic.alt  # (before the time scaling: it would only slow this law)
    gamma_scale(ps, check, first=chk)
    guard_duration(stretch, ps.duration)
    return ps


def join_paths(stretches: list[Stretch]):
    """The stretches' paths laid end to end along u, and where each starts among its primitives
    (with the total count last)."""
    pieces, first_prim, u = [], [0], 0.0
    for stretch in stretches:
        pieces.append(stretch.path.shifted(u))
        u = pieces[-1].u_end
        first_prim.append(first_prim[-1] + len(stretch.path))
    return Path.concat(*pieces), first_prim


def groupable(stretch: Stretch) -> bool:
    """A stretch that starts and ends at rest, planned with others (see :func:`plan_rests`)."""
    return stretch.kind != StretchKind.DWELL and not stretch.more


def joins_group(group: list[Stretch], stretch: Stretch) -> bool:
    """Whether a groupable stretch joins the group (same tool, within the group's size)."""
    return not group or (group[0].tool_length_m == stretch.tool_length_m and len(group) < GROUP_STRETCHES
                         and sum(len(r.path) for r in group) + len(stretch.path) <= GROUP_PRIMITIVES)


def plan_rests(stretches: list[Stretch], *, lim: Limits, rate_hz: float, t0: float, leg_length_m: float,
               engine: str = "auto", max_grid_intervals: int = MAX_GRID_INTERVALS) -> list[PlannedStretch]:
    """Consecutive rest-to-rest stretches of one tool (a group) planned by the optimal planner
    together: their paths laid end to end, one grid, one set of passes with the speed held at
    zero where one ends and the next begins, so the per-stretch cost of a program of many short
    moves is paid once. Each stretch's law is then exactly the one it gets alone (the rows are the
    same, and a node at rest decouples the passes on either side); each is checked, repaired and
    scaled alone, from its own start time. Raises UnreachableError like :func:`plan_stretch`."""
    kin = Kinematics(leg_length_m, stretches[0].tool_length_m)
    grid_args = dict(engine=engine, max_grid_intervals=max_grid_intervals)
    if len(stretches) == 1:  # alone (a whole run, often): no copies
        prob, x = optimal_problem(stretches[0].path, kin, lim, **grid_args)
        check = partial(check_samples, t0=t0, rate_hz=rate_hz, kin=kin, lim=lim)
        return [_checked_rest(stretches[0], prob, x, check, engine, lim)]
    joined, first_prim = join_paths(stretches)
    bounds = joined.u0[first_prim]
    prob, x = optimal_problem(joined, kin, lim, rests=bounds[1:-1], **grid_args)
    nodes = np.searchsorted(prob.u, bounds)
    out = []
    for k, stretch in enumerate(stretches):
        a, b = int(nodes[k]), int(nodes[k + 1])
        own = replace(stretch, path=joined.take(first_prim[k], first_prim[k + 1]))
        check = partial(check_samples, t0=t0, rate_hz=rate_hz, kin=kin, lim=lim)
        ps = _checked_rest(own, slice_problem(prob, a, b), x[a:b + 1].copy(), check, engine, lim)
        out.append(ps)
        t0 += ps.duration
    return out
