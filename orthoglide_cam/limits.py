"""What the machine may be asked, in one place: the limits and the names of their shares.

:class:`Limits` is made from a :class:`~orthoglide_cam.machine.Machine`, a speed scale and a jerk
scale; the
planner plans within it, the per-sample checks check against it and the figures draw it.
:class:`Ratio` names each share of a limit (|value| / limit) the same way everywhere: in the
planner's sample checks, in the summary's slowed stretches and in the figures.

>>> from orthoglide_cam.machine import default_machine
>>> lim = Limits.from_machine(default_machine(), speed_scale=0.5)
>>> lim.tip_speed == default_machine().speed_max_m_s * 0.5, lim.joint_name_speed("rho1") == float(lim.joint_speed[2])
(True, True)
>>> Limits.from_machine(default_machine(), jerk_scale=0.5).joint_name_jerk("rho1")  # 650 m/s^3 x 0.5
325.0
>>> joint_ratio("theta2", "speed"), Ratio.TIP_ACCEL.value
('theta2 speed', 'cartesian acceleration')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .machine import JOINT_NAMES, Machine

__all__ = ["Limits", "Ratio", "joint_ratio", "JOINT_RATIOS", "JOINT_NAMES", "SPEED_RATIOS", "ACCEL_RATIOS", "JERK_RATIOS",
           "RESIDUAL_SHARE"]


class Ratio(str, Enum):
    """Shares of a limit that are not one joint's (one joint's: :func:`joint_ratio`)."""

    FEED = "feed"  #: tip speed / min(programmed feed x speed scale, tip speed limit)
    TIP_SPEED = "cartesian speed"  #: tip speed / the tip speed limit
    TIP_ACCEL = "cartesian acceleration"  #: |tip acceleration| / its limit
    ANGULAR_FEED = "angular feed"  #: |orientation rate| / programmed angular feed (rotary-only moves)
    ANGULAR_SPEED = "angular speed"  #: largest |alpha dot|, |beta dot| / the angular speed limit
    ANGULAR_ACCEL = "angular acceleration"  #: largest |alpha ddot|, |beta ddot| / its limit
    JOINT_SPEED = "joint speed"  #: the largest of every joint's speed share
    JOINT_ACCEL = "joint acceleration"  #: the largest of every joint's acceleration share
    TIP_JERK = "cartesian jerk"  #: |change of the tip acceleration between samples| / dt / its jerk limit
    ANGULAR_JERK = "angular jerk"  #: largest |change of alpha ddot, beta ddot| / dt / the angular jerk limit
    JOINT_JERK = "joint jerk"  #: the largest of every joint's |change of q ddot| / dt / its jerk limit
    #: the largest, over the tip, the angles and every joint, of |change of the rate between samples
    #: - the trapezoid of the accelerations| / (acceleration limit x dt), over RESIDUAL_SHARE
    CONSISTENCY = "sampling consistency"

    def __str__(self) -> str:
        return self.value


def joint_ratio(joint: str, what: str) -> str:
    """The name of one joint's share: ``joint_ratio("rho1", "acceleration") == "rho1 acceleration"``."""
    if joint not in JOINT_NAMES or what not in ("speed", "acceleration"):
        raise ValueError(f"no such joint share: {joint} {what}")
    return f"{joint} {what}"


#: Every joint's speed share, then every joint's acceleration share, in joint order.
JOINT_RATIOS: tuple[str, ...] = tuple(joint_ratio(j, w) for w in ("speed", "acceleration") for j in JOINT_NAMES)
#: Speed shares and acceleration shares (the paper's time scaling takes sqrt of the latter).
SPEED_RATIOS = (Ratio.FEED, Ratio.ANGULAR_FEED, Ratio.ANGULAR_SPEED, Ratio.JOINT_SPEED)
ACCEL_RATIOS = (Ratio.TIP_ACCEL, Ratio.ANGULAR_ACCEL, Ratio.JOINT_ACCEL)
#: Jerk shares (the time scaling takes their cube root), measured between consecutive samples.
JERK_RATIOS = (Ratio.TIP_JERK, Ratio.ANGULAR_JERK, Ratio.JOINT_JERK)
#: The sampling consistency a jerk-limited table keeps at every interval: the trapezoid of its
#: accelerations reproduces the change of its rates within this share of (the acceleration limit x
#: dt) (issue 16; :data:`Ratio.CONSISTENCY` is the residual over it).
RESIDUAL_SHARE = 0.02


