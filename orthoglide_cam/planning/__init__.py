"""Time laws along the path: the paper's planner and the time-optimal one.

Both planners work on the same geometry (``path``) and produce, for every stretch, a time law
``u(t)`` with its rates ``udot`` and ``uddot`` (:mod:`.laws`). The tip pose then follows as
``X(u)``, its velocity ``X' udot`` and its acceleration ``X' uddot + X'' udot^2``; the joints
follow the same way, ``qdot = q' udot`` and ``qddot = q' uddot + q'' udot^2`` (``q'``, ``q''``
from the inverse models).

``paper`` (after Caro et al. 2015, :mod:`.paper`)
    Rest-to-rest moves follow the quintic ``r(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` with the
    corrected duration of the notes. Blended runs hold the programmed feed, with look-ahead over
    the whole run: the fastest speed profile under the feed, the Cartesian acceleration (tangential
    and normal together) and the angular limits. Then the paper's time scaling: where a joint's
    speed or acceleration limit is exceeded, the whole stretch is slowed by
    ``max(gamma_V, sqrt(gamma_A))``, which is exact on a fixed path.

``optimal`` (the default)
    The fastest time law under all of those limits *and* every joint's speed and acceleration,
    by reachability analysis (TOPP-RA style, :mod:`.topp`) on a grid of the path (:mod:`.grid`):
    a backward pass computes the largest controllable ``udot^2`` at each grid point, a forward
    pass takes the largest admissible ``uddot``. Each grid interval has a constant ``uddot``, and
    its constraints are imposed at its start, middle and end. The law is then sampled at the
    controller's instants and checked there (:mod:`.checks`); any sample over a limit tightens
    the grid intervals around it and the run is planned again, and a last exact time scaling
    guarantees every limit at every written sample (:mod:`.planner`). Long runs are planned
    window by window (:mod:`.windows`).

The kernels (the row compaction and the passes) run compiled where numba is installed
(``engine="auto"``, the default everywhere), or as their numpy references (``engine="numpy"``).
See ``docs/planning.md``.
"""

from ..limits import Limits
from .checks import SampleCheck, check_samples, sample_ratios
from .laws import (MAX_STRETCH_S, GridLaw, PlannedStretch, PlanningError, QuinticLaw, sample_index,
                   sample_stretch)
from .paper import quintic_duration
from .planner import (GROUP_PRIMITIVES, GROUP_STRETCHES, groupable, join_paths, joins_group, plan_rests,
                      plan_stretch, plan_within_reach)
from .topp import topp
from .windows import RunPlanner, WholeRunPlanner

__all__ = ["Limits", "QuinticLaw", "GridLaw", "PlannedStretch", "PlanningError", "RunPlanner", "WholeRunPlanner",
           "plan_stretch", "plan_rests", "plan_within_reach", "groupable", "joins_group", "join_paths",
           "sample_stretch", "sample_index", "check_samples", "sample_ratios", "SampleCheck", "quintic_duration",
           "topp", "GROUP_STRETCHES", "GROUP_PRIMITIVES", "MAX_STRETCH_S"]
