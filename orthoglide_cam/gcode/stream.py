"""A plain program streamed from its file: read once block by block to check it, then read again
into the path builder, never held whole (the whole program costs about 120 bytes a row).

:class:`ProgramStream` is what a run is given instead of a :class:`~.program.Program` for a
regular file. Its first reading, :meth:`ProgramStream.blocks`, yields the program in blocks of
rows (each a Program whose start is the end of the row before) for the checks made before any
planning; the reader's errors are those of :func:`~.reader.read_program`, at the same place.
It keeps only the columns the path builder looks at as a whole (kind, exact stop, great circle:
3 bytes a row). Then :meth:`ProgramStream.program` is a :class:`StreamedProgram`: those
columns, the program's scalars, and the other columns read again from the file as the builder
asks for their rows in order, a bounded window of them held (plus the dwells' rows and a few
others it asks for out of order).

A program that needs the RS274/NGC language (loops and subroutines jump backwards) or cutter
compensation (applied on the whole program) is read whole instead, when the first reading
finds out: :meth:`~ProgramStream.blocks` then raises :class:`ReadWhole` (the blocks it gave
are void: iterate again, over the whole program's), and :meth:`~ProgramStream.program` is that
Program. A file that changes between the two readings is an InputError naming it.
"""

from __future__ import annotations

import collections
import dataclasses
import os
from pathlib import Path
from typing import Iterator

import numpy as np

from ..errors import InputError
from .assemble import program_of
from .interpreter import Interpreter
from .lexer import LanguageNeeded
from .program import PROGRAM_SCALARS, MoveKind, Program
from .reader import CHUNK_BYTES, file_chunks, plain_parts, read_program
from .source import poses

__all__ = ["ProgramStream", "StreamedProgram", "ReadWhole", "program_rows", "program_blocks", "WHOLE_COLUMNS"]

#: The columns a :class:`StreamedProgram` holds whole (the path builder reads them as arrays).
WHOLE_COLUMNS = ("kind", "exact_stop", "great_circle")
#: The columns of a Program, in their order.
COLUMNS = tuple(f.name for f in dataclasses.fields(Program) if f.name not in PROGRAM_SCALARS)


class ReadWhole(Exception):
    """Raised by :meth:`ProgramStream.blocks` once it has read the program whole (it needs the
    language or cutter compensation): the blocks yielded before are void; iterate again."""


class _NeedsWhole(Exception):
    pass


def program_rows(program, a: int, b: int) -> Program:
    """Rows a..b of a program as a program (views: no copy), starting where row a starts."""
    cols = {name: getattr(program, name)[a:b] for name in COLUMNS}
    start = program.end[a - 1] if a > 0 else program.start
    return dataclasses.replace(program, start=np.asarray(start), **cols)


def program_blocks(program: Program, rows: int) -> Iterator[Program]:
    """The program in blocks of ``rows`` rows (the last one fewer), each from where the last ended."""
    for a in range(0, len(program), rows):
        yield program_rows(program, a, min(a + rows, len(program)))


def _joined(pieces: list[Program]) -> Program:
    if len(pieces) == 1:
        return pieces[0]
    cols = {name: np.concatenate([getattr(p, name) for p in pieces]) for name in COLUMNS}
    return dataclasses.replace(pieces[-1], start=pieces[0].start, **cols)