@dataclass(frozen=True)
class Limits:
    """The limits of a run, speeds already multiplied by the speed scale and jerks by the jerk
    scale (accelerations by neither).

    Rates: joint arrays (5,) in joint order [rad/s x2, m/s x3], [rad/s^2 x2, m/s^2 x3] and
    [rad/s^3 x2, m/s^3 x3]; tip [m/s, m/s^2, m/s^3]; orientation, per angle [rad/s, rad/s^2,
    rad/s^3]. Positions: joint bounds (5,) [rad x2, m x3], the wrist centre's box [m], the
    orientation ranges [rad], the legs' singularity margin. The planners keep the jerk limits
    (between consecutive samples) when ``jerk_limited``; the summary's ``jerk_ratio`` measures
    the law against them either way. Made without them they are infinite.
    """

    joint_speed: np.ndarray
    joint_accel: np.ndarray
    tip_speed: float
    tip_accel: float
    ang_speed: float
    ang_accel: float
    joint_min: np.ndarray
    joint_max: np.ndarray
    wrist_centre_min_m: np.ndarray
    wrist_centre_max_m: np.ndarray
    alpha_range_rad: tuple[float, float]
    beta_range_rad: tuple[float, float]
    singularity_margin_min: float
    speed_scale: float = 1.0
    joint_jerk: np.ndarray = field(default_factory=lambda: np.full(5, np.inf))
    tip_jerk: float = math.inf
    ang_jerk: float = math.inf
    jerk_scale: float = 1.0
    jerk_limited: bool = False  #: the planners keep the jerk limits (``--no-jerk-limit``: False)

    @classmethod
    def from_machine(cls, m: Machine, speed_scale: float = 1.0, jerk_scale: float = 1.0,
                     jerk_limited: bool = True) -> "Limits":
        k, kj = float(speed_scale), float(jerk_scale)
        return cls(
            joint_speed=m.joint_speed_max * k,
            joint_accel=m.joint_accel_max.copy(),
            tip_speed=m.speed_max_m_s * k,
            tip_accel=m.accel_max_m_s2,
            ang_speed=m.angular_speed_max_rad_s * k,
            ang_accel=m.angular_accel_max_rad_s2,
            joint_min=m.joint_min,
            joint_max=m.joint_max,
            wrist_centre_min_m=np.array(m.wrist_centre_min_m),
            wrist_centre_max_m=np.array(m.wrist_centre_max_m),
            alpha_range_rad=tuple(m.alpha_range_rad),
            beta_range_rad=tuple(m.beta_range_rad),
            singularity_margin_min=m.singularity_margin_min,
            speed_scale=k,
            joint_jerk=m.joint_jerk_max * kj,
            tip_jerk=m.jerk_max_m_s3 * kj,
            ang_jerk=m.angular_jerk_max_rad_s3 * kj,
            jerk_scale=kj,
            jerk_limited=bool(jerk_limited),
        )

    @property
    def filter_time_s(self) -> float:
        """The width [s] of the moving average that makes a bang-bang law jerk-limited: the
        longest time any limited rate takes to reach its acceleration limit at its jerk limit
        (20 ms on the default machine). Zero without jerk limits."""
        if not self.jerk_limited:
            return 0.0
        ratios = np.r_[self.joint_accel / self.joint_jerk, self.tip_accel / self.tip_jerk, self.ang_accel / self.ang_jerk]
        return float(np.max(np.where(np.isfinite(ratios), ratios, 0.0)))

    def joint_name_speed(self, joint: str) -> float:
        """One joint's speed limit [rad/s or m/s]."""
        return float(self.joint_speed[JOINT_NAMES.index(joint)])

    def joint_name_accel(self, joint: str) -> float:
        """One joint's acceleration limit [rad/s^2 or m/s^2]."""
        return float(self.joint_accel[JOINT_NAMES.index(joint)])

    def joint_name_jerk(self, joint: str) -> float:
        """One joint's jerk limit [rad/s^3 or m/s^3]."""
        return float(self.joint_jerk[JOINT_NAMES.index(joint)])

    def joint_name_range(self, joint: str) -> tuple[float, float]:
        """One joint's range [rad or m]."""
        j = JOINT_NAMES.index(joint)
        return float(self.joint_min[j]), float(self.joint_max[j])


#: Degrees per radian, for messages and figures.
DEG_PER_RAD = 180.0 / math.pi
