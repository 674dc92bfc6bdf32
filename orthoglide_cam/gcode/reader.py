"""Reading a program: its text in chunks of whole lines, each lexed at once
(:func:`~.lexer.lex_chunk`), runs of ordinary lines interpreted at once (:func:`~.fast.fast_run`),
the others one at a time (:class:`~.interpreter.Interpreter`), and the chunk's rows completed
(:func:`~.arcs.finish_rows`) into the columns of a :class:`~.program.Program`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Iterator, Mapping

import numpy as np

from ..errors import GCodeError
from .arcs import finish_rows
from .dialect import DEFAULT_DIALECT, Dialect
from .fast import fast_run
from .assemble import program_of
from .interpreter import Interpreter
from .lexer import LINE_NAME, LanguageNeeded, LINE_PERCENT, LINE_WORDS, ChunkTable, Word, lex_chunk, lex_line, table_words
from .ngc import MAX_BLOCKS, read_ngc
from .program import HOME_POSE, Program
from .source import poses, resolve, text_bytes

#: Bytes of text lexed at a time (whole lines). Measured best (benchmarks/bench_reader.py): large
#: enough to amortize numpy's per-call cost (~300 us a chunk), small enough that the chunk's
#: temporary arrays (~30 bytes per byte of text) stay in cache and are reused by the allocator.
CHUNK_BYTES = 1 << 18
#: A file with CRs and no LF in this many first bytes (after a byte order mark) has CR line ends.
CR_PROBE_BYTES = 65536
#: The longest line read [bytes, without its LF; a CR of a CR LF counts]: a longer one (a file with no line ends, a
#: device such as /dev/zero) is refused at its first column, having held at most this plus a chunk.
MAX_LINE_BYTES = 1 << 20


class _BadLine(Exception):
    """Raised by the chunk readers after every line before the bad one was yielded: the bad line
    is the next one; ``column`` (1-based) and ``message`` say what is wrong with it."""

    def __init__(self, message: str, column: int = 1) -> None:
        super().__init__(message)
        self.message, self.column = message, column


#: A CR followed by neither LF nor another CR: inside a line (CR LF and CR CR LF are line ends).
_LONE_CR = re.compile(rb"\r(?=[^\r\n])")


def _too_long() -> _BadLine:
    return _BadLine(f"line longer than {MAX_LINE_BYTES} bytes (the longest line read; is this a G-code program?)")


def read_program(
    source,
    *,
    name: str | None = None,
    start_pose=HOME_POSE,
    origin_m=(0.0, 0.0, 0.0),
    tool_table_m: Mapping[int, float] | None = None,
    fast: bool = True,
    chunk_bytes: int = CHUNK_BYTES,
    dialect: Dialect = DEFAULT_DIALECT,
    subroutine_path=(),
    max_blocks: int = MAX_BLOCKS,
) -> Program:
    """Read a G-code program.

    source: a path (str or Path), or the program text itself (str or bytes) when ``name`` is
        given; ``name`` is then used in messages (a Path with a name is read as a file).
    start_pose: (5,) pose in the machine frame [m, rad] before the first block; axes that the
        first moves do not program keep these values.
    origin_m: (3,) program zero in the machine frame [m]: the G54 work offset (machine = program
        + origin under G54), unless the dialect gives G54.
    tool_table_m: tool number -> tool length [m], used by T.. M06 and G43 H..; None or empty:
        every tool has the machine's default length (NaN in ``tool_length_m``).
    fast: True (default): runs of ordinary lines are lexed and interpreted at once with numpy;
        False: every line goes through the exact lexer and interpreter, one at a time (much
        slower; the same program or the same error, which the tests check).
    chunk_bytes: bytes of text read and lexed at a time, in whole lines (a line longer than
        this makes its chunk longer); the result does not depend on it.
    dialect: what the machine file says about reading programs (:class:`~.dialect.Dialect`):
        the default unit, work offsets, G28/G30 positions, M codes, tool radii, wrist reach.
    subroutine_path, max_blocks: for a program that uses the RS274/NGC language (parameters,
        expressions, O-words, M98), which is read by :func:`~.ngc.read_ngc` instead: the
        folders where ``o<name> call`` finds ``name.ngc``, and the number of blocks executed
        after which a program is stopped as endless (docs/gcode-language.md).

    A plain program is read in chunks on the fast path; at the first line that needs the
    language the program is read again, whole, by the language's reader (a FIFO's text read so
    far is kept for it).

    A line longer than :data:`MAX_LINE_BYTES` is an error at its first column, found while
    holding no more than about that much of it; a carriage return inside a line (not part of
    the line end, in a file whose lines end with LF) is an error at its column, never a blank
    that would join two blocks. A FIFO or a device is read as a file, in the same chunks.

    Raises GCodeError (``FILE:LINE:COL: message``) for the first problem in line order.
    Nothing after M02, M30 or a closing ``%`` is read.
    """
    start, origin = poses(start_pose, origin_m)
    if chunk_bytes < 1:
        raise ValueError("chunk_bytes must be at least 1")
    if dialect.posted_for is not None:
        fast = False  # a re-posted program: every block through the exact interpreter
    file, path = resolve(source, name)
    data = text_bytes(source) if path is None else b""
    kept: list[bytes] | None = None  # the text read of a FIFO or a device, for the language's reader
    if path is None:
        chunks = _text_chunks(data, chunk_bytes)
    else:
        chunks = _file_chunks(path, chunk_bytes)
        if not path.is_file():
            kept = []
            chunks = _keeping(chunks, kept)
    try:
        return _read_plain(chunks, file, start, origin, tool_table_m, dialect, fast)
    except LanguageNeeded:
        pass
    if kept is not None:  # read once: what was read, and the rest, in the same chunks
        try:
            for _ in chunks:
                pass
        except _BadLine as e:
            line = sum(k.count(b"\n") for k in kept) + 1
            raise GCodeError(e.message, file=file, line=line, column=e.column) from None
        return read_ngc(b"".join(kept), name=file, start_pose=start, origin_m=origin, tool_table_m=tool_table_m,
                        dialect=dialect, subroutine_path=subroutine_path, max_blocks=max_blocks, fast=fast)
    return read_ngc(data if path is None else path, name=file, start_pose=start, origin_m=origin,
                    tool_table_m=tool_table_m, dialect=dialect, subroutine_path=subroutine_path,
                    max_blocks=max_blocks, fast=fast)


def _keeping(chunks: Iterator[bytes], kept: list[bytes]) -> Iterator[bytes]:
    for raw in chunks:
        kept.append(raw)
        yield raw


def _read_plain(chunks: Iterator[bytes], file: str, start: np.ndarray, origin: np.ndarray, tool_table_m,
                dialect: Dialect, fast: bool) -> Program:
    """The plain reader: chunks of whole lines, lexed, interpreted and assembled (LanguageNeeded at
    the first line that needs the language)."""
    interp = Interpreter(file, start, origin, tool_table_m, dialect)
    parts = []
    lines = 0
    for cols, lines in plain_parts(chunks, interp, fast):
        parts.append(cols)
    return program_of(interp, parts, file, start, origin, lines=lines)


def plain_parts(chunks: Iterator[bytes], interp: Interpreter, fast: bool) -> Iterator[tuple[dict, int]]:
    """The plain reader chunk by chunk: (the chunk's finished columns, the lines read so far),
    in order; LanguageNeeded at the first line that needs the language, GCodeError at the first
    problem (after the columns of the chunks before it); the closing '%' checked at the end."""
    line_base = 0
    file = interp.file
    try:
        for raw in _checked(chunks):
            cols, nlines = _read_chunk(raw, line_base, interp, fast)
            line_base += nlines
            yield cols, line_base
            if interp.st.ended:
                break
    except _BadLine as e:
        raise GCodeError(e.message, file=file, line=line_base + 1, column=e.column) from None
    st = interp.st
    if st.percent_line is not None and not st.ended:
        raise GCodeError("the program starts with '%' here but has no closing '%' (or M02/M30)",
                         file=file, line=st.percent_line, column=1)


def _file_chunks(path: Path, chunk_bytes: int) -> Iterator[bytes]:
    """Whole lines of a file, about chunk_bytes at a time, each ending with a newline; read once,
    front to back (a FIFO or a device too); _BadLine at a line longer than MAX_LINE_BYTES."""
    with open(path, "rb") as fh:
        yield from file_chunks(fh, chunk_bytes)


def file_chunks(fh, chunk_bytes: int) -> Iterator[bytes]:
    """:func:`_file_chunks` of a file open for reading in binary, from where it is."""
    head = _read_full(fh, CR_PROBE_BYTES + 3).removeprefix(b"\xef\xbb\xbf")  # UTF-8 byte order mark
    cr_only = _cr_only(head[:CR_PROBE_BYTES])
    carry: list[bytes] = []  # the start of a line longer than a block (joined once: linear)
    carried = 0
    block = head
    while True:
        if not block:
            if carried:
                yield b"".join(carry) + b"\n"
            return
        if cr_only:
            block = block.replace(b"\r", b"\n")
        cut = block.rfind(b"\n")
        if cut < 0:
            carry.append(block)
            carried += len(block)
            if carried > MAX_LINE_BYTES:
                raise _too_long()
        else:
            if carried and carried + block.find(b"\n") > MAX_LINE_BYTES:
                raise _too_long()
            yield b"".join(carry) + block[:cut + 1]
            carry = [block[cut + 1:]]
            carried = len(carry[0])
        block = fh.read(chunk_bytes)


def _read_full(fh, n: int) -> bytes:
    """n bytes of fh, fewer only at its end (a FIFO's read may return less)."""
    parts, got = [], 0
    while got < n:
        b = fh.read(n - got)
        if not b:
            break
        parts.append(b)
        got += len(b)
    return b"".join(parts)


def _checked(chunks: Iterator[bytes]) -> Iterator[bytes]:
    """The chunks, cut before their first bad line (a line too long, a carriage return inside a
    line), which is then raised as _BadLine: its lines before it are read first."""
    for raw in chunks:
        bad = _first_bad_line(raw)
        if bad is None:
            yield raw
            continue
        start, err = bad
        if start:
            yield raw[:start]
        raise err


def _first_bad_line(raw: bytes) -> tuple[int, _BadLine] | None:
    """(offset of the line, its error) of the first bad line of a chunk of whole lines, or None.
    Cheap on good chunks: one search for a CR (and, where there is one, one regex scan), nothing
    more unless a chunk is longer than a line may be."""
    found = []
    lone = _LONE_CR.search(raw) if b"\r" in raw else None  # a run of CRs before the LF is a line end
    if lone is not None:
        pos = lone.start()
        start = raw.rfind(b"\n", 0, pos) + 1
        col = len(raw[start:pos].decode("utf-8", errors="replace")) + 1
        found.append((start, _BadLine("carriage return (CR) inside a line: a line ends with LF or CR LF, "
                                      "or the whole file with CR alone", col)))
    if len(raw) > MAX_LINE_BYTES:
        nl = np.flatnonzero(np.frombuffer(raw, np.uint8) == 10)
        starts = np.concatenate([[0], nl[:-1] + 1])
        long_ = np.flatnonzero(nl - starts > MAX_LINE_BYTES)
        if long_.size:
            found.append((int(starts[long_[0]]), _too_long()))
    return min(found, key=lambda f: f[0]) if found else None


def _cr_only(head: bytes) -> bool:
    """A file whose lines end with CR alone (classic Mac OS): CRs and no LF in its head."""
    return b"\n" not in head and b"\r" in head


def _text_chunks(data: bytes, chunk_bytes: int) -> Iterator[bytes]:
    """Like _file_chunks, for text already in memory."""
    data = data.removeprefix(b"\xef\xbb\xbf")
    if _cr_only(data[:CR_PROBE_BYTES]):
        data = data.replace(b"\r", b"\n")
    pos = 0
    while pos < len(data):
        cut = data.rfind(b"\n", pos, pos + chunk_bytes)
        if cut < 0:
            cut = data.find(b"\n", pos + chunk_bytes)
        if cut < 0:
            yield data[pos:] + b"\n"
            return
        yield data[pos:cut + 1]
        pos = cut + 1


class _Lines:
    """The text of the lines of a chunk, by index (the newlines are found on first use)."""

    def __init__(self, raw: bytes) -> None:
        self.raw = raw
        self.newlines: np.ndarray | None = None

    def __getitem__(self, i: int) -> str:
        if self.newlines is None:
            self.newlines = np.flatnonzero(np.frombuffer(self.raw, np.uint8) == 10)
        a = int(self.newlines[i - 1]) + 1 if i else 0
        return self.raw[a:int(self.newlines[i])].decode("utf-8", errors="replace")


def _read_chunk(raw: bytes, line_base: int, interp: Interpreter, fast: bool) -> tuple[dict, int]:
    """Read one chunk of whole lines; return its finished columns and its number of lines.

    line_base: the number of lines before the chunk; fast: see :func:`read_program`.
    """
    ct = lex_chunk(raw)
    if not fast:
        ct.slow[:] = True
        ct.table[:] = np.nan
    lines = _Lines(raw)
    file = interp.file
    special, limit, pending = _lex_slow_lines(ct, lines, file, line_base, fast)
    st = interp.st
    prev_end = st.pos.copy()
    try:
        _interpret(ct, special, limit, lines, interp, line_base, fast)
    except GCodeError as e:
        pending = e
    if st.ended:
        pending = None  # an error after M02/M30 or the closing '%' is not read
    cols, failure = finish_rows(interp.rows.take(), prev_end)
    if failure is not None:
        words = lex_line(lines[failure.line - line_base - 1], file=file, line=failure.line)[1]
        col = next((w.column for w in words if w.letter in failure.letter), 1)
        raise GCodeError(failure.message, file=file, line=failure.line, column=col)
    if pending is not None:
        raise pending
    return cols, ct.nlines


def _lex_slow_lines(ct: ChunkTable, lines: _Lines, file: str, line_base: int, fast: bool):
    """Lex the chunk's slow lines exactly. Those the fast path can take after all go into the
    table; returns (special, limit, pending): the lines for the exact interpreter (index ->
    words, None for a '%' line, or a Word for a program number line), the index of the first
    line that fails to lex (or the number of lines), and its GCodeError (or None)."""
    special: dict[int, list[Word] | Word | None] = {}
    pending: GCodeError | None = None
    limit = ct.nlines
    cells: list[tuple[int, int, float]] = []
    for i in np.flatnonzero(ct.slow).tolist():
        try:
            kind, words = lex_line(lines[i], file=file, line=line_base + i + 1)
        except GCodeError as e:
            pending, limit = e, i
            break
        if kind == LINE_PERCENT:
            special[i] = None
        elif kind == LINE_NAME:
            special[i] = words[0]
        elif kind == LINE_WORDS and words and (not fast or not table_words(words, i, cells)):
            special[i] = words
    if cells:
        c, r, v = zip(*cells)
        ct.table[list(c), list(r)] = v
    return special, limit, pending


def _interpret(ct: ChunkTable, special: dict, limit: int, lines: _Lines, interp: Interpreter,
               line_base: int, fast: bool) -> None:
    """Interpret the chunk's lines up to limit (or the end of the program), in order: runs of
    table lines at once, the special lines (and the lines a run refuses) one at a time."""
    st = interp.st
    i = 0
    for s in sorted(special) + [limit]:
        while i < s and fast:
            q = fast_run(st, interp.rows, ct.table, i, s, line_base)
            if q is None:
                break
            interp.block(lex_line(lines[q], file=interp.file, line=line_base + q + 1)[1],
                         line_base + q + 1)
            i = q + 1
            if st.ended:
                break
        if st.ended or s >= limit:
            break
        if special[s] is None:
            interp.percent(line_base + s + 1)
        elif isinstance(special[s], Word):
            interp.program_number(special[s], line_base + s + 1)
        else:
            interp.block(special[s], line_base + s + 1)
        i = s + 1
        if st.ended:
            break
