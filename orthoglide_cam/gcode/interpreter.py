"""The exact interpreter: one block (a list of :class:`~.lexer.Word`) at a time, with every check
and every error message of the reader. It is the reference; the vectorized run
(:func:`~.fast.fast_run`) hands it every line where one of its checks could fail.

A block is interpreted in LinuxCNC's order, one step a method of :class:`Interpreter`: the words
sorted by use (:meth:`~Interpreter._sort_words`), units, what the words ask for
(:meth:`~Interpreter._word_uses`, :meth:`~Interpreter._check_p_q_h`), feed, spindle, tool and
dwell (:meth:`~Interpreter._feed_tool_dwell`), path control (:meth:`~Interpreter._path_tolerance`),
the move's words (:meth:`~Interpreter._move_words`), then the modal state is committed and the
rows emitted (:meth:`~Interpreter._commit_modes`, :meth:`~Interpreter._emit_rows`).

Units inside: metres, radians, seconds, in the machine frame (machine = program + origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GCodeError
from .codes import G_GROUP, G_REFUSED, LETTER_USE, M_GROUP, NO_AXIS, PARAM_LETTERS, g_name, gcode10
from .lexer import Word
from .program import CENTRE_WORDS, DEG_RAD, MoveKind
from .state import MAX_TURNS, NO_CENTRE, RowSink, State, feed_m_s, feed_rad_s

_NONE = (None, None)


@dataclass(slots=True)
class _Block:
    """One block's words sorted by use, and what they ask for."""

    line: int  #: its source line
    params: dict[str, Word]  #: letter -> word, for every word that is not G or M
    groups: dict[str, tuple[int, Word]]  #: G modal group -> (code x10, word)
    mgroups: dict[str, tuple[int, Word]]  #: M group -> (code, word)
    motion: int | None  #: the motion mode (code x10) after the block, None: none
    motion_word: Word | None  #: the block's G00-G03 or G80 word
    axis: list[Word]  #: X Y Z A B words
    centre: list[Word]  #: I J K words
    r: Word | None  #: R word
    dwell: bool  #: G04
    path: int | None  #: G61, G61.1 or G64 (x10)
    arc_mode: bool  #: the motion mode is G02/G03
    moves: bool  #: the block makes a move

    def first_word(self) -> Word:
        """The first axis, centre or R word (the one a message about the move points at)."""
        return (self.axis + self.centre + ([self.r] if self.r else []))[0]


