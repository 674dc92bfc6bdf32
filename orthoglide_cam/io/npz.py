"""The npz file of a table: its zip layout, and the file assembled column after column from a
:class:`ColumnSpool`.

A zip archive of stored (uncompressed) members, one ``NAME.npy`` per column (``line`` int64) and
``summary_json.npy`` (a 0-d unicode array) when there is a summary. Every member carries the
same date and attributes, and each member's data starts at a multiple of :data:`ALIGN` bytes in
the file (its local header padded with an extra field, as Android's zipalign pads), so that the
same rows give the same bytes and :mod:`.npz_stream` can write the columns in place while they
stream. The zip records are written here (not by :mod:`zipfile`, which reads them back).

>>> lay = NpzLayout(["t_s", "line"], 10, [np.dtype("<f8"), np.dtype("<i8")])
>>> [m.data_at % ALIGN for m in lay.members], lay.members[1].header_at == lay.members[0].end
([0, 0], True)
>>> crc32_combine(zlib.crc32(b"ab"), zlib.crc32(b"cde"), 3) == zlib.crc32(b"abcde")
True
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import BinaryIO

import numpy as np

from ..table import COLUMNS, LINE_COLUMN
from .spool import ColumnSpool
from .summary_json import summary_to_json

__all__ = ["assemble_npz", "ZIP_DATE_TIME", "ALIGN", "NpzLayout", "npy_header", "crc32_combine", "summary_npy",
           "column_dtypes"]

#: The fixed modification time of every npz member (the zip format's epoch), for determinism.
ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
#: Each member's data starts at a multiple of this many bytes (a file system block).
ALIGN = 4096
#: Members of at least this size, and offsets from it on, get zip64 fields (as :mod:`zipfile` does).
ZIP64_AT = 1 << 31
_PAD_ID = 0xD935  # the extra field zipalign pads with
_DOS_DATE, _DOS_TIME = (1980 - 1980) << 9 | 1 << 5 | 1, 0
_EXTERNAL_ATTR = 0o644 << 16
_CRC_POLY = 0xEDB88320


def _multmodp(a: int, b: int) -> int:
    """a * b modulo the CRC-32 polynomial (reflected bit order, as zlib's crc32_combine)."""
    m, p = 1 << 31, 0
    while m:
        if a & m:
            p ^= b
        b = (b >> 1) ^ _CRC_POLY if b & 1 else b >> 1
        m >>= 1
    return p


def _x_to_8n(n: int) -> int:
    """x**(8 n) modulo the polynomial: the operator that appends n zero bytes."""
    p, sq = 1 << 31, 1 << 30  # x**0, x**1
    for _ in range(3):  # x**8
        sq = _multmodp(sq, sq)
    while n:
        if n & 1:
            p = _multmodp(sq, p)
        sq = _multmodp(sq, sq)
        n >>= 1
    return p


def crc32_combine(crc1: int, crc2: int, len2: int) -> int:
    """The CRC-32 of A + B from crc32(A), crc32(B) and len(B) (zlib's crc32_combine)."""
    return _multmodp(_x_to_8n(len2), crc1) ^ crc2


def npy_header(dtype: np.dtype, n: int) -> bytes:
    """numpy's version 1.0 ``.npy`` header of a 1-D array of n values."""
    bio = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        bio, {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False, "shape": (n,)})
    return bio.getvalue()


def column_dtypes(n_columns: int) -> list[np.dtype]:
    """The dtype of each column in the npz file: int64 for ``line``, float64 for the others."""
    return [np.dtype("<i8" if j == LINE_COLUMN else "<f8") for j in range(n_columns)]


def summary_npy(summary: dict) -> bytes:
    """The ``summary_json.npy`` member's bytes: the summary JSON as a 0-d unicode array."""
    bio = io.BytesIO()
    np.lib.format.write_array(bio, np.array(summary_to_json(summary)), allow_pickle=False)
    return bio.getvalue()


@dataclass
class _Member:
    name: bytes
    npy: bytes  # the .npy header (empty for a member given whole, as the summary)
    size: int  # bytes of the member (npy header + data)
    header_at: int  # the local header's offset
    local: bytes  # the local header without its CRC (filled by NpzLayout.local_header)
    data_at: int  # where the data after the npy header starts (a multiple of ALIGN)
    zip64: bool

    @property
    def end(self) -> int:
        return self.header_at + len(self.local) + self.size