class ProgramStream:
    """A regular G-code file to be read twice, never whole (see the module docstring); the
    arguments are :func:`~.reader.read_program`'s."""

    def __init__(self, path, *, name: str | None = None, start_pose, origin_m, tool_table_m=None,
                 dialect, subroutine_path=(), max_blocks: int, chunk_bytes: int = CHUNK_BYTES, note: str | None = None):
        self.note = () if note is None else (note,)  #: a warning added to the program's (--origin auto's)
        self.path = Path(path)
        self.source = os.fspath(path) if name is None else str(name)
        self.start, self.origin = poses(start_pose, origin_m)
        self.tools, self.dialect, self.chunk_bytes = tool_table_m, dialect, chunk_bytes
        self.language = {"subroutine_path": tuple(subroutine_path), "max_blocks": max_blocks}
        self.whole: Program | None = None  #: the program, when it had to be read whole
        self.tail: Program | None = None  #: after the first reading: no rows, the program's scalars
        self.columns: dict[str, np.ndarray] = {}  #: after the first reading: WHOLE_COLUMNS
        self._stat: tuple | None = None

    def blocks(self, rows: int) -> Iterator[Program]:
        """The first reading: the program in blocks of ``rows`` rows, in order (ReadWhole if it
        has to be read whole; the whole program's blocks from then on)."""
        if self.whole is not None:
            yield from program_blocks(self.whole, rows)
            return
        whole_cols: dict[str, list[np.ndarray]] = {k: [] for k in WHOLE_COLUMNS}
        pending: list[Program] = []
        held = 0
        try:
            for piece in self._pieces(check=False):
                for k in WHOLE_COLUMNS:
                    whole_cols[k].append(getattr(piece, k))
                pending.append(piece)
                held += len(piece)
                while held >= rows:
                    joined = _joined(pending)
                    yield program_rows(joined, 0, rows)
                    held -= rows
                    pending = [program_rows(joined, rows, rows + held)] if held else []
        except (LanguageNeeded, _NeedsWhole):
            self.whole = read_program(self.path, name=self.source, start_pose=self.start, origin_m=self.origin,
                                      tool_table_m=self.tools, dialect=self.dialect, chunk_bytes=self.chunk_bytes,
                                      **self.language)
            self.whole = dataclasses.replace(self.whole, warnings=(*self.whole.warnings, *self.note))
            raise ReadWhole from None
        if held:
            yield _joined(pending)
        self.columns = {k: np.concatenate(v) if v else getattr(self.tail, k) for k, v in whole_cols.items()}

    def program(self, keep_rows: int) -> Program | StreamedProgram:
        """After :meth:`blocks`: the program for the path builder, holding about ``keep_rows``
        rows of it at a time (it asks for rows at most that far behind the last it asked for)."""
        if self.whole is not None:
            return self.whole
        if self.tail is None:
            raise RuntimeError("ProgramStream.program() before its first reading (blocks())")
        return StreamedProgram(self, keep_rows)

    def _pieces(self, check: bool) -> Iterator[Program]:
        """The program's rows, a chunk of text at a time (a Program each, none empty); with
        ``check``, the file must be the one first read (an InputError if it changed)."""
        return (p for (p,) in self._read(check, (self.origin,)))

    def paired_blocks(self, other_origin_m, rows: int) -> Iterator[tuple[Program, Program]]:
        """One reading of the text, two interpreters: the program's blocks of ``rows`` rows at
        its origin and at ``other_origin_m``, side by side (``--origin auto``'s two readings).
        LanguageNeeded, or ReadWhole for cutter compensation, when it cannot be read so."""
        pending: list[tuple[Program, Program]] = []
        held = 0
        try:
            for pair in self._read(False, (self.origin, poses(self.start, other_origin_m)[1])):
                pending.append(pair)
                held += len(pair[0])
                while held >= rows:
                    joined = [_joined([pr[i] for pr in pending]) for i in (0, 1)]
                    yield tuple(program_rows(j, 0, rows) for j in joined)
                    held -= rows
                    pending = [tuple(program_rows(j, rows, rows + held) for j in joined)] if held else []
        except _NeedsWhole:
            raise ReadWhole from None
        if held:
            yield tuple(_joined([pr[i] for pr in pending]) for i in (0, 1))

    def _read(self, check: bool, origins) -> Iterator[tuple[Program, ...]]:
        """One reading of the file, an interpreter for each origin: their pieces, chunk by chunk."""
        interps = [Interpreter(self.source, self.start, o, self.tools, self.dialect) for o in origins]
        prev = [self.start] * len(origins)
        fast = self.dialect.posted_for is None
        try:
            fh = open(self.path, "rb")
        except OSError:
            if check:  # gone since the first reading
                raise self.changed() from None
            raise
        with fh:
            st = os.fstat(fh.fileno())
            stat = (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
            if check and stat != self._stat:
                raise self.changed()
            self._stat = stat
            lines = 0
            texts = in_step(file_chunks(fh, self.chunk_bytes), len(origins))
            for parts in zip(*(plain_parts(t, i, fast) for t, i in zip(texts, interps))):
                lines = parts[0][1]
                if any("comp_side" in cols and cols["comp_side"].any() for cols, _ in parts):
                    raise _NeedsWhole
                if len(parts[0][0]["kind"]):
                    pieces = tuple(program_of(i, [cols], self.source, p, o, lines=lines)
                                   for i, (cols, _), p, o in zip(interps, parts, prev, origins))
                    prev = [p.end[-1] for p in pieces]
                    yield pieces
        if not check:
            tail = program_of(interps[0], [], self.source, self.start, self.origin, lines=lines)
            self.tail = dataclasses.replace(tail, warnings=(*tail.warnings, *self.note))

    def changed(self) -> InputError:
        return InputError("the program changed while it was read (read twice: once to check it, then to plan it)",
                          file=self.source)


def in_step(source: Iterator, n: int) -> list[Iterator]:
    """``n`` iterators over ``source``'s items, for consumers that take them in step (``zip``):
    an item is held only until every one of them has taken it. (``itertools.tee`` holds its
    items in links of 57, each link until every iterator has left it: 57 chunks of text, 15 MB,
    even for one iterator.)"""
    if n == 1:
        return [iter(source)]
    source = iter(source)
    held: collections.deque = collections.deque()  # items taken by some but not all
    base = [0]  # the index of held[0]
    taken = [0] * n  # items each iterator has taken

    def one(k: int) -> Iterator:
        while True:
            i = taken[k]
            if i - base[0] == len(held):
                try:
                    held.append(next(source))
                except StopIteration:
                    return
            item = held[i - base[0]]
            taken[k] = i + 1
            while held and min(taken) > base[0]:
                held.popleft()
                base[0] += 1
            yield item
            del item

    return [one(k) for k in range(n)]


class StreamedProgram:
    """A program as the path builder reads it (:meth:`ProgramStream.program`): its scalars and
    :data:`WHOLE_COLUMNS` as a Program has them; every other column indexable by a row or an
    array of rows (not sliced), read from the file as the rows are asked for."""

    def __init__(self, stream: ProgramStream, keep_rows: int):
        tail = stream.tail
        for name in PROGRAM_SCALARS:
            setattr(self, name, getattr(tail, name))
        self.start = stream.start
        for name in WHOLE_COLUMNS:
            setattr(self, name, stream.columns[name])
        kind = self.kind
        motion = np.flatnonzero(kind != MoveKind.DWELL)
        pinned = np.flatnonzero(kind == MoveKind.DWELL)  # rows it may ask for long after
        if len(kind):
            pinned = np.union1d(pinned, [0, len(kind) - 1, *(motion[[0, -1]] if motion.size else ())])
        rows = _Rows(stream, kind, int(keep_rows), pinned.astype(np.int64))
        for name in COLUMNS:
            if name not in WHOLE_COLUMNS:
                setattr(self, name, _Column(rows, name))

    def __len__(self) -> int:
        return len(self.kind)


class _Column:
    def __init__(self, rows: "_Rows", name: str):
        self.rows, self.name = rows, name

    def __getitem__(self, idx):
        return self.rows.get(self.name, idx)


class _Rows:
    """The rows [lo, hi) of the second reading held, and the pinned rows' values once read."""

    def __init__(self, stream: ProgramStream, kind: np.ndarray, keep: int, pinned: np.ndarray):
        self.stream, self.kind, self.keep, self.n = stream, kind, keep, len(kind)
        self.pieces = stream._pieces(check=True)
        self.lo = self.hi = self.top = 0
        self.names = [c for c in COLUMNS if c not in WHOLE_COLUMNS]
        self.held: dict[str, np.ndarray] | None = None
        self.pinned, self.pin_count, self.pin_values = pinned, 0, None

    def get(self, name: str, idx):
        i = np.asarray(idx)
        if i.dtype.kind not in "iu":
            raise TypeError(f"a streamed program's {name} is indexed by rows (ints), not {idx!r}")
        flat = i.reshape(-1).astype(np.int64)
        flat = np.where(flat < 0, flat + self.n, flat)
        if flat.size and (flat.min() < 0 or flat.max() >= self.n):
            raise IndexError(f"row out of range of a program of {self.n} rows")
        if (flat.size and flat.max() >= self.hi) or self.held is None:
            self._pull(int(flat.max()) if flat.size else 0)
        col = self.held[name]
        inside = flat >= self.lo
        if inside.all():
            out = col[flat - self.lo]
        else:
            out = np.empty((flat.size, *col.shape[1:]), col.dtype)
            out[inside] = col[flat[inside] - self.lo]
            out[~inside] = self._pinned(name, flat[~inside])
        return out[0] if i.ndim == 0 else out.reshape(i.shape + col.shape[1:])

    def _pinned(self, name: str, rows: np.ndarray) -> np.ndarray:
        pos = np.searchsorted(self.pinned, rows)
        ok = (pos < self.pin_count) & (self.pinned[np.minimum(pos, self.pinned.size - 1)] == rows)
        if not ok.all():
            raise RuntimeError(f"row {int(rows[~ok][0])} of a streamed program is no longer held "
                               f"(rows {self.lo}..{self.hi - 1} are; asked for more than {self.keep} rows back)")
        return self.pin_values[name][pos]

    def _pull(self, top: int) -> None:
        """Read on until row ``top`` is held, dropping the rows more than ``keep`` behind it."""
        self.top = max(self.top, top)
        parts: dict[str, list[np.ndarray]] = {k: [] for k in self.names}
        cut = max(self.lo, self.top - self.keep)
        if self.held is not None and cut < self.hi:
            for k in self.names:
                parts[k].append(self.held[k][cut - self.lo:])
        hi = self.hi
        while hi <= top:
            piece = next(self.pieces, None)
            if piece is None or hi + len(piece) > self.n \
                    or not np.array_equal(piece.kind, self.kind[hi:hi + len(piece)]):
                raise self.stream.changed()
            self._pin(piece, hi)
            for k in self.names:
                parts[k].append(getattr(piece, k))
            hi += len(piece)
        if hi == self.n:
            self.pieces.close()
        self.held = {k: np.concatenate(v) if len(v) > 1 else v[0] for k, v in parts.items()}
        self.lo, self.hi = hi - self.held[self.names[0]].shape[0], hi

    def _pin(self, piece: Program, a: int) -> None:
        """Keep the values of the pinned rows of a piece (rows a.. of the program)."""
        if self.pin_values is None:
            self.pin_values = {k: np.empty((self.pinned.size, *getattr(piece, k).shape[1:]), getattr(piece, k).dtype)
                               for k in self.names}
        b = self.pin_count + int(np.searchsorted(self.pinned[self.pin_count:], a + len(piece)))
        if b > self.pin_count:
            local = self.pinned[self.pin_count:b] - a
            for k in self.names:
                self.pin_values[k][self.pin_count:b] = getattr(piece, k)[local]
            self.pin_count = b