class Interpreter:
    """Interprets blocks exactly into raw rows (:attr:`rows`), on the modal state :attr:`st`.

    file: name for messages; start_pose: (5,) machine frame, SI; origin_m: (3,) program zero in the
    machine frame [m]; tool_table_m: tool number -> tool length [m] (empty: no table).
    """

    def __init__(self, file: str, start_pose, origin_m, tool_table_m) -> None:
        self.file = file
        self.st = State(pos=np.array(start_pose, dtype=np.float64))
        self.origin = np.array(origin_m, dtype=np.float64)
        self.tools = dict(tool_table_m or {})
        self.rows = RowSink()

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
        params, groups, mgroups = self._sort_words(words, line)
        # units first: F, P (G64), I/J/K/R and axis words of this block are read in its units
        if "units" in groups:
            st.units = groups["units"][0]
        scale = st.scale
        if "coolant" in mgroups and "coolant2" in mgroups and mgroups["coolant"][0] == 9:
            raise self._err("'M09' and 'M08' conflict in one block", line, mgroups["coolant"][1])
        b = self._word_uses(params, groups, mgroups, line)
        self._check_p_q_h(b)
        self._feed_tool_dwell(b, scale)
        tol = self._path_tolerance(b, scale)
        plane = groups.get("plane", _NONE)[0] or st.plane
        arc_distance = groups.get("arc_distance", _NONE)[0] or st.arc_distance
        ijk, r, turns = self._move_words(b, scale, plane, arc_distance)
        # all checks passed: commit the modal state, then emit rows
        self._commit_modes(b, plane, arc_distance, tol)
        self._emit_rows(b, scale, ijk, r, turns)

    def _sort_words(self, words: list[Word], line: int):
        """(params, groups, mgroups) of a block (see :class:`_Block`); refuses unknown or
        unsupported codes and letters, duplicates, two codes of one modal group, a late N."""
        err = self._err
        params: dict[str, Word] = {}
        groups: dict[str, tuple[int, Word]] = {}
        mgroups: dict[str, tuple[int, Word]] = {}
        for k, w in enumerate(words):
            L = w.letter
            if L == "G":
                code = gcode10(w.value)
                if code is None or code in G_REFUSED or code not in G_GROUP:
                    msg = G_REFUSED.get(code) if code is not None else None
                    raise err(msg or f"unknown or unsupported G code '{w.text}'", line, w)
                grp = G_GROUP[code]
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
                if code is None or code % 10 or code // 10 not in M_GROUP:
                    raise err(f"unsupported M code '{w.text}' (supported: M00 M01 M02 M03 M04 M05 "
                              "M06 M07 M08 M09 M30)", line, w)
                mc = code // 10
                grp = M_GROUP[mc]
                if grp in mgroups:
                    raise err(f"'{mgroups[grp][1].text}' and '{w.text}' conflict in one block", line, w)
                mgroups[grp] = (mc, w)
            elif L in NO_AXIS:
                raise err(f"'{w.text}': this machine has no {L} axis (its axes are X Y Z A B)", line, w)
            elif L not in PARAM_LETTERS:
                raise err(LETTER_USE.get(L, f"'{L}' words are not supported"), line, w)
            else:
                if L in params:
                    raise err(f"'{L}' appears twice in one block", line, w)
                if L == "N" and k:
                    raise err("N (line number) must be the first word of the block", line, w)
                params[L] = w
        return params, groups, mgroups

    def _word_uses(self, params, groups, mgroups, line: int) -> _Block:
        """The block's motion mode and move words; refuses axis words with G80 or G04 or without
        a motion mode, and arc words outside G02/G03."""
        err = self._err
        mot_code, mot_word = groups.get("motion", _NONE)
        if mot_code == 800:
            new_motion = None
        elif mot_code is not None:
            new_motion = mot_code
        else:
            new_motion = self.st.motion
        axis = [params[L] for L in "XYZAB" if L in params]
        centre = [params[L] for L in "IJK" if L in params]
        rword = params.get("R")
        dwell = "dwell" in groups
        if mot_code == 800 and axis:
            raise err("axis words with G80 (motion cancelled)", line, axis[0])
        if dwell and axis:
            raise err("G04 (dwell) cannot share a block with axis words", line, axis[0])
        arcish = bool(centre) or rword is not None
        is_arc_mode = new_motion in (20, 30)
        b = _Block(line, params, groups, mgroups, new_motion, mot_word, axis, centre, rword, dwell,
                   groups.get("path", _NONE)[0], is_arc_mode, bool(axis) or (is_arc_mode and arcish))
        if (axis or arcish) and new_motion is None and not dwell:
            first = b.first_word()
            raise err(f"'{first.text}' but no motion mode is active (program G00, G01, G02 or G03)",
                      line, first)
        if arcish and not is_arc_mode:
            w = (centre + [rword])[0] if centre else rword
            raise err(f"'{w.letter}' is an arc word, but the motion mode is {g_name(new_motion)}"
                      if new_motion is not None else f"'{w.letter}' is an arc word, but no arc is programmed",
                      line, w)
        return b

    def _check_p_q_h(self, b: _Block) -> None:
        """P must have exactly one user (G04, G64 or the arc), Q needs G64, H needs G43."""
        err, line, params = self._err, b.line, b.params
        pword = params.get("P")
        if pword is not None:
            p_users = [u for u, on in (("G04", b.dwell), ("G64", b.path == 640),
                                       ("the arc", b.arc_mode and b.moves)) if on]
            if not p_users:
                raise err("'P' is not used by this block (P is for G04, G64 and arc turns)", line, pword)
            if len(p_users) > 1:
                raise err(f"'P' is ambiguous here: both {p_users[0]} and {p_users[1]} use it", line, pword)
        if "Q" in params and b.path != 640:
            raise err("'Q' is only used by G64", line, params["Q"])
        if "H" in params and b.groups.get("length", _NONE)[0] != 430:
            raise err("'H' is only used by G43", line, params["H"])

    def _feed_tool_dwell(self, b: _Block, scale: float) -> None:
        """F, S, T, M06, G04 P and G43 H, in this order: checked, and the feed and tool set."""
        st, err, line, params = self.st, self._err, b.line, b.params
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
        if "tool" in b.mgroups:
            if st.tool_prepared is None:
                raise err("M06 with no tool selected (program T.. first)", line, b.mgroups["tool"][1])
            st.tool_len = self._tool_length(st.tool_prepared, line, b.mgroups["tool"][1])
        if b.dwell:
            pword = params.get("P")
            if pword is None:
                raise err("G04 needs P (seconds)", line, b.groups["dwell"][1])
            if pword.value < 0:
                raise err("negative dwell time", line, pword)
        # tool length: the programmed point is always the tool tip here; G43 H.. picks a length
        if "H" in params and b.groups.get("length", _NONE)[0] == 430:
            st.tool_len = self._tool_length(self._tool_number(params["H"], line), line, params["H"])

    def _path_tolerance(self, b: _Block, scale: float) -> float:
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

    def _move_words(self, b: _Block, scale: float, plane: int, arc_distance: int):
        """(ijk (3,) [m] NaN = absent, r [m] NaN = absent, turns) of the block's move (0 turns for
        a line or no move); checks the feed and the arc words."""
        if not b.moves:
            return NO_CENTRE, math.nan, 0
        head = b.motion_word or b.first_word()
        feed = self.st.feed_lin
        if b.motion != 0 and not feed > 0:
            raise self._err(f"{g_name(b.motion)} move with no feed rate (program F first)"
                            if not feed == 0 else f"{g_name(b.motion)} move with feed rate F0",
                            b.line, head)
        if not b.arc_mode:
            return NO_CENTRE, math.nan, 0
        return self._arc_words(b, plane, arc_distance, scale, head)

    def _arc_words(self, b: _Block, plane: int, arc_distance: int, scale: float, head: Word):
        """Check the centre words of an arc; return (ijk (3,) [m] NaN = absent, r [m], turns)."""
        err, line, centre, rword, pword = self._err, b.line, b.centre, b.r, b.params.get("P")
        if centre and rword is not None:
            raise err("an arc takes I/J/K or R, not both", line, rword)
        if not centre and rword is None:
            raise err(f"arc with no centre: {g_name(b.motion)} needs I/J/K (centre) or R (radius)",
                      line, head)
        inplane = CENTRE_WORDS[plane // 10]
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
        ijk = list(NO_CENTRE)
        for w in centre:
            ijk["IJK".index(w.letter)] = w.value * scale
        r = math.nan
        if rword is not None:
            if rword.value == 0:
                raise err("arc radius R0", line, rword)
            r = rword.value * scale
        return tuple(ijk), r, turns

    def _commit_modes(self, b: _Block, plane: int, arc_distance: int, tol: float) -> None:
        """The modal state after the block: plane, distance modes, path control, motion."""
        st = self.st
        st.plane = plane
        st.distance = b.groups.get("distance", _NONE)[0] or st.distance
        st.arc_distance = arc_distance
        if b.path is not None:
            st.exact = b.path != 640
            st.tol = tol if b.path == 640 else math.nan
        st.motion = b.motion

    def _emit_rows(self, b: _Block, scale: float, ijk, r: float, turns: int) -> None:
        """The block's rows, on the committed state: G04's dwell, the move, M00/M01's pause;
        M02/M30 end the program."""
        st, line = self.st, b.line
        if b.dwell:
            self.rows.add(MoveKind.DWELL, line, st.pos, exact=st.exact, tol=st.tol, plane=st.plane // 10,
                          dwell=b.params["P"].value, tool=st.tool_len)
        if b.moves:
            incremental = st.distance == 910
            end = st.pos.copy()
            for w in b.axis:
                k = "XYZAB".index(w.letter)
                unit = scale if k < 3 else DEG_RAD
                if incremental:
                    end[k] = end[k] + w.value * unit
                else:
                    end[k] = w.value * unit + (self.origin[k] if k < 3 else 0.0)
            kind = b.motion // 10  # the MoveKind of a motion code
            self.rows.add(kind, line, end,
                          f_lin=st.feed_lin if kind else math.nan,
                          f_ang=st.feed_ang if kind else math.nan,
                          exact=st.exact, tol=st.tol, plane=st.plane // 10, turns=turns,
                          tool=st.tool_len, ijk=ijk, r=r, arc_abs=st.arc_distance == 901)
            st.pos = end
        stop = b.mgroups.get("stop", _NONE)[0]
        if stop in (0, 1):
            self.rows.add(MoveKind.DWELL, line, st.pos, exact=st.exact, tol=st.tol, plane=st.plane // 10,
                          dwell=0.0, tool=st.tool_len)
        elif stop in (2, 30):
            st.ended = True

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
