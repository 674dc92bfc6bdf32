"""The options of a conversion, as the command line and the Python API give them."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Settings", "DEFAULT_TOLERANCE_M", "PLANNERS"]

#: Path tolerance of corner blends where the program's G64 gives no P [m].
DEFAULT_TOLERANCE_M = 0.05e-3
#: The planners: "optimal" (the fastest law within every limit) and "paper" (the paper's method).
PLANNERS = ("optimal", "paper")


@dataclass(frozen=True)
class Settings:
    """Options of a conversion, SI units in the names.

    planner: one of :data:`PLANNERS`; rate_hz: controller sample rate [Hz], None takes the
    machine's; speed_scale: every speed limit and feed times this (0, 1]; tolerance_m: the corner
    blends' path tolerance where G64 gives no P [m]; approach: plan the moves from the home pose
    to the program's first pose and back.

    >>> Settings(speed_scale=0.5).planner
    'optimal'
    """

    planner: str = "optimal"
    rate_hz: float | None = None
    speed_scale: float = 1.0
    tolerance_m: float = DEFAULT_TOLERANCE_M
    approach: bool = True

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise ValueError(f"unknown planner {self.planner!r}; expected one of {', '.join(PLANNERS)}")
