"""The G-code reader: a part program in, a columnar table of moves out.

:func:`read_program` reads RS274/NGC as CAM posts emit it (the subset in ``docs/gcode.md``) and
returns a :class:`Program`: one row per move or dwell, in program order, with target poses in the
machine frame in SI units and the source line of every row. Anything it does not implement is
an error naming the line and column (:class:`~orthoglide_cam.errors.GCodeError`), never a silent
drop. :func:`program_stats` summarizes a program for ``orthoglide-cam check``.

How it is fast: the text is read in chunks of whole lines; each chunk is lexed with numpy over
its bytes (:mod:`.gcode_lex`), and runs of ordinary lines are interpreted at once by forward-
filling modal values (:mod:`.gcode_interp`). Lines with comments, modal changes other than
motion, plane, distance and units, M/S/T words, or anything suspicious go one at a time through
the exact interpreter, which is also where every error message comes from.

>>> prog = read_program("G21 G90 G01 X10 Y0 Z-72 A20 F600\\nG00 Z-60\\nM30\\n", name="demo.ngc")
>>> len(prog), [MoveKind(k).name for k in prog.kind], prog.line.tolist()
(2, ['LINE', 'RAPID'], [1, 2])
>>> prog.end[0].round(6).tolist(), round(float(prog.feed_m_s[0]), 6)
([0.01, 0.0, -0.072, 0.349066, 0.0], 0.01)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

from . import gcode_interp as gi
from .errors import GCodeError
from .gcode_lex import FAST_G, FAST_LETTERS, LINE_PERCENT, LINE_WORDS, Word, lex_chunk, lex_line

__all__ = ["MoveKind", "Program", "read_program", "program_stats", "rotary_only_moves",
           "arc_sweep_rad", "HOME_POSE", "CHUNK_BYTES"]

#: The paper's home pose P1 in the machine frame: tip (0, 0, -72 mm), alpha = beta = 0.
HOME_POSE = (0.0, 0.0, -0.072, 0.0, 0.0)
#: Bytes of text lexed at a time (whole lines). Measured best (benchmarks/bench_reader.py): large
#: enough to amortize numpy's per-call cost (~300 us a chunk), small enough that the chunk's
#: temporary arrays (~30 bytes per byte of text) stay in cache and are reused by the allocator.
CHUNK_BYTES = 1 << 18


class MoveKind(IntEnum):
    """Kind of a program row."""

    RAPID = 0  #: G00
    LINE = 1  #: G01
    ARC_CW = 2  #: G02, clockwise seen from the +normal of the plane
    ARC_CCW = 3  #: G03
    DWELL = 4  #: G04 P.., M00 and M01 (dwell_s = 0: a stop whose length the operator decides)


@dataclass(frozen=True)
class Program:
    """A part program as columns; one row per move or dwell, in program order.

    Poses are in the MACHINE frame (machine = program + origin): x, y, z of the tool tip [m],
    alpha, beta [rad] (A and B words, degrees in the program).

    Attributes:
        source: file name as given, for messages.
        kind: (N,) int8, :class:`MoveKind`.
        line: (N,) int64, 1-based source line of the block.
        end: (N, 5) float64, target pose.
        start: (5,) float64, pose before the first row (the start pose given to the reader).
            The start of row i is ``end[i - 1]`` (``start`` for row 0).
        feed_m_s: (N,) float64, programmed feed as a tool-tip speed [m/s]; NaN for RAPID and
            DWELL rows. Exception, as in LinuxCNC: a LINE that moves only A/B (no x, y, z
            change) reads F as degrees per minute, and its entry is that angular speed in
            **rad/s** (:func:`rotary_only_moves` tells which rows these are).
        exact_stop: (N,) bool, G61 or G61.1 active (rest-to-rest); False under G64 (default).
        tolerance_m: (N,) float64, G64 P path tolerance [m]; NaN where G64 had no P (or P0)
            and under G61.
        centre: (N, 3) float64, arc centre [m]; its coordinate along the plane normal is the
            start's. NaN rows for non-arcs. Radii at start and end agree within the tolerance
            of ``docs/gcode.md``.
        plane: (N,) int8, 17, 18 or 19: the active plane (G17 XY, G18 ZX, G19 YZ), every row.
        turns: (N,) int16, arcs: number of turns (P word, default 1); 0 otherwise. An arc whose
            end equals its start in the plane is a full circle; see :func:`arc_sweep_rad`.
            A helix: the normal coordinate (and A, B) change linearly along the arc.
        dwell_s: (N,) float64, DWELL rows: G04 P seconds (0 for M00/M01); 0 otherwise.
        tool_length_m: (N,) float64, tool length from the tool table after T.. M06 (or
            G43 H..) [m]; NaN = the machine's default tool length.
        units: "mm" or "inch", the last active (G21/G20).
    """

    source: str
    kind: np.ndarray
    line: np.ndarray
    end: np.ndarray
    start: np.ndarray
    feed_m_s: np.ndarray
    exact_stop: np.ndarray
    tolerance_m: np.ndarray
    centre: np.ndarray
    plane: np.ndarray
    turns: np.ndarray
    dwell_s: np.ndarray
    tool_length_m: np.ndarray
    units: str

    def __len__(self) -> int:
        return len(self.kind)

    @property
    def starts(self) -> np.ndarray:
        """(N, 5) pose at the start of every row."""
        return np.vstack([self.start[None, :], self.end[:-1]]) if len(self) else np.zeros((0, 5))


def read_program(
    source,
    *,
    name: str | None = None,
    start_pose=HOME_POSE,
    origin_m=(0.0, 0.0, 0.0),
    tool_table_m: Mapping[int, float] | None = None,
) -> Program:
    """Read a G-code program.

    source: a path (str or Path), or the program text itself (str or bytes) when ``name`` is
        given; ``name`` is then used in messages (a Path with a name is read as a file).
    start_pose: (5,) pose in the machine frame [m, rad] before the first block; axes that the
        first moves do not program keep these values.
    origin_m: (3,) program zero in the machine frame [m]: machine = program + origin.
    tool_table_m: tool number -> tool length [m], used by T.. M06 and G43 H..; None or empty:
        every tool has the machine's default length (NaN in ``tool_length_m``).

    Raises GCodeError (``FILE:LINE:COL: message``) for the first problem in line order.
    Nothing after M02, M30 or a closing ``%`` is read.
    """
    return _read(source, name=name, start_pose=start_pose, origin_m=origin_m,
                 tool_table_m=tool_table_m, exact_only=False)


def _read(source, *, name, start_pose, origin_m, tool_table_m, exact_only: bool) -> Program:
    """read_program; ``exact_only`` sends every line through the exact interpreter (tests)."""
    start = np.asarray(start_pose, dtype=np.float64).reshape(-1)
    origin = np.asarray(origin_m, dtype=np.float64).reshape(-1)
    if start.shape != (5,) or origin.shape != (3,):
        raise ValueError("start_pose must have 5 values and origin_m 3")
    if name is None:
        file = os.fspath(source)
        chunks = _file_chunks(Path(file))
    elif isinstance(source, os.PathLike):
        file = str(name)
        chunks = _file_chunks(Path(source))
    else:
        file = str(name)
        # surrogatepass: a str with lone surrogates (text decoded with surrogateescape) becomes
        # bytes that are not UTF-8, read like such bytes in a file (an error, or part of a comment)
        data = source.encode("utf-8", "surrogatepass") if isinstance(source, str) else bytes(source)
        chunks = _text_chunks(data)
    interp = gi.Interpreter(file, start, origin, tool_table_m)
    parts = []
    line_base = 0
    for raw in chunks:
        cols, nlines = _read_chunk(raw, line_base, interp, file, origin, exact_only)
        parts.append(cols)
        line_base += nlines
        if interp.st.ended:
            break
    st = interp.st
    if st.percent_line is not None and not st.ended:
        raise GCodeError("the program starts with '%' here but has no closing '%' (or M02/M30)",
                         file=file, line=st.percent_line, column=1)
    cols = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]} if parts else \
        gi.finish_rows(gi.RowSink().take(), start, origin)[0]
    return Program(source=file, start=start, units="inch" if st.units == 200 else "mm", **cols)


def _file_chunks(path: Path) -> Iterator[bytes]:
    """Whole lines of a file, about CHUNK_BYTES at a time, each ending with a newline."""
    with open(path, "rb") as fh:
        cr_only = _cr_only(fh.read(CR_PROBE_BYTES + 3).removeprefix(b"\xef\xbb\xbf")[:CR_PROBE_BYTES])
        fh.seek(0)
        carry: list[bytes] = []  # the start of a line longer than a block (joined once: linear)
        first = True
        while True:
            block = fh.read(max(CHUNK_BYTES, 3) if first else CHUNK_BYTES)  # the whole BOM, if any
            if not block:
                if any(carry):
                    yield b"".join(carry) + b"\n"
                return
            if first:
                block = block.removeprefix(b"\xef\xbb\xbf")  # UTF-8 byte order mark
                first = False
            if cr_only:
                block = block.replace(b"\r", b"\n")
            cut = block.rfind(b"\n")
            if cut < 0:
                carry.append(block)
                continue
            yield b"".join(carry) + block[:cut + 1]
            carry = [block[cut + 1:]]


#: A file with CRs and no LF in this many first bytes (after a byte order mark) has CR line ends.
CR_PROBE_BYTES = 65536


def _cr_only(head: bytes) -> bool:
    """A file whose lines end with CR alone (classic Mac OS): CRs and no LF in its head."""
    return b"\n" not in head and b"\r" in head


def _text_chunks(data: bytes) -> Iterator[bytes]:
    """Like _file_chunks, for text already in memory."""
    data = data.removeprefix(b"\xef\xbb\xbf")
    if _cr_only(data[:CR_PROBE_BYTES]):
        data = data.replace(b"\r", b"\n")
    pos = 0
    while pos < len(data):
        cut = data.rfind(b"\n", pos, pos + CHUNK_BYTES)
        if cut < 0:
            cut = data.find(b"\n", pos + CHUNK_BYTES)
        if cut < 0:
            yield data[pos:] + b"\n"
            return
        yield data[pos:cut + 1]
        pos = cut + 1


_TABLE_COL = {c: i for i, c in enumerate(FAST_LETTERS)}


def _table_words(words: list[Word], i: int, cells: list) -> bool:
    """Queue (column, line, value) cells for the words of an exactly lexed line i when the fast
    path can take them (the rules of lex_chunk); return False (nothing queued) otherwise."""
    cols: dict[int, float] = {}
    for k, w in enumerate(words):
        if w.letter == "G":
            code = gi.gcode10(w.value)
            col = FAST_G.get(code) if code is not None else None
            value = float(code) if code is not None else 0.0
        else:
            col = _TABLE_COL.get(w.letter)
            value = w.value
            if w.letter == "N" and k:
                return False
        if col is None or col in cols:
            return False
        cols[col] = value
    cells.extend((col, i, value) for col, value in cols.items())
    return True


def _read_chunk(raw: bytes, line_base: int, interp: gi.Interpreter, file: str,
                origin: np.ndarray, exact_only: bool) -> tuple[dict, int]:
    """Read one chunk of whole lines; return its finished columns and its number of lines."""
    ct = lex_chunk(raw)
    if exact_only:
        ct.slow[:] = True
        ct.table[:] = np.nan
    nl: list[np.ndarray] = []

    def text(i: int) -> str:
        if not nl:
            nl.append(np.flatnonzero(np.frombuffer(raw, np.uint8) == 10))
        a = int(nl[0][i - 1]) + 1 if i else 0
        return raw[a:int(nl[0][i])].decode("utf-8", errors="replace")

    special: dict[int, list[Word] | None] = {}
    pending: GCodeError | None = None
    limit = ct.nlines
    cells: list[tuple[int, int, float]] = []
    for i in np.flatnonzero(ct.slow).tolist():
        try:
            kind, words = lex_line(text(i), file=file, line=line_base + i + 1)
        except GCodeError as e:
            pending, limit = e, i
            break
        if kind == LINE_PERCENT:
            special[i] = None
        elif kind == LINE_WORDS and words and (exact_only or not _table_words(words, i, cells)):
            special[i] = words
    if cells:
        c, r, v = zip(*cells)
        ct.table[list(c), list(r)] = v

    st = interp.st
    prev_end = st.pos.copy()
    try:
        i = 0
        for s in sorted(special) + [limit]:
            while i < s and not exact_only:
                q = interp.fast_run(ct.table, i, s, line_base)
                if q is None:
                    break
                interp.block(lex_line(text(q), file=file, line=line_base + q + 1)[1],
                             line_base + q + 1)
                i = q + 1
                if st.ended:
                    break
            if st.ended or s >= limit:
                break
            if special[s] is None:
                interp.percent(line_base + s + 1)
            else:
                interp.block(special[s], line_base + s + 1)
            i = s + 1
            if st.ended:
                break
    except GCodeError as e:
        pending = e
    if st.ended:
        pending = None  # an error after M02/M30 or the closing '%' is not read
    cols, failure = gi.finish_rows(interp.rows.take(), prev_end, origin)
    if failure is not None:
        words = lex_line(text(failure.line - line_base - 1), file=file, line=failure.line)[1]
        col = next((w.column for w in words if w.letter in failure.letter), 1)
        raise GCodeError(failure.message, file=file, line=failure.line, column=col)
    if pending is not None:
        raise pending
    return cols, ct.nlines


def rotary_only_moves(program: Program) -> np.ndarray:
    """(N,) bool: LINE rows that move only A/B; their ``feed_m_s`` entry is in rad/s."""
    s = program.starts
    e = program.end
    return ((program.kind == MoveKind.LINE) & (e[:, :3] == s[:, :3]).all(axis=1)
            & (e[:, 3:] != s[:, 3:]).any(axis=1))


def arc_sweep_rad(program: Program) -> np.ndarray:
    """(N,) swept angle of every arc [rad], > 0; NaN for other rows.

    The angle from start to end about the centre in the programmed direction, in (0, 2 pi]
    (2 pi when end equals start in the plane within 1 nm: a full circle), plus 2 pi (turns - 1).
    """
    sweep = np.full(len(program), np.nan)
    s, e, c = program.starts, program.end, program.centre
    for pl, (p, q, _) in gi.PLANE_AXES.items():
        sel = np.flatnonzero(((program.kind == MoveKind.ARC_CW) | (program.kind == MoveKind.ARC_CCW))
                             & (program.plane == pl))
        if not sel.size:
            continue
        a0 = np.arctan2(s[sel, q] - c[sel, q], s[sel, p] - c[sel, p])
        a1 = np.arctan2(e[sel, q] - c[sel, q], e[sel, p] - c[sel, p])
        ccw = program.kind[sel] == MoveKind.ARC_CCW
        th = np.mod(np.where(ccw, a1 - a0, a0 - a1), 2 * math.pi)
        full = np.hypot(e[sel, p] - s[sel, p], e[sel, q] - s[sel, q]) < gi.ARC_CHORD_MIN_M
        th = np.where(full | (th == 0), 2 * math.pi, th)
        sweep[sel] = th + 2 * math.pi * (program.turns[sel] - 1)
    return sweep


def program_stats(program: Program) -> dict:
    """Summary of a program, as plain JSON-able Python values.

    Keys: ``source``, ``units``, ``moves`` (count by kind name and ``total``), ``path_length_m``,
    ``feed_length_m`` and ``rapid_length_m`` (arcs and helices at their true length),
    ``tip_min_m``/``tip_max_m`` ([x, y, z], start pose and arc extremes included),
    ``orientation_min_rad``/``orientation_max_rad`` ([alpha, beta]), ``feeds_m_s`` (sorted
    distinct tip feeds), ``angular_feeds_rad_s`` (rotary-only moves), ``dwell_s`` (total).

    >>> st = program_stats(read_program("G01 X10 F600\\nG02 X10 I-10\\n", name="c.ngc",
    ...                                 start_pose=(0, 0, 0, 0, 0)))
    >>> st["moves"]["arc_cw"], round(st["path_length_m"], 6), [round(v, 4) for v in st["tip_min_m"]]
    (1, 0.072832, [-0.01, -0.01, 0.0])
    """
    k = program.kind
    s, e = program.starts, program.end
    n = len(program)
    length = np.zeros(n)
    lin = (k == MoveKind.RAPID) | (k == MoveKind.LINE)
    length[lin] = np.linalg.norm(e[lin, :3] - s[lin, :3], axis=1)
    sweep = arc_sweep_rad(program)
    pts = [program.start[None, :3], e[:, :3]]
    for pl, (p, q, nrm) in gi.PLANE_AXES.items():
        sel = np.flatnonzero(~np.isnan(sweep) & (program.plane == pl))
        if not sel.size:
            continue
        c = program.centre[sel]
        r0 = np.hypot(s[sel, p] - c[:, p], s[sel, q] - c[:, q])
        r1 = np.hypot(e[sel, p] - c[:, p], e[sel, q] - c[:, q])
        th = sweep[sel]
        length[sel] = np.hypot(0.5 * (r0 + r1) * th, e[sel, nrm] - s[sel, nrm])
        # axis-aligned extremes of the arcs for the bounding box
        a0 = np.arctan2(s[sel, q] - c[:, q], s[sel, p] - c[:, p])
        ccw = k[sel] == MoveKind.ARC_CCW
        for phi in (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi):
            reach = np.mod(np.where(ccw, phi - a0, a0 - phi), 2 * math.pi)
            on = reach <= th
            if on.any():
                frac = reach[on] / th[on]
                r = r0[on] + (r1[on] - r0[on]) * frac
                pt = s[sel[on], :3].copy()
                pt[:, p] = c[on, p] + r * math.cos(phi)
                pt[:, q] = c[on, q] + r * math.sin(phi)
                pts.append(pt)
    allpts = np.vstack(pts)
    ori = np.vstack([program.start[None, 3:], e[:, 3:]])
    rot = rotary_only_moves(program)
    feed_rows = ((k == MoveKind.LINE) | (k == MoveKind.ARC_CW) | (k == MoveKind.ARC_CCW))
    moves = {m.name.lower(): int((k == m).sum()) for m in MoveKind}
    moves["total"] = n
    return {
        "source": program.source,
        "units": program.units,
        "moves": moves,
        "path_length_m": float(length.sum()),
        "feed_length_m": float(length[feed_rows].sum()),
        "rapid_length_m": float(length[k == MoveKind.RAPID].sum()),
        "tip_min_m": allpts.min(axis=0).tolist(),
        "tip_max_m": allpts.max(axis=0).tolist(),
        "orientation_min_rad": ori.min(axis=0).tolist(),
        "orientation_max_rad": ori.max(axis=0).tolist(),
        "feeds_m_s": np.unique(program.feed_m_s[feed_rows & ~rot]).tolist(),
        "angular_feeds_rad_s": np.unique(program.feed_m_s[rot]).tolist(),
        "dwell_s": float(program.dwell_s.sum()),
    }
