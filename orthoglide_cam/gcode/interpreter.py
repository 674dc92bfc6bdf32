"""G-code interpretation: modal state, the exact block interpreter, the vectorized run, arcs.

Three pieces share one :class:`State`:

* :meth:`Interpreter.block` interprets one block (a list of :class:`~.gcode_lex.Word`) exactly,
  with every check and every error message of the reader. It is the reference.
* :meth:`Interpreter.fast_run` interprets a run of lines of the fast lexer's line table at once
  with numpy (forward-fill of modal values, cumulative sums for incremental moves). It only
  handles what :data:`~.gcode_lex.FAST_LETTERS` and :data:`~.gcode_lex.FAST_G` can express, and it
  stops at the first line where any check of :meth:`Interpreter.block` could fail, handing that
  line to :meth:`Interpreter.block` -- so error messages come from one place.
* :func:`finish_rows` completes the rows of a chunk, whichever way they were made: start poses,
  the feed column (tip speed, or angular speed for rotary-only moves), arc centres from I/J/K or
  R, and the arc checks (radius agreement, R-form full circles).

Units inside: metres, radians, seconds, in the machine frame (machine = program + origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import GCodeError
from .gcode_lex import C_B, C_F, C_GARC, C_GDIST, C_GMOT, C_GPLANE, C_GUNITS, C_I, C_K, C_P, C_R, C_X, Word

# Move kinds (the values of gcode.MoveKind; G00..G03 map to 0..3 so that code10 // 10 is the kind)
RAPID, LINE, ARC_CW, ARC_CCW, DWELL = 0, 1, 2, 3, 4

MM_M = 1e-3  #: one millimetre in metres
INCH_M = 25.4e-3  #: one inch in metres
DEG_RAD = math.pi / 180.0  #: one degree in radians

#: Arc radius check (same shape as LinuxCNC's, 10x tighter at the top): an arc is refused when its
#: start and end radii differ by more than ARC_TOL_MIN_M *and* (by more than ARC_TOL_REL of the
#: start radius *or* by more than ARC_TOL_MAX_M). Rounded CAM output (3 decimals in mm, 4 in
#: inch) stays below ARC_TOL_MIN_M; a wrong centre does not.
ARC_TOL_MIN_M = 0.005e-3
ARC_TOL_REL = 1e-3
ARC_TOL_MAX_M = 0.05e-3
#: Arcs whose start radius is below this are refused (centre on the start point).
ARC_RADIUS_MIN_M = 1e-9
#: R-form arcs whose chord is below this are full circles, which R cannot describe.
ARC_CHORD_MIN_M = 1e-9
#: Largest P (number of turns) of an arc; it is stored as int16.
MAX_TURNS = 32767

# G codes are handled as round(10 * value): G91.1 -> 911.
_G_GROUP: dict[int, str] = {
    0: "motion", 10: "motion", 20: "motion", 30: "motion", 800: "motion",
    40: "dwell",
    170: "plane", 180: "plane", 190: "plane",
    200: "units", 210: "units",
    400: "cutter", 430: "length", 490: "length",
    540: "coords",
    610: "path", 611: "path", 640: "path",
    900: "distance", 910: "distance", 901: "arc_distance", 911: "arc_distance",
    940: "feed_mode",
    960: "spindle_mode", 970: "spindle_mode",
    980: "retract", 990: "retract",
}
_G_REFUSED: dict[int, str] = {
    50: "G05 cubic splines are not supported",
    51: "G05.1 quadratic splines are not supported",
    52: "G05.2 NURBS are not supported",
    53: "G05.3 NURBS are not supported",
    70: "lathe diameter mode G07 is not supported",
    80: "lathe radius mode G08 is not supported",
    100: "G10 (setting offsets and tool data) is not supported",
    280: "G28 (return to a stored position) is not supported",
    281: "G28.1 is not supported",
    300: "G30 (return to a stored position) is not supported",
    301: "G30.1 is not supported",
    330: "spindle-synchronized motion G33 is not supported",
    331: "rigid tapping G33.1 is not supported",
    410: "cutter radius compensation (G41) is not supported: post the tool-tip path",
    411: "cutter radius compensation (G41.1) is not supported: post the tool-tip path",
    420: "cutter radius compensation (G42) is not supported: post the tool-tip path",
    421: "cutter radius compensation (G42.1) is not supported: post the tool-tip path",
    431: "dynamic tool length offset G43.1 is not supported",
    432: "G43.2 (additional tool length offset) is not supported",
    520: "G52 local offsets are not supported: place the program with the origin",
    530: "G53 (move in machine coordinates) is not supported",
    730: "canned cycle G73 is not supported",
    760: "threading cycle G76 is not supported",
    920: "G92 coordinate offsets are not supported: place the program with the origin",
    921: "G92.1 (G92 offsets) is not supported",
    922: "G92.2 (G92 offsets) is not supported",
    923: "G92.3 (G92 offsets) is not supported",
    930: "inverse-time feed (G93) is not supported: program F in units per minute (G94)",
    950: "feed per revolution (G95) is not supported: program F in units per minute (G94)",
}
for _c in range(810, 900, 10):
    _G_REFUSED[_c] = f"canned cycle G{_c // 10} is not supported"
for _c in (550, 560, 570, 580, 590, 591, 592, 593):
    _G_REFUSED[_c] = (f"work offset G{_c / 10:g} is not supported: only G54, which is the program "
                      "placement given by the origin")
for _c in (381, 382, 383, 384, 385):
    _G_REFUSED[_c] = f"probing G{_c / 10:g} is not supported"

# M codes: group name; M07 and M08 may share a block (both coolants on).
_M_GROUP: dict[int, str] = {0: "stop", 1: "stop", 2: "stop", 30: "stop",
                            3: "spindle", 4: "spindle", 5: "spindle", 6: "tool",
                            7: "coolant", 8: "coolant2", 9: "coolant"}
_NO_AXIS = "CUVWE"
_LETTER_USE = {
    "D": "D words (cutter compensation, tool diameter) are not supported",
    "L": "L words (G10, canned cycle repeats) are not supported",
}
_PARAM_LETTERS = set("NFSTHPQRIJKXYZAB")


def feed_m_s(f, scale):
    """F (length units per minute) -> m/s; scale: metres per length unit. Scalars or arrays."""
    return f * scale / 60.0


def feed_rad_s(f):
    """F read as degrees per minute (rotary-only moves) -> rad/s. Scalars or arrays."""
    return f * DEG_RAD / 60.0


def gcode10(value: float) -> int | None:
    """round(10 * value) when value is a G/M number with at most one decimal, else None."""
    if not 0.0 <= value < 10000.0:  # also NaN and infinity, which round() cannot take
        return None
    c = round(value * 10.0)
    if abs(value * 10.0 - c) < 1e-6 and c < 100000:
        return int(c)
    return None


def g_name(code10: int) -> str:
    """'G01', 'G90.1', ... for a G code x10."""
    return f"G{code10 // 10:02d}" + (f".{code10 % 10}" if code10 % 10 else "")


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


# Raw rows: what the interpreters emit, completed by finish_rows.
_ROW_FIELDS = {  # name: (dtype, trailing shape)
    "kind": (np.int8, ()), "line": (np.int64, ()), "end": (np.float64, (5,)),
    "f_lin": (np.float64, ()), "f_ang": (np.float64, ()), "exact": (np.bool_, ()),
    "tol": (np.float64, ()), "plane": (np.int8, ()), "turns": (np.int16, ()),
    "dwell": (np.float64, ()), "tool": (np.float64, ()), "ijk": (np.float64, (3,)),
    "r": (np.float64, ()), "arc_abs": (np.bool_, ()),
}
_NAN3 = (math.nan, math.nan, math.nan)


@dataclass
class RowSink:
    """Collects raw rows: whole arrays from fast runs, single rows from blocks (kept as tuples and
    turned into arrays in one go)."""

    pieces: list[dict] = field(default_factory=list)
    pending: list[tuple] = field(default_factory=list)

    def add(self, kind, line, end, f_lin=math.nan, f_ang=math.nan, exact=False, tol=math.nan,
            plane=17, turns=0, dwell=0.0, tool=math.nan, ijk=_NAN3, r=math.nan, arc_abs=False):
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


class Interpreter:
    """Interprets blocks (exactly) and runs of table lines (vectorized) into raw rows.

    file: name for messages; start_pose: (5,) machine frame, SI; origin_m: (3,) program zero in the
    machine frame [m]; tool_table_m: tool number -> tool length [m] (empty: no table).
    """

    def __init__(self, file: str, start_pose, origin_m, tool_table_m) -> None:
        self.file = file
        self.st = State(pos=np.array(start_pose, dtype=np.float64))
        self.origin = np.array(origin_m, dtype=np.float64)
        self.tools = dict(tool_table_m or {})
        self.rows = RowSink()

    # -- the exact interpreter ----------------------------------------------------------------

    def _err(self, msg: str, line: int, word: Word | None = None) -> GCodeError:
        return GCodeError(msg, file=self.file, line=line, column=word.column if word else 1)

    def percent(self, line: int) -> None:
        """A '%' line: opens the program if it comes first, else ends it."""
        st = self.st
        if st.percent_line is None and not st.words_seen:
            st.percent_line = line
        elif st.percent_line is not None:
            st.ended = True
        else:
            raise self._err("'%' ends a program only when the program also starts with '%'", line)

    def block(self, words: list[Word], line: int) -> None:
        """Interpret one block; append its rows (a dwell and/or one move and/or a pause).

        Execution order within a block follows LinuxCNC: units, feed, spindle, tool, dwell,
        plane, compensation, path mode, distance modes, motion, then M00/M01/M02/M30.
        Everything is checked before any row is added, so a failing block adds nothing.
        """
        if not words:
            return
        st = self.st
        st.words_seen = True
        err = self._err
        params: dict[str, Word] = {}
        groups: dict[str, tuple[int, Word]] = {}
        mgroups: dict[str, tuple[int, Word]] = {}
        for k, w in enumerate(words):
            L = w.letter
            if L == "G":
                code = gcode10(w.value)
                if code is None or code in _G_REFUSED or code not in _G_GROUP:
                    msg = _G_REFUSED.get(code) if code is not None else None
                    raise err(msg or f"unknown or unsupported G code '{w.text}'", line, w)
                grp = _G_GROUP[code]
                if grp in groups:
                    first = groups[grp][1]
                    if groups[grp][0] == code:
                        raise err(f"'{w.text}' appears twice in one block", line, w)
                    if grp == "motion":
                        raise err(f"two motion codes in one block: '{first.text}' and '{w.text}'", line, w)
                    raise err(f"'{first.text}' and '{w.text}' are in the same modal group", line, w)
                groups[grp] = (code, w)
            elif L == "M":
                code = gcode10(w.value)
                if code is None or code % 10 or code // 10 not in _M_GROUP:
                    raise err(f"unsupported M code '{w.text}' (supported: M00 M01 M02 M03 M04 M05 "
                              "M06 M07 M08 M09 M30)", line, w)
                mc = code // 10
                grp = _M_GROUP[mc]
                if grp in mgroups:
                    raise err(f"'{mgroups[grp][1].text}' and '{w.text}' conflict in one block", line, w)
                mgroups[grp] = (mc, w)
            elif L in _NO_AXIS:
                raise err(f"'{w.text}': this machine has no {L} axis (its axes are X Y Z A B)", line, w)
            elif L not in _PARAM_LETTERS:
                raise err(_LETTER_USE.get(L, f"'{L}' words are not supported"), line, w)
            else:
                if L in params:
                    raise err(f"'{L}' appears twice in one block", line, w)
                if L == "N" and k:
                    raise err("N (line number) must be the first word of the block", line, w)
                params[L] = w

        def g(grp):
            return groups.get(grp, (None, None))

        # units first: F, P (G64), I/J/K/R and axis words of this block are read in its units
        if "units" in groups:
            st.units = groups["units"][0]
        scale = st.scale
        if "coolant" in mgroups and "coolant2" in mgroups and mgroups["coolant"][0] == 9:
            raise err("'M09' and 'M08' conflict in one block", line, mgroups["coolant"][1])

        # which words use P, Q, R, H, I/J/K
        mot_code, mot_word = g("motion")
        if mot_code == 800:
            new_motion = None
        elif mot_code is not None:
            new_motion = mot_code
        else:
            new_motion = st.motion
        axis = [params[L] for L in "XYZAB" if L in params]
        centre = [params[L] for L in "IJK" if L in params]
        rword = params.get("R")
        dwell = "dwell" in groups
        path_code, path_word = g("path")
        if mot_code == 800 and axis:
            raise err("axis words with G80 (motion cancelled)", line, axis[0])
        if dwell and axis:
            raise err("G04 (dwell) cannot share a block with axis words", line, axis[0])
        arcish = bool(centre) or rword is not None
        is_arc_mode = new_motion in (20, 30)
        moves = bool(axis) or (is_arc_mode and arcish)
        if (axis or arcish) and new_motion is None and not dwell:
            first = (axis + centre + ([rword] if rword else []))[0]
            raise err(f"'{first.text}' but no motion mode is active (program G00, G01, G02 or G03)",
                      line, first)
        if arcish and not is_arc_mode:
            w = (centre + [rword])[0] if centre else rword
            raise err(f"'{w.letter}' is an arc word, but the motion mode is {g_name(new_motion)}"
                      if new_motion is not None else f"'{w.letter}' is an arc word, but no arc is programmed",
                      line, w)
        p_users = [u for u, on in (("G04", dwell), ("G64", path_code == 640),
                                   ("the arc", is_arc_mode and moves)) if on]
        pword = params.get("P")
        if pword is not None:
            if not p_users:
                raise err("'P' is not used by this block (P is for G04, G64 and arc turns)", line, pword)
            if len(p_users) > 1:
                raise err(f"'P' is ambiguous here: both {p_users[0]} and {p_users[1]} use it", line, pword)
        if "Q" in params and path_code != 640:
            raise err("'Q' is only used by G64", line, params["Q"])
        if "H" in params and g("length")[0] != 430:
            raise err("'H' is only used by G43", line, params["H"])

        # feed, spindle, tool
        if "F" in params:
            f = params["F"].value
            if f < 0:
                raise err("negative feed rate", line, params["F"])
            st.feed_lin = feed_m_s(f, scale)
            st.feed_ang = feed_rad_s(f)
        if "S" in params and params["S"].value < 0:
            raise err("negative spindle speed", line, params["S"])
        if "T" in params:
            st.tool_prepared = self._tool_number(params["T"], line)
        if "tool" in mgroups:
            if st.tool_prepared is None:
                raise err("M06 with no tool selected (program T.. first)", line, mgroups["tool"][1])
            st.tool_len = self._tool_length(st.tool_prepared, line, mgroups["tool"][1])
        if dwell:
            if pword is None:
                raise err("G04 needs P (seconds)", line, groups["dwell"][1])
            if pword.value < 0:
                raise err("negative dwell time", line, pword)
        # tool length: the programmed point is always the tool tip here; G43 H.. picks a length
        if g("length")[0] == 430 and "H" in params:
            st.tool_len = self._tool_length(self._tool_number(params["H"], line), line, params["H"])

        # path control
        tol = st.tol
        if path_code is not None:
            if path_code == 640:
                tol = math.nan
                if pword is not None:
                    if pword.value < 0:
                        raise err("negative path tolerance", line, pword)
                    tol = pword.value * scale if pword.value > 0 else math.nan
                if "Q" in params and params["Q"].value < 0:
                    raise err("negative naive-CAM tolerance", line, params["Q"])

        # the move
        plane = g("plane")[0] or st.plane
        arc_distance = g("arc_distance")[0] or st.arc_distance
        incremental = (g("distance")[0] or st.distance) == 910
        ijk, r, turns = _NAN3, math.nan, 0
        if moves:
            first = (axis + centre + ([rword] if rword else []))[0]
            head = mot_word or first
            if new_motion != 0 and not st.feed_lin > 0:
                raise err(f"{g_name(new_motion)} move with no feed rate (program F first)"
                          if not st.feed_lin == 0 else f"{g_name(new_motion)} move with feed rate F0",
                          line, head)
            if is_arc_mode:
                ijk, r, turns = self._arc_words(new_motion, centre, rword, pword, plane, arc_distance, scale,
                                                line, head)
        # all checks passed: commit the modal state, then emit rows
        if "plane" in groups:
            st.plane = plane
        if "distance" in groups:
            st.distance = groups["distance"][0]
        if "arc_distance" in groups:
            st.arc_distance = arc_distance
        if path_code is not None:
            st.exact = path_code != 640
            st.tol = tol if path_code == 640 else math.nan
        st.motion = new_motion
        if dwell:
            self.rows.add(DWELL, line, st.pos, exact=st.exact, tol=st.tol, plane=st.plane // 10,
                          dwell=pword.value, tool=st.tool_len)
        if moves:
            end = st.pos.copy()
            for w in axis:
                k = "XYZAB".index(w.letter)
                unit = scale if k < 3 else DEG_RAD
                if incremental:
                    end[k] = end[k] + w.value * unit
                else:
                    end[k] = w.value * unit + (self.origin[k] if k < 3 else 0.0)
            kind = new_motion // 10
            self.rows.add(kind, line, end,
                          f_lin=st.feed_lin if kind else math.nan,
                          f_ang=st.feed_ang if kind else math.nan,
                          exact=st.exact, tol=st.tol, plane=st.plane // 10, turns=turns,
                          tool=st.tool_len, ijk=ijk, r=r, arc_abs=arc_distance == 901)
            st.pos = end
        stop = mgroups.get("stop", (None,))[0]
        if stop in (0, 1):
            self.rows.add(DWELL, line, st.pos, exact=st.exact, tol=st.tol, plane=st.plane // 10,
                          dwell=0.0, tool=st.tool_len)
        elif stop in (2, 30):
            st.ended = True

    def _arc_words(self, motion, centre, rword, pword, plane, arc_distance, scale, line, head):
        """Check the centre words of an arc; return (ijk (3,) [m] NaN = absent, r [m], turns)."""
        err = self._err
        if centre and rword is not None:
            raise err("an arc takes I/J/K or R, not both", line, rword)
        if not centre and rword is None:
            raise err(f"arc with no centre: {g_name(motion)} needs I/J/K (centre) or R (radius)",
                      line, head)
        inplane = {170: "IJ", 180: "KI", 190: "JK"}[plane]
        for w in centre:
            if w.letter not in inplane:
                raise err(f"'{w.letter}' is not a centre word in the {g_name(plane)} plane "
                          f"(use {inplane[0]} and {inplane[1]})", line, w)
        if centre and arc_distance == 901 and len(centre) < 2:
            raise err(f"with G90.1 (absolute centre) an arc needs both {inplane[0]} and "
                      f"{inplane[1]}", line, centre[0])
        turns = 1
        if pword is not None:
            p = pword.value
            if p != int(p) or p < 1 or p > MAX_TURNS:
                raise err(f"P (number of turns) must be a whole number from 1 to {MAX_TURNS}", line, pword)
            turns = int(p)
        ijk = list(_NAN3)
        for w in centre:
            ijk["IJK".index(w.letter)] = w.value * scale
        r = math.nan
        if rword is not None:
            if rword.value == 0:
                raise err("arc radius R0", line, rword)
            r = rword.value * scale
        return tuple(ijk), r, turns

    def _tool_number(self, w: Word, line: int) -> int:
        if w.value != int(w.value) or w.value < 0:
            raise self._err(f"'{w.text}': a tool number is a whole number >= 0", line, w)
        return int(w.value)

    def _tool_length(self, tool: int, line: int, w: Word) -> float:
        if not self.tools:
            return math.nan  # no tool table: the machine's default tool length
        if tool not in self.tools:
            raise self._err(f"tool {tool} is not in the tool table", line, w)
        return float(self.tools[tool])

    # -- the vectorized run -------------------------------------------------------------------

    def fast_run(self, table: np.ndarray, i0: int, i1: int, line_base: int) -> int | None:
        """Interpret the lines i0..i1-1 of a chunk's (NCOL, nlines) table (all fast lines) at once.

        Returns None when all were done, else the first line index q that :meth:`block` must
        take (lines i0..q-1 are done). line_base + i + 1 is the source line of table line i.
        Same rules as :meth:`block`, on the words the fast lexer admits.
        """
        V = table[:, i0:i1]
        n = V.shape[1]
        if n == 0:
            return None
        st = self.st
        present = ~np.isnan(V)
        if not st.words_seen:
            st.words_seen = bool(present.any())
        units = _ffill(V[C_GUNITS], present[C_GUNITS], st.units)
        scale = np.where(units == 200, INCH_M, MM_M)
        motion = _ffill(V[C_GMOT], present[C_GMOT], math.nan if st.motion is None else st.motion)
        plane = _ffill(V[C_GPLANE], present[C_GPLANE], st.plane)
        arc_abs = _ffill(V[C_GARC], present[C_GARC], st.arc_distance) == 901
        incremental = _ffill(V[C_GDIST], present[C_GDIST], st.distance) == 910

        f, has_f = V[C_F], present[C_F]
        f_lin = _ffill(feed_m_s(f, scale), has_f, st.feed_lin)
        f_ang = _ffill(feed_rad_s(f), has_f, st.feed_ang)

        pax = present[C_X:C_B + 1]
        has_axis = pax.any(axis=0)
        pijk = present[C_I:C_K + 1]
        has_ijk = pijk.any(axis=0)
        has_r, has_p = present[C_R], present[C_P]
        arcish = has_ijk | has_r
        arc_mode = (motion == 20) | (motion == 30)
        row = has_axis | (arc_mode & arcish)
        arc_row = row & arc_mode
        pval = V[C_P]
        # every check of block() that these words can fail; a line that fails goes to block()
        bad = ((has_axis | arcish) & np.isnan(motion)) | (arcish & ~arc_mode)
        bad |= has_f & (f < 0)
        bad |= row & (motion != 0) & ~(f_lin > 0)
        if has_p.any():
            bad |= has_p & ~(arc_row & (pval >= 1) & (pval <= MAX_TURNS) & (pval == np.floor(pval)))
        if arc_row.any():
            bad |= arc_row & (has_ijk == has_r)
            bad |= arc_row & has_r & (V[C_R] == 0)
            off_plane = np.where(plane == 170, pijk[2], np.where(plane == 180, pijk[1], pijk[0]))
            bad |= arc_row & off_plane
            n_in = pijk.sum(axis=0) - off_plane
            bad |= arc_row & arc_abs & has_ijk & (n_in < 2)
        if bad.any():
            q = int(np.argmax(bad))
            if q:
                self.fast_run(table, i0, i0 + q, line_base)
            return i0 + q

        # positions, machine frame
        idx = np.flatnonzero(row)
        end = np.empty((len(idx), 5))
        last = st.pos.copy()
        for k in range(5):
            unit = scale if k < 3 else DEG_RAD
            off = self.origin[k] if k < 3 else 0.0
            pos = _positions(V[C_X + k], pax[k], incremental, unit, off, st.pos[k])
            end[:, k] = pos[idx]
            last[k] = pos[-1]
        kind = (motion[idx] * 0.1).astype(np.int8)
        rapid = kind == RAPID
        nr = len(idx)
        arcs = arc_row[idx]
        self.rows.extend({
            "kind": kind,
            "line": idx + (line_base + i0 + 1),
            "end": end,
            "f_lin": np.where(rapid, math.nan, f_lin[idx]),
            "f_ang": np.where(rapid, math.nan, f_ang[idx]),
            "exact": np.full(nr, st.exact),
            "tol": np.full(nr, st.tol),
            "plane": (plane[idx] * 0.1).astype(np.int8),
            "turns": np.where(arcs, np.where(has_p[idx], pval[idx], 1.0), 0.0).astype(np.int16),
            "dwell": np.zeros(nr),
            "tool": np.full(nr, st.tool_len),
            "ijk": (V[C_I:C_K + 1, idx] * scale[idx]).T,
            "r": V[C_R, idx] * scale[idx],
            "arc_abs": arc_abs[idx] & arcs,
        })
        # modal state after the run
        st.pos = last
        st.motion = None if np.isnan(motion[-1]) else int(motion[-1])
        st.plane, st.units = int(plane[-1]), int(units[-1])
        st.arc_distance = 901 if arc_abs[-1] else 911
        st.distance = 910 if incremental[-1] else 900
        st.feed_lin, st.feed_ang = float(f_lin[-1]), float(f_ang[-1])
        return None


def _ffill(col: np.ndarray, ok: np.ndarray, init: float) -> np.ndarray:
    """Forward-fill: col where ok, else the last ok value before, else init. (n,) float64."""
    if ok.all():
        return col
    if not ok.any():
        return np.full(len(col), init, dtype=np.float64)
    idx = np.where(ok, np.arange(len(col)), -1)
    np.maximum.accumulate(idx, out=idx)
    out = col[idx]
    out[idx < 0] = init
    return out


def _positions(v, ok, incremental, unit, offset, init):
    """One axis along a run: the programmed value v (program units) where ok, carried over.

    Absolute lines: unit * v + offset; incremental lines: previous + unit * v, added one after
    the other in program order (np.cumsum is sequential), so that the result is bit for bit the
    one of :meth:`Interpreter.block`. (n,) float64, machine frame.
    """
    n = len(v)
    out = np.empty(n)
    # split at the changes of distance mode (rare): each piece is all absolute or all incremental
    cuts = np.flatnonzero(incremental[1:] != incremental[:-1]) + 1
    unit = np.broadcast_to(unit, (n,))
    prev = init
    for a, b in zip([0, *cuts.tolist()], [*cuts.tolist(), n]):
        if incremental[a]:
            d = np.where(ok[a:b], v[a:b] * unit[a:b], 0.0)
            d = np.concatenate([[prev], d])
            out[a:b] = np.cumsum(d)[1:]
        else:
            out[a:b] = _ffill(v[a:b] * unit[a:b] + offset, ok[a:b], prev)
        prev = out[b - 1]
    return out


# ---------------------------------------------------------------------------------------------
# Completing rows: start poses, feeds, arc centres and checks

#: In-plane axes (p, q) and the normal axis of each plane, so that p x q = normal: G17 (x, y; z),
#: G18 (z, x; y), G19 (y, z; x). G02 is clockwise seen from +normal.
PLANE_AXES = {17: (0, 1, 2), 18: (2, 0, 1), 19: (1, 2, 0)}


@dataclass
class ArcFailure:
    """The first arc that fails a check: its row index, the word to point at, the message."""

    row: int
    letter: str
    message: str
    line: int = 0  #: its source line


def finish_rows(raw: dict, prev_end: np.ndarray, origin: np.ndarray) -> tuple[dict, ArcFailure | None]:
    """Complete raw rows into the Program columns.

    raw: dict of arrays from :class:`RowSink` (N rows); prev_end: (5,) pose before the first row;
    origin: (3,) [m]. Returns (columns, failure): columns has ``kind line end feed_m_s exact_stop
    tolerance_m centre plane turns dwell_s tool_length_m`` for the rows before the first failing
    arc (all rows if none fails).
    """
    kind, end = raw["kind"], raw["end"]
    n = len(kind)
    start = np.empty_like(end)
    if n:
        start[0] = prev_end
        start[1:] = end[:-1]
    feed = raw["f_lin"].copy()
    rot = (kind == LINE) & (end[:, :3] == start[:, :3]).all(axis=1) & (end[:, 3:] != start[:, 3:]).any(axis=1)
    feed[rot] = raw["f_ang"][rot]
    centre = np.full((n, 3), np.nan)
    failure = None
    arcs = np.flatnonzero((kind == ARC_CW) | (kind == ARC_CCW))
    if arcs.size:
        centre[arcs], failure = _arc_centres(raw, arcs, start, end, origin)
    out = {"kind": kind, "line": raw["line"], "end": end, "feed_m_s": feed,
           "exact_stop": raw["exact"], "tolerance_m": raw["tol"], "centre": centre,
           "plane": raw["plane"], "turns": raw["turns"],
           "dwell_s": raw["dwell"], "tool_length_m": raw["tool"]}
    if failure is not None:
        failure.line = int(raw["line"][failure.row])
        out = {k: v[:failure.row] for k, v in out.items()}
    return out, failure


def _arc_centres(raw, arcs, start, end, origin):
    """Centres (len(arcs), 3) [m] of the arc rows, and the first failing arc (or None)."""
    centres = start[arcs, :3].copy()
    plane = raw["plane"][arcs]
    ccw = raw["kind"][arcs] == ARC_CCW
    r_word = raw["r"][arcs]
    ijk = raw["ijk"][arcs]
    arc_abs = raw["arc_abs"][arcs]
    # per arc: the failed check (-1: none) and the offending length [m], for the message
    failed = np.full(len(arcs), -1)
    amount = np.zeros(len(arcs))
    for pl, (p, q, _) in PLANE_AXES.items():
        sel = np.flatnonzero(plane == pl)
        if not sel.size:
            continue
        S = start[arcs[sel]][:, [p, q]]
        E = end[arcs[sel]][:, [p, q]]
        rform = ~np.isnan(r_word[sel])
        ij = ~rform
        C = np.empty_like(S)
        # I/J/K form: offsets from the start (G91.1), or absolute program coordinates (G90.1)
        off = np.nan_to_num(ijk[sel][:, [p, q]][ij])
        C[ij] = np.where(arc_abs[sel][ij, None], off + origin[[p, q]], S[ij] + off)
        # R form: the centre is on the chord's perpendicular bisector, on the side that makes
        # the arc short (R > 0) or long (R < 0) in the programmed direction
        chord = E[rform] - S[rform]
        d = np.hypot(chord[:, 0], chord[:, 1])
        R = r_word[sel][rform]
        half = 0.5 * d
        h = np.sqrt(np.maximum(R * R - half * half, 0.0))
        left = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / np.where(d > 0, d, 1.0)[:, None]
        side = np.where(ccw[sel][rform] == (R > 0), 1.0, -1.0)
        C[rform] = 0.5 * (S[rform] + E[rform]) + (side * h)[:, None] * left
        centres[sel, p], centres[sel, q] = C[:, 0], C[:, 1]

        r0 = np.hypot(*(S[ij] - C[ij]).T)
        diff = np.abs(np.hypot(*(E[ij] - C[ij]).T) - r0)
        code_ij = np.where(r0 < ARC_RADIUS_MIN_M, 1, np.where(_beyond(diff, r0), 0, -1))
        short = half - np.abs(R)  # > 0: R cannot reach the end point
        code_r = np.where(d < ARC_CHORD_MIN_M, 2, np.where(_beyond(short, np.abs(R)), 3, -1))
        failed[sel[ij]], amount[sel[ij]] = code_ij, diff
        failed[sel[rform]], amount[sel[rform]] = code_r, short
    bad = failed >= 0
    if not bad.any():
        return centres, None
    j = int(np.argmax(bad))
    letters = {17: "IJ", 18: "KI", 19: "JK"}[int(plane[j])]
    mm = amount[j] * 1e3
    letter, msg = {
        0: (letters, f"arc start and end radii differ by {mm:.4g} mm (allowed: "
                     f"{ARC_TOL_MIN_M * 1e3:g} mm, or {ARC_TOL_REL:.1%} of the radius up to "
                     f"{ARC_TOL_MAX_M * 1e3:g} mm): check the centre"),
        1: (letters, "arc centre is on the start point (radius zero)"),
        2: ("R", "full circle with R: a radius cannot define a full circle, use I/J/K"),
        3: ("R", f"arc radius R is {mm:.4g} mm too small to reach the end point"),
    }[int(failed[j])]
    return centres, ArcFailure(int(arcs[j]), letter, msg)


def _beyond(diff: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """The arc tolerance test: diff [m] beyond ARC_TOL_MIN_M and (ARC_TOL_REL * radius or
    ARC_TOL_MAX_M)."""
    return (diff > ARC_TOL_MIN_M) & ((diff > ARC_TOL_REL * radius) | (diff > ARC_TOL_MAX_M))
