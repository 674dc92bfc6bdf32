"""One pose of the machine examined: its joints, its wrist centre and every range it must keep.

:func:`inspect_pose` backs ``orthoglide-cam ik`` and :func:`inspect_joints` ``fk``: SI in, a
:class:`PoseReport` in the units people type (mm, deg) out.

>>> from orthoglide_cam.machine import default_machine
>>> r = inspect_pose(default_machine(), [0.14, 0.13, 0.06, math.radians(20), 0.0])
>>> [round(v, 4) for v in r.rho_mm], r.within_limits
([898.6075, 858.3614, 884.0849], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .kinematics import UnreachableError
from .limits import Limits
from .machine import JOINT_NAMES, POSITION_MM, Bound, Machine

__all__ = ["PoseReport", "inspect_pose", "inspect_joints", "NO_ASSEMBLY", "PoseValueError"]

DEG = 180.0 / math.pi
#: Slack on every range [m, rad] (round-off).
SLACK = 1e-12
#: What fk says of joint values that do not close the legs.
NO_ASSEMBLY = "no assembly: these joint values do not close the legs"
#: The values ik and fk take (mm, deg): positions within 10 m, angles within a turn (two for a pose,
#: whose angles the ranges then refuse), as the machine file's (docs/cli.md "Bounds").
_TURNS = Bound(-360.0, 360.0)
POSE_BOUNDS = (("X", POSITION_MM, 1e3, "mm"), ("Y", POSITION_MM, 1e3, "mm"), ("Z", POSITION_MM, 1e3, "mm"),
               ("A", _TURNS, DEG, "deg"), ("B", _TURNS, DEG, "deg"))
JOINT_BOUNDS = (("THETA1", _TURNS, DEG, "deg"), ("THETA2", _TURNS, DEG, "deg"),
                *((f"RHO{i}", POSITION_MM, 1e3, "mm") for i in (1, 2, 3)))


class PoseValueError(InputError):
    """A value given to ik or fk that is not a finite number in its range (one line naming it)."""

    def __str__(self) -> str:
        return self.message


def _checked(values, bounds) -> np.ndarray:
    """(5,) SI values, each within its bound (in mm or deg), or PoseValueError naming it."""
    v = np.asarray(values, float).reshape(-1)
    if v.shape != (5,):
        raise ValueError("expected 5 values")
    for x, (name, bound, scale, unit) in zip(v.tolist(), bounds):
        if not bound.contains(x * scale):
            raise PoseValueError(f"{name} = {x * scale:g} {unit}: must be a finite number in {bound.text} {unit}")
    return v


@dataclass(frozen=True)
class PoseReport:
    """A pose and its joints in mm and deg; ``problems`` lists every range it breaks."""

    tip_mm: list[float]
    alpha_deg: float
    beta_deg: float
    wrist_centre_mm: list[float]
    reachable: bool
    theta_deg: list[float] | None = None
    rho_mm: list[float] | None = None
    leg_margin: float | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def within_limits(self) -> bool:
        return not self.problems

    def to_dict(self) -> dict:
        """JSON data for ``--json`` (the joints only where the legs reach the pose)."""
        out = dict(tip_mm=self.tip_mm, alpha_deg=self.alpha_deg, beta_deg=self.beta_deg,
                   wrist_centre_mm=self.wrist_centre_mm, reachable=self.reachable)
        if self.reachable:
            out.update(theta_deg=self.theta_deg, rho_mm=self.rho_mm, leg_margin=self.leg_margin)
        out.update(problems=self.problems, within_limits=self.within_limits)
        return out


def _outside(name: str, v: float, lo: float, hi: float, scale: float, unit: str, digits: int) -> str | None:
    if lo - SLACK <= v <= hi + SLACK:
        return None
    return f"{name} = {v * scale:.4f} {unit} outside [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}] {unit}"


def inspect_pose(m: Machine, pose) -> PoseReport:
    """Joints, wrist centre and every range check of one pose (x, y, z [m], alpha, beta [rad]).

    Raises :class:`PoseValueError` for a value that is not finite or beyond ``POSE_BOUNDS``."""
    return _report(m, _checked(pose, POSE_BOUNDS), None)


def _report(m: Machine, pose: np.ndarray, given_q: np.ndarray | None) -> PoseReport:
    """The report of a pose; with ``given_q`` (fk), the joints shown and checked are those given,
    and joints that are not the machine's working mode for the pose are a problem too."""
    lim = Limits.from_machine(m)
    sol = m.kinematics().solve_inverse(pose[None, :])
    c = sol.wrist_centre[0]
    problems = [_outside(f"wrist centre {ax}", c[i], lim.wrist_centre_min_m[i], lim.wrist_centre_max_m[i], 1e3, "mm", 2)
                for i, ax in enumerate("xyz")]
    problems += [_outside(name, v, *rng, DEG, "deg", 2)
                 for name, v, rng in (("alpha", pose[3], lim.alpha_range_rad), ("beta", pose[4], lim.beta_range_rad))]
    joints = {}
    if sol.reachable[0] or given_q is not None:
        q = sol.q[0] if given_q is None else given_q
        joints = dict(theta_deg=[float(q[0] * DEG), float(q[1] * DEG)], rho_mm=[float(v * 1e3) for v in q[2:]],
                      leg_margin=float(sol.leg_margin[0]))
        problems += [_outside(name, q[j], lim.joint_min[j], lim.joint_max[j], *((DEG, "deg") if j < 2 else (1e3, "mm")), 4)
                     for j, name in enumerate(JOINT_NAMES)]
        if given_q is not None and sol.reachable[0] and not np.allclose(sol.q[0], given_q, rtol=0.0, atol=1e-9):
            mode = sol.q[0]
            problems.append("not the machine's working mode: it holds this pose with theta = "
                            f"({mode[0] * DEG:.4f}, {mode[1] * DEG:.4f}) deg, rho = "
                            f"({', '.join(f'{v * 1e3:.4f}' for v in mode[2:])}) mm")
        if sol.leg_margin[0] < m.singularity_margin_min:
            problems.append(f"leg margin {sol.leg_margin[0]:.3f} below {m.singularity_margin_min}")
    if not sol.reachable[0]:
        problems.insert(0, "out of reach of the legs (no inverse solution)")
    return PoseReport(tip_mm=[float(v * 1e3) for v in pose[:3]], alpha_deg=float(pose[3] * DEG),
                      beta_deg=float(pose[4] * DEG), wrist_centre_mm=[float(v * 1e3) for v in c],
                      reachable=bool(sol.reachable[0]), problems=[p for p in problems if p], **joints)


def inspect_joints(m: Machine, q) -> PoseReport | None:
    """The pose of joint values (theta1, theta2 [rad], rho1..rho3 [m]), examined as
    :func:`inspect_pose` with the given joints checked against their ranges (and against the
    machine's working mode); None when they do not close the legs (:data:`NO_ASSEMBLY`).

    >>> from orthoglide_cam.machine import default_machine
    >>> r = inspect_joints(default_machine(), [0.0, 0.0, -0.8, -0.8, -0.8])
    >>> r.within_limits, r.problems[0]
    (False, 'rho1 = -800.0000 mm outside [316.9873, 959.4698] mm')
    """
    q = _checked(q, JOINT_BOUNDS)
    try:
        with np.errstate(all="ignore"):  # a slider at 0 divides by zero: no assembly either
            pose = m.kinematics().forward(q[None, :])[0]
    except UnreachableError:
        return None
    return _report(m, pose, q) if np.all(np.isfinite(pose)) else None