class NpzLayout:
    """Where every record of the npz file of ``n`` rows lies: the members of ``names`` (columns of
    ``dtypes``), then a member of ``tail_bytes`` bytes (the summary, if any), the central
    directory and its end. ``members[j].data_at`` is a multiple of :data:`ALIGN`."""

    def __init__(self, names: Sequence[str], n: int, dtypes: Sequence[np.dtype], tail_bytes: int | None = None):
        self.members: list[_Member] = []
        at = 0
        specs = [(nm + ".npy", npy_header(dt, n), dt.itemsize * n) for nm, dt in zip(names, dtypes)]
        if tail_bytes is not None:
            specs.append(("summary_json.npy", b"", tail_bytes))
        for name, npy, data_bytes in specs:
            nb = name.encode("ascii")
            size = len(npy) + data_bytes
            zip64 = size >= ZIP64_AT
            extra64 = struct.pack("<HHQQ", 1, 16, size, size) if zip64 else b""
            fixed = 30 + len(nb) + len(extra64) + 4 + len(npy)  # 4: the padding field's own header
            pad = -(at + fixed) % ALIGN
            extra = extra64 + struct.pack("<HH", _PAD_ID, pad) + bytes(pad)
            s32 = 0xFFFFFFFF if zip64 else size
            local = struct.pack("<4s2B4HL2L2H", b"PK\003\004", 45 if zip64 else 20, 0, 0, 0, _DOS_TIME, _DOS_DATE, 0,
                                s32, s32, len(nb), len(extra)) + nb + extra
            self.members.append(_Member(nb, npy, size, at, local, at + len(local) + len(npy), zip64))
            at += len(local) + size
        self.cd_at = at

    def local_header(self, j: int, crc: int) -> bytes:
        """Member j's local header with its CRC-32."""
        loc = self.members[j].local
        return loc[:14] + struct.pack("<L", crc) + loc[18:]

    def central_directory(self, crcs: Sequence[int]) -> bytes:
        """The central directory and the end records (zip64 ones where needed)."""
        out = []
        for m, crc in zip(self.members, crcs):
            fields = [m.size, m.size] if m.zip64 else []
            off32 = m.header_at
            if m.header_at >= ZIP64_AT:
                fields.append(m.header_at)
                off32 = 0xFFFFFFFF
            extra = struct.pack(f"<HH{len(fields)}Q", 1, 8 * len(fields), *fields) if fields else b""
            s32 = 0xFFFFFFFF if m.zip64 else m.size
            v = 45 if fields else 20
            out.append(struct.pack("<4s4B4HL2L5H2L", b"PK\001\002", v, 3, v, 0, 0, 0, _DOS_TIME, _DOS_DATE, crc,
                                   s32, s32, len(m.name), len(extra), 0, 0, 0, _EXTERNAL_ATTR, off32) + m.name + extra)
        cd = b"".join(out)
        count, at, size = len(self.members), self.cd_at, len(cd)
        if at >= ZIP64_AT or size >= ZIP64_AT:
            end64 = at + size
            cd += struct.pack("<4sQ2H2L4Q", b"PK\006\006", 44, 45, 45, 0, 0, count, count, size, at)
            cd += struct.pack("<4sLQL", b"PK\006\007", 0, end64, 1)
            at, size = min(at, 0xFFFFFFFF), min(size, 0xFFFFFFFF)
        return cd + struct.pack("<4s4H2LH", b"PK\005\006", 0, 0, count, count, size, at, 0)


def write_npz(f: BinaryIO, layout: NpzLayout, columns: Iterable[Iterable[np.ndarray]], tail: bytes | None) -> None:
    """Write the npz file of ``layout`` to ``f`` (seekable, at offset 0) from each column's data
    in blocks (as stored: little-endian, the column's dtype), then ``tail`` (the summary)."""
    crcs = []
    for j, blocks in enumerate(columns):
        m = layout.members[j]
        f.seek(m.header_at + len(m.local))
        f.write(m.npy)
        crc = zlib.crc32(m.npy)
        for b in blocks:
            v = b.view(np.uint8)
            crc = zlib.crc32(v, crc)
            f.write(v)
        crcs.append(crc)
    if tail is not None:
        crcs.append(zlib.crc32(tail))
        m = layout.members[-1]
        f.seek(m.header_at + len(m.local))
        f.write(tail)
    f.seek(layout.cd_at)
    f.write(layout.central_directory(crcs))
    for j, crc in enumerate(crcs):
        f.seek(layout.members[j].header_at)
        f.write(layout.local_header(j, crc))


def assemble_npz(f: BinaryIO, spool: ColumnSpool, summary: dict | None, columns: tuple[str, ...] = COLUMNS) -> None:
    """Write the npz file of the spooled rows, named ``columns`` (and the summary, if any), to ``f``."""
    dts = column_dtypes(len(columns))
    tail = summary_npy(summary) if summary is not None else None
    layout = NpzLayout(columns, spool.rows, dts, None if tail is None else len(tail))

    def blocks(j):
        for b in spool.column(j):
            yield b.astype(dts[j]) if dts[j] != b.dtype else b

    write_npz(f, layout, (blocks(j) for j in range(len(columns))), tail)
