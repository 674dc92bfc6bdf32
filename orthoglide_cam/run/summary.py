"""What a run found, typed: the summary, its violations, peaks, slowed stretches and corners.

:class:`Summary` is what :func:`orthoglide_cam.convert` and ``check`` return and what
``STEM.summary.json`` holds (:meth:`Summary.to_dict` is that file's layout, key for key:
``docs/formats.md``). :meth:`Violation.text` is the one way a violation is written for people.

>>> v = Violation(line=12, quantity="rho1 speed", value=1.25, limit=1.2, unit="m/s", time_s=0.5)
>>> v.text()
'rho1 speed 1.25 m/s beyond its limit 1.2 m/s (t = 0.5000 s)'
>>> Violation(line=0, quantity="reach", value=0.0, limit=0.0, unit="", time_s=None).text()
'out of reach of the legs (start pose or the move to or from home, programmed pose)'
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from ..limits import RESIDUAL_SHARE
from ..machine import JOINT_NAMES
from .settings import Settings

__all__ = ["APPROACH", "line_name", "plan_warnings", "Binding", "Summary", "Violation", "PeakRatio", "JerkRatio", "SlowedStretch", "Corner",
           "OutputFile", "JERK_RATIO_NAMES"]


#: What line 0 is: no line of the program, but the moves from home to the program and back.
APPROACH = "approach/return"


def line_name(line) -> str:
    """A G-code line for people: "line 12", or "approach/return" for line 0 ("line ?" for what is
    not a line number, as in a summary edited by hand).

    >>> line_name(0), line_name(12), line_name(None)
    ('approach/return', 'line 12', 'line ?')
    """
    try:
        n = int(line)
    except (TypeError, ValueError):
        return "line ?"
    return APPROACH if n == 0 else f"line {n}"


@dataclass(frozen=True)
class Violation:
    """The worst sample over one limit on one G-code line (line 0: the approach or the return).

    ``value`` and ``limit`` in ``unit`` (mm, deg, m/s, rad/s, m/s^2, rad/s^2 or none);
    ``time_s`` None for a programmed pose checked before any planning.
    """

    line: int
    quantity: str
    value: float
    limit: float
    unit: str
    time_s: float | None

    def when(self) -> str:
        """When it happens, for people: the time, or "programmed pose"; line 0 says what it is."""
        when = "programmed pose" if self.time_s is None else f"t = {self.time_s:.4f} s"
        if self.line == 0:  # no line of the program: the start pose, the approach or the return
            when = f"start pose or the move to or from home, {when}"
        return when

    def text(self) -> str:
        """One line for people: what is beyond which limit, and when."""
        unit = f" {self.unit}" if self.unit else ""
        if self.quantity == "reach":
            what = "out of reach of the legs"
        else:
            what = f"{self.quantity} {self.value:.6g}{unit} beyond its limit {self.limit:.6g}{unit}"
        return f"{what} ({self.when()})"


@dataclass(frozen=True)
class PeakRatio:
    """One joint's peak |speed| and |acceleration| as shares of its limits, and their lines."""

    speed: float
    acceleration: float
    speed_line: int
    acceleration_line: int


#: The keys of :attr:`Summary.jerk_ratio`: the five joints, the tip ("cartesian": the norm of its
#: x, y, z rates) and the orientation ("angular": the larger of its alpha and beta rates).
JERK_RATIO_NAMES = (*JOINT_NAMES, "cartesian", "angular")


@dataclass(frozen=True)
class JerkRatio:
    """How smooth the written samples are, for one joint (or the tip, or the orientation), over
    every interval between consecutive samples k, k+1 (dt = 1 / rate; line: sample k+1's).

    ``jerk``: the peak |a[k+1] - a[k]| / dt (a the acceleration column) as a share of the jerk
    limit, and ``jerk_line``. ``residual``: the largest |v[k+1] - v[k] - (a[k] + a[k+1]) dt / 2|
    (v the speed column: the trapezoid of the sampled accelerations against the change of the
    sampled speed) as a share of (the acceleration limit x dt), and ``residual_line``;
    ``residual_over``: the share of the intervals whose residual is above 2 % (0 to 1). The planners
    keep the jerk limits unless ``--no-jerk-limit`` (docs/planning.md "Jerk").
    """

    jerk: float
    jerk_line: int
    residual: float
    residual_line: int
    residual_over: float


@dataclass(frozen=True)
class SlowedStretch:
    """Cutting samples in a row below the programmed feed, and the limit that binds most there."""

    first_line: int
    last_line: int
    start_s: float
    end_s: float
    limit: str
    ratio: float


@dataclass(frozen=True)
class Corner:
    """A corner blend: its line, the middle of the blend [m], whether its size slowed it."""

    line: int
    x_m: float
    y_m: float
    z_m: float
    slowed: bool


@dataclass(frozen=True)
class OutputFile:
    """A file the summary belongs to: its name in the output folder and its SHA-256 (hex)."""

    file: str
    sha256: str


