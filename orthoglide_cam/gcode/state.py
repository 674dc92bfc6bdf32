"""The state shared by the exact interpreter and the vectorized run: the modal :class:`State`,
the raw rows both emit (:class:`RowSink`, completed by :func:`~.arcs.finish_rows`), and the
feed conversions.

Units inside: metres, radians, seconds, in the machine frame (machine = program + origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .program import DEG_RAD, INCH_M, MM_M

#: Largest P (number of turns) of an arc; it is stored as int16.
MAX_TURNS = 32767


def feed_m_s(f, scale):
    """F (length units per minute) -> m/s; scale: metres per length unit. Scalars or arrays."""
    return f * scale / 60.0


def feed_rad_s(f):
    """F read as degrees per minute (rotary-only moves) -> rad/s. Scalars or arrays."""
    return f * DEG_RAD / 60.0


@dataclass
class State:
    """Modal state of the interpreter. Positions in the machine frame, SI."""

    pos: np.ndarray  #: (5,) current pose: x, y, z [m], alpha, beta [rad]
    motion: int | None = None  #: active motion code x10 (0, 10, 20, 30) or None (none yet, G80)
    plane: int = 170  #: 170, 180, 190
    distance: int = 900  #: 900 absolute, 910 incremental
    arc_distance: int = 911  #: 901 absolute I/J/K, 911 incremental (default)
    units: int = 210  #: 200 inch, 210 mm
    feed_lin: float = math.nan  #: F as a tip speed [m/s]
    feed_ang: float = math.nan  #: F as an angular speed [rad/s] (rotary-only moves)
    exact: bool = False  #: G61/G61.1 active
    tol: float = math.nan  #: G64 P [m]
    tool_len: float = math.nan  #: length of the loaded tool [m], NaN = machine default
    tool_prepared: int | None = None  #: T word not yet loaded by M06
    ended: bool = False  #: M02/M30 or the closing '%' seen
    percent_line: int | None = None  #: line of an opening '%'
    words_seen: bool = False  #: any block with words processed (a later '%' cannot open)

    @property
    def scale(self) -> float:
        """Metres per program length unit."""
        return INCH_M if self.units == 200 else MM_M


# Raw rows: what the interpreters emit, completed by arcs.finish_rows.
_ROW_FIELDS = {  # name: (dtype, trailing shape)
    "kind": (np.int8, ()), "line": (np.int64, ()), "end": (np.float64, (5,)),
    "f_lin": (np.float64, ()), "f_ang": (np.float64, ()), "exact": (np.bool_, ()),
    "tol": (np.float64, ()), "plane": (np.int8, ()), "turns": (np.int16, ()),
    "dwell": (np.float64, ()), "tool": (np.float64, ()), "ijk": (np.float64, (3,)),
    "r": (np.float64, ()), "arc_abs": (np.bool_, ()),
}
NO_CENTRE = (math.nan, math.nan, math.nan)  #: the ijk of a row without I/J/K words


@dataclass
class RowSink:
    """Collects raw rows: whole arrays from fast runs, single rows from blocks (kept as tuples and
    turned into arrays in one go)."""

    pieces: list[dict] = field(default_factory=list)
    pending: list[tuple] = field(default_factory=list)

    def add(self, kind, line, end, f_lin=math.nan, f_ang=math.nan, exact=False, tol=math.nan,
            plane=17, turns=0, dwell=0.0, tool=math.nan, ijk=NO_CENTRE, r=math.nan, arc_abs=False):
        self.pending.append((kind, line, tuple(end), f_lin, f_ang, exact, tol, plane, turns,
                             dwell, tool, tuple(ijk), r, arc_abs))

    def extend(self, piece: dict) -> None:
        self._flush()
        if len(piece["kind"]):
            self.pieces.append(piece)

    def _flush(self) -> None:
        if self.pending:
            cols = list(zip(*self.pending))
            self.pieces.append({name: np.array(col, dtype=dt)
                                for (name, (dt, _)), col in zip(_ROW_FIELDS.items(), cols)})
            self.pending = []

    def take(self) -> dict:
        """All rows so far as one dict of arrays, and forget them."""
        self._flush()
        if not self.pieces:
            out = {name: np.zeros((0, *shape), dt) for name, (dt, shape) in _ROW_FIELDS.items()}
        elif len(self.pieces) == 1:
            out = self.pieces[0]
        else:
            out = {name: np.concatenate([p[name] for p in self.pieces]) for name in _ROW_FIELDS}
        self.pieces = []
        return out
