"""The exact interpreter: one block (a list of :class:`~.lexer.Word`) at a time, with every check
and every error message of the reader. It is the reference; the vectorized run
(:func:`~.fast.fast_run`) hands it every line where one of its checks could fail.

A block is interpreted in LinuxCNC's order, one step a method of :class:`Interpreter`: the words
sorted by use (:func:`~.blocks.sort_words`), units, what the words ask for
(:meth:`~Interpreter._word_uses`, :func:`~.modes.check_letters`), feed mode, feed, spindle, tool
and dwell (:meth:`~Interpreter._feed_tool_dwell`), path control, cutter compensation
(:func:`~.modes.comp_words`), the move's words, the coordinate system and group-0 codes
(:mod:`.offsets`), then the move's rows (:meth:`~Interpreter._emit_rows`, canned cycles through
:func:`~.cycles.expand_cycle`).

Units inside: metres, radians, seconds, in the machine frame (machine = program + offset).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import GCodeError
from . import cycles, offsets
from .repost import Reposter
from .blocks import rotary_message, sort_words
from .codes import AXIS_USERS, CYCLE_USES, CYCLES, g_name
from .lookahead import controller_switch
from .dialect import DEFAULT_DIALECT, Dialect
from .lexer import Word
from .modes import Block, arc_words, check_letters, comp_words, word_uses
from .program import MoveKind
from .state import NO_CENTRE, ModalMemory, RowSink, State, feed_m_s, feed_rad_s, unit_warning

_NONE = (None, None)


class Interpreter:
    """Interprets blocks exactly into raw rows (:attr:`rows`), on the modal state :attr:`st`.

    file: name for messages; start_pose: (5,) machine frame, SI; origin_m: (3,) program zero in the
    machine frame [m] (the G54 offset unless the dialect gives one); tool_table_m: tool number ->
    tool length [m] (empty: no table); dialect: the machine's reading rules
    (:class:`~.dialect.Dialect`).
    """

    def __init__(self, file: str, start_pose, origin_m, tool_table_m,
                 dialect: Dialect = DEFAULT_DIALECT) -> None:
        self.file = file
        self.dialect = dialect
        st = self.st = State(pos=np.array(start_pose, dtype=np.float64))
        self.origin = np.array(origin_m, dtype=np.float64)
        st.coords = offsets.initial_coords(self.origin, dialect)
        st.offset_now()
        st.homes = {280: np.array(dialect.g28_pose_m, dtype=np.float64),
                    300: np.array(dialect.g30_pose_m, dtype=np.float64)}
        st.units = 200 if dialect.default_units == "inch" else 210
        st.warn_units = dialect.warn_units
        st.ab_lo = np.array([dialect.alpha_range_rad[0], dialect.beta_range_rad[0]])
        st.ab_hi = np.array([dialect.alpha_range_rad[1], dialect.beta_range_rad[1]])
        self.tools = dict(tool_table_m or {})
        self.rows = RowSink()
        self.cyc = cycles.CycleState()
        #: a program posted for another machine (dialect.posted_for): its rotary axes and TCP
        self.repost = (Reposter(dialect, st.pos[:3] - st.offset[:3]) if dialect.posted_for is not None
                       else None)
        self.modal = ModalMemory()

    def offset(self) -> np.ndarray:
        """(5,) the program -> machine offset in force [m, rad]: machine = program + offset (the
        work offset G54..G59.3 plus the G92/G52 offset when applied)."""
        return self.st.offset.copy()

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

    def program_number(self, word: Word, line: int) -> None:
        """A program number line (``O1234``, ``O0000(NAME)``, ``:1234``): names the program when
        it is the first block; anywhere else an O-word is refused."""
        st = self.st
        if st.words_seen:
            raise self._err("O-words (subroutines, loops, conditionals) are not supported; a "
                            "program number (O1234) is read only as the first block", line, word)
        st.words_seen = True
        st.name = word.text

    def block(self, words: list[Word], line: int) -> None:
        """Interpret one block; append its rows (a dwell and/or moves and/or a pause).

        Execution order within a block follows LinuxCNC: units, feed mode, feed, spindle, tool,
        dwell, plane, compensation, coordinate system, path mode, distance modes, group 0 (G10,
        G28, G30, G52, G53, G92), motion, then M00/M01/M02/M30/M99. Every check on the words
        runs before any row is added; a failing block raises (and the read stops).
        """
        if not words:
            return
        st = self.st
        st.words_seen = True
        st.blocks += 1
        switch = controller_switch(words, line)
        if switch is not None:  # (a Fanuc or Haas look-ahead switch: moves nothing)
            st.warnings.append(switch)
            return
        if self.repost is not None:
            words = self.repost.strip(words, st, lambda m, w: self._err(m, line, w))
            if not words:
                return
        srt = sort_words(words, line, lambda m, w: self._err(m, line, w), self.dialect)
        params, groups, mgroups = srt.params, srt.groups, srt.mgroups
        if st.comp_side:
            self._comp_forbids(groups, mgroups, line)
        if "units" in groups:
            st.units = groups["units"][0]
        self._units_stated(params, groups, line, srt.m_args)
        scale = st.scale
        if "coolant" in mgroups and "coolant2" in mgroups and mgroups["coolant"][0] == 9:
            raise self._err("'M09' and 'M08' conflict in one block", line, mgroups["coolant"][1])
        b = word_uses(self, srt, line)
        check_letters(self, b)
        if self.repost is not None:
            g0 = groups.get("nonmodal", _NONE)[0]
            self.repost.check_block(b.axis, b.arc_mode and b.moves, b.cycle_call,
                                    g0 in AXIS_USERS and bool(b.axis), lambda m, w: self._err(m, line, w))
        self._feed_tool_dwell(b, scale)
        if "modal_state" in b.mgroups:
            scale = self.modal.act(self, b.mgroups["modal_state"], groups, line)
        tol = self._path_tolerance(b, scale)
        plane = groups.get("plane", _NONE)[0] or st.plane
        comp = comp_words(self, b, plane, scale)
        arc_distance = groups.get("arc_distance", _NONE)[0] or st.arc_distance
        ijk, r, turns = self._move_words(b, scale, plane, arc_distance)
        # the modal state, in LinuxCNC's order; then group 0 and the move
        st.plane, st.arc_distance = plane, arc_distance
        st.comp_side, st.comp_radius = comp
        st.distance = groups.get("distance", _NONE)[0] or st.distance
        st.retract = groups.get("retract", _NONE)[0] or st.retract
        if "coords" in groups:
            st.coord = groups["coords"][0]
            st.offset_now()
        if b.path is not None:
            st.exact = b.path != 640
            st.tol = tol if b.path == 640 else math.nan
        if srt.g80 is not None or (b.motion_word is not None and b.motion not in CYCLES):
            # G80 or a motion code that is not a cycle ends a cycle series (its initial level
            # stays across cycle codes, LinuxCNC's cycle_il; the sticky words are the cycle's)
            self.cyc = cycles.CycleState()
        moves = self._group0(b, scale)
        if b.moves:
            moves = self._motion(b, scale, ijk, r, turns)
        st.motion = b.motion
        self._emit_rows(b, moves)
        if self.repost is not None:
            self.repost.after_block(st)

    def enter_call(self) -> None:
        """A subroutine is called (O-word call, M98): one call level deeper, for M70-M73."""
        self.modal.level += 1

    def leave_call(self) -> None:
        """The subroutine returns (endsub, return, M99): the modal state its M73 saved is
        restored (LinuxCNC's auto-restore), its level's saved state forgotten."""
        self.modal.leave(self.st)

    def _units_stated(self, params, groups, line: int, m_args: bool) -> None:
        """The first length or feed of a program that states neither G20 nor G21 before it is
        read in the dialect's default unit, with a warning (m_args: Q is an M code's)."""
        st = self.st
        if st.units_stated:
            return
        if "units" in groups:
            st.units_stated = True
        elif (any(L in params for L in ("XYZIJKRFD" if m_args else "XYZIJKRFQD"))
              or ("P" in params and groups.get("path", _NONE)[0] == 640)):
            st.units_stated = True
            if st.warn_units:
                st.warnings.append(unit_warning(st.units, line))

    def _feed_tool_dwell(self, b: Block, scale: float) -> None:
        """Feed mode, F, S, T, M06, G04 P and G43 H, in this order: checked, and the feed and
        tool set."""
        st, err, line, params = self.st, self._err, b.line, b.params
        mode = b.groups.get("feed_mode", _NONE)[0]
        if mode is not None and mode != st.feed_mode:
            st.feed_mode = mode
            st.feed_lin = st.feed_ang = math.nan  # an F of the other mode means nothing here
        if "F" in params:
            f = params["F"].value
            if f < 0:
                raise err("negative feed rate", line, params["F"])
            if st.feed_mode == 940:
                st.feed_lin = feed_m_s(f, scale)
                st.feed_ang = feed_rad_s(f)
        if "S" in params and params["S"].value < 0:
            raise err("negative spindle speed", line, params["S"])
        if "T" in params:
            st.tool_prepared = self._tool_number(params["T"], line)
        if "tool" in b.mgroups:
            if st.tool_prepared is None:
                raise err("M06 with no tool selected (program T.. first)", line, b.mgroups["tool"][1])
            st.tool_len = self._tool_length(st.tool_prepared, line, b.mgroups["tool"][1])
            st.tool_loaded = st.tool_prepared
        if b.dwell:
            pword = params.get("P")
            if pword is None:
                raise err("G04 needs P (seconds)", line, b.groups["nonmodal"][1])
            if pword.value < 0:
                raise err("negative dwell time", line, pword)
        # tool length: the programmed point is always the tool tip here; G43 H.. picks a length
        if "H" in params and b.groups.get("length", _NONE)[0] == 430:
            st.tool_len = self._tool_length(self._tool_number(params["H"], line), line, params["H"])

    def _path_tolerance(self, b: Block, scale: float) -> float:
        """The path tolerance [m] after the block's G64 P (NaN: none); checks P and Q of G64."""
        tol = self.st.tol
        if b.path == 640:
            tol = math.nan
            pword = b.params.get("P")
            if pword is not None:
                if pword.value < 0:
                    raise self._err("negative path tolerance", b.line, pword)
                tol = pword.value * scale if pword.value > 0 else math.nan
            if "Q" in b.params and b.params["Q"].value < 0:
                raise self._err("negative naive-CAM tolerance", b.line, b.params["Q"])
        return tol

    def _move_words(self, b: Block, scale: float, plane: int, arc_distance: int):
        """(ijk (3,) [m] NaN = absent, r [m] NaN = absent, turns) of the block's move (0 turns for
        a line or no move); checks the feed and the arc words."""
        if not b.moves:
            return NO_CENTRE, math.nan, 0
        st = self.st
        head = b.motion_word or b.first_word()
        if b.motion != 0 and st.feed_mode == 930:
            fword = b.params.get("F")
            if b.motion in CYCLES:
                raise self._err(f"canned cycle {g_name(b.motion)} in inverse-time feed mode (G93): "
                                "LinuxCNC refuses it too; program G94 first", b.line, head)
            if fword is None:
                raise self._err(f"inverse-time feed (G93): every {g_name(b.motion)} move needs its "
                                "own F (LinuxCNC's rule)", b.line, head)
            if fword.value == 0:
                raise self._err("inverse-time feed (G93) with F0: the move would never end",
                                b.line, fword)
        elif b.motion != 0 and not st.feed_lin > 0:
            raise self._err(f"{g_name(b.motion)} move with no feed rate (program F first)"
                            if not st.feed_lin == 0 else f"{g_name(b.motion)} move with feed rate F0",
                            b.line, head)
        if not b.arc_mode:
            return NO_CENTRE, math.nan, 0
        return arc_words(self, b, plane, arc_distance, scale, head)

    def _group0(self, b: Block, scale: float) -> list:
        """Group 0 codes but G04 and G53: G10, G28/G30, G28.1/G30.1, G52, G92 and G92.1-G92.3.
        Returns the moves of G28/G30 (kind, end, extra), else []."""
        st = self.st
        code, gword = b.groups.get("nonmodal", _NONE)
        err = lambda m, w: self._err(m, b.line, w)  # noqa: E731
        if code == 100:
            offsets.g10(st, b.params, b.axis, scale, gword, err)
        elif code in (920, 921, 922, 923, 520):
            offsets.g92(st, code, b.axis if code in AXIS_USERS else [], scale, gword, err)
        elif code in (281, 301):
            st.homes[code - 1] = st.pos.copy()
        elif code in (280, 300):
            if st.comp_side:
                raise self._err(f"{gword.text} with cutter compensation on (LinuxCNC refuses it): "
                                "program G40 first", b.line, gword)
            ends = offsets.home_moves(st, code, b.axis, scale, st.distance == 910)
            if len(ends) == 2:
                self._check_reach(b.axis, ends[0], b.line)
            elif self.repost is not None:
                self.repost.homed()
            return [(MoveKind.RAPID, e, {}) for e in ends]
        return []

    def _motion(self, b: Block, scale: float, ijk, r: float, turns: int) -> list:
        """The moves of the block's motion: (kind, end (5,), row fields) each."""
        st = self.st
        if b.motion in CYCLES:
            return self._cycle(b, scale)
        g53 = b.groups.get("nonmodal", _NONE)[0] == 530
        incremental = st.distance == 910
        axis = b.axis if self.repost is None else [w for w in b.axis if w.letter in "XYZ"]
        if g53:
            end = offsets.machine_target(st, axis, scale)
        else:
            end = st.pos.copy()
            for w in axis:
                k, v = offsets.axis_si(w, scale)
                end[k] = end[k] + v if incremental else v + st.offset[k]
        if self.repost is None:
            self._check_reach(b.axis, end, b.line)
        else:
            end = self.repost.move_end(st, b.axis, end, scale, incremental, g53, b.line)
        kind = b.motion // 10  # the MoveKind of a motion code
        fields = {"turns": turns, "ijk": ijk, "r": r, "arc_abs": st.arc_distance == 901}
        if b.arc_mode and st.arc_distance == 901:
            # absolute centres: program coordinates, in the machine frame from here on
            fields["ijk"] = tuple(np.asarray(ijk) + st.offset[:3])
        if kind and st.feed_mode == 930:
            fields["inv_time"] = 60.0 / b.params["F"].value
        return [(kind, end, fields)]

    def _comp_forbids(self, groups, mgroups, line: int) -> None:
        """What LinuxCNC refuses while cutter compensation is on: a change of units, of the
        coordinate system, of the tool."""
        st = self.st
        for grp, now, what in (("units", st.units, "units"), ("coords", st.coord, "coordinate systems")):
            if grp in groups and groups[grp][0] != now:
                raise self._err(f"cannot change {what} with cutter radius compensation on (program G40 first)",
                                line, groups[grp][1])
        if "tool" in mgroups:
            raise self._err("cannot change tools with cutter radius compensation on (program G40 first)", line,
                            mgroups["tool"][1])

    def _cycle(self, b: Block, scale: float) -> list:
        """A canned cycle call: its moves from :func:`~.cycles.expand_cycle`, all with the
        block's line (feed moves at the current feed)."""
        st = self.st
        if st.comp_side:
            raise self._err(f"canned cycle {g_name(b.motion)} with cutter compensation on: program "
                            "G40 first", b.line, b.motion_word or b.first_word())
        # with G64 in the block, its P (and Q, which G64 ignores) are the cycle's only if it uses them
        words = {L: b.params[L] for L in "XYZABRQPL" if L in b.params
                 and not (b.path == 640 and L in "PQ" and b.motion not in CYCLE_USES[L])}
        out = cycles.expand_cycle(self.cyc, b.motion, words, pos=st.pos.copy(), offset=self.offset(),
                                  scale=scale, incremental=st.distance == 910, plane=st.plane,
                                  retract=st.retract, line=b.line, file=self.file)
        exact = {"exact": True, "tol": math.nan}  # LinuxCNC runs canned cycles in exact path
        return [(int(kind), np.asarray(end, dtype=np.float64),
                 {"dwell": float(dwell), **exact} if int(kind) == MoveKind.DWELL else exact)
                for kind, end, dwell in out]

    def _check_reach(self, axis: list[Word], end: np.ndarray, line: int) -> None:
        """An A or B word whose angle is beyond the wrist's reach reads as a rotary table's."""
        st = self.st
        for w in axis:
            if w.letter in "AB":
                j = "AB".index(w.letter)
                if not st.ab_lo[j] <= end[3 + j] <= st.ab_hi[j]:
                    raise self._err(rotary_message(w, float(end[3 + j]), float(st.ab_lo[j]),
                                                   float(st.ab_hi[j]), self.dialect.rotary_hint),
                                    line, w)

    def _emit_rows(self, b: Block, moves: list) -> None:
        """The block's rows, on the committed state: G04's dwell, the moves, M00/M01's pause;
        M02/M30/M99 end the program."""
        st, line = self.st, b.line
        if b.dwell:
            self.add_row(MoveKind.DWELL, line, st.pos, dwell=b.params["P"].value)
        for kind, end, fields in moves:
            feed = kind in (MoveKind.LINE, MoveKind.ARC_CW, MoveKind.ARC_CCW) and st.feed_mode == 940
            self.add_row(kind, line, end, f_lin=st.feed_lin if feed else math.nan,
                         f_ang=st.feed_ang if feed else math.nan, **fields)
            st.pos = np.array(end, dtype=np.float64)
        stop = b.mgroups.get("stop", _NONE)[0]
        if stop in (0, 1):
            self.add_row(MoveKind.DWELL, line, st.pos, dwell=0.0)
        elif stop in (2, 30, 99):
            st.ended = True
            if stop == 99:
                st.warnings.append(f"line {line}: M99 in the main program ends it here (a LinuxCNC "
                                   "or Fanuc control would start it again from its first block)")

    def add_row(self, kind, line: int, end, **fields) -> None:
        """One raw row with the modal values in force (path control, plane, tool, units,
        compensation); fields: the row's own (f_lin, f_ang, turns, ijk, r, arc_abs, dwell,
        inv_time)."""
        st = self.st
        on = st.comp_side if st.comp_radius > 0 else 0
        self.rows.add(kind, line, end, **{"exact": st.exact, "tol": st.tol, "plane": st.plane // 10,
                                          "tool": st.tool_len, "inch": st.units == 200, "comp_side": on,
                                          "comp_radius": st.comp_radius if on else 0.0, **fields})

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