@dataclass(frozen=True)
class Binding:
    """A limit that holds the motion back (``orthoglide_cam.run.binding``): how long it binds,
    that time's share of the whole (the cycle, or the cutting time), and the G-code lines where
    it binds most (0: the approach or the return)."""

    limit: str
    time_s: float
    share: float
    lines: tuple[int, ...]


@dataclass(frozen=True)
class Summary:
    """The summary of a run. Lengths in m, times in s; shares of limits as fractions (1 = the limit).

    ``cycle_time_s`` is None (and ``samples`` 0) when nothing was planned: a programmed pose is
    out of the machine's range. ``feed_adherence`` is the share of the cutting length run at the
    programmed feed (None without cutting moves). ``binding`` says what holds the motion back,
    longest first, as shares of the cycle; ``binding_cutting`` the same over the cutting samples
    only (why the cut is not at the feed). ``machine`` is the machine in the TOML layout
    of ``orthoglide-cam machine``; ``settings`` the settings used, resolved (``rate_hz`` the
    rate run at, the machine's when none was asked); ``origin_m`` the program zero in the
    machine frame the program was read with [m]; ``blocks`` the blocks the reader executed (a
    loop's or a subroutine's each time they run) and ``lines`` the lines of the file it read (0
    for a summary of an earlier version). At most 200 violations and slowed stretches are kept;
    ``violating_samples`` and ``slowed_stretch_count`` count them all. ``outputs`` names the
    files written with this summary (the table, the figures) with their SHA-256, as
    :func:`orthoglide_cam.convert_files` sets it; empty otherwise (a run in memory, the summary
    embedded in an npz or mat table). ``jerk_ratio`` measures the samples' jerk and their
    consistency (:class:`JerkRatio`, keys :data:`JERK_RATIO_NAMES`; empty in a summary of an
    earlier version): measured, never a violation.
    """

    program: str
    planner: str
    feasible: bool
    cycle_time_s: float | None
    samples: int
    rate_hz: float
    speed_scale: float
    tolerance_m: float
    path_length_m: float
    cutting_length_m: float
    blends: int
    slowed_corners: int
    feed_adherence: float | None
    binding: tuple[Binding, ...]
    binding_cutting: tuple[Binding, ...]
    peak_ratio: dict[str, PeakRatio]
    slowed_stretches: tuple[SlowedStretch, ...]
    slowed_stretch_count: int
    stretches: int
    time_scaled_stretches: int
    violations: tuple[Violation, ...]
    violating_samples: int
    warnings: tuple[str, ...]
    corners: tuple[Corner, ...]
    machine: dict[str, Any] = field(repr=False)
    settings: Settings = field(default_factory=Settings)
    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    blocks: int = 0
    lines: int = 0
    jerk_ratio: dict[str, JerkRatio] = field(default_factory=dict)
    outputs: tuple[OutputFile, ...] = ()

    @property
    def peak(self) -> tuple[float | None, str]:
        """The largest peak share of any joint's speed or acceleration limit, and what it is of
        ("rho3 acceleration"); (None, "") when there is none (nothing was planned)."""
        best, of = None, ""
        if not self.samples:
            return best, of
        for joint in JOINT_NAMES:
            rec = self.peak_ratio.get(joint)
            if rec is None:
                continue
            for what in ("speed", "acceleration"):
                if best is None or getattr(rec, what) > best:
                    best, of = float(getattr(rec, what)), f"{joint} {what}"
        return best, of

    def to_dict(self) -> dict[str, Any]:
        """The summary as plain JSON data, in the layout of ``STEM.summary.json``."""
        return asdict(self)


def plan_warnings(jerk_ratio: dict, excess: dict[str, tuple[float, int]]) -> list[str]:
    """What a run's written samples say of its plan: a jerk over its limit or a sampling residual
    over the consistency rule in a jerk-limited run (``jerk_ratio``: name -> :class:`JerkRatio`;
    the planner's guarantees, measured), and the
    Cartesian shares over 1 that `paper-literal` keeps (``excess``: share -> (peak, line))."""
    out = [f"the {name} jerk reaches {r.jerk * 100:.1f} % of its limit ({line_name(r.jerk_line)}): the planner "
           "could not keep it there" for name, r in jerk_ratio.items() if r.jerk > 1.0 + 1e-6]
    out += [f"the {name} sampling residual reaches {r.residual * 100:.1f} % of (its acceleration limit x dt) "
            f"({line_name(r.residual_line)}), over the {RESIDUAL_SHARE * 100:g} % rule: the planner could not keep "
            "it there" for name, r in jerk_ratio.items() if r.residual > RESIDUAL_SHARE * (1.0 + 1e-6)]
    out += [f"the paper's literal method leaves the {share} at {peak * 100:.1f} % of its limit ({line_name(line)}): "
            "its time scaling looks at the joints' limits alone" for share, (peak, line) in sorted(excess.items())]
    return out
