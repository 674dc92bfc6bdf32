"""Joint tables on disk: streaming writers (csv, npz, mat), readers, and safe writes.

A table is one row per controller sample and the 32 columns of :data:`COLUMNS`, in SI units
(``docs/formats.md``). In memory a chunk of it is a float64 array of shape (n, 32) in that column
order; ``line`` is carried as a float there and written as an integer.

Every file is written to a temporary file in the target folder and renamed into place
(:func:`os.replace`) only when complete: an exception or a KeyboardInterrupt leaves neither a
partial output nor a stray temporary. The same chunks give byte-identical files.

>>> import numpy as np, tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rows = np.zeros((2, 32)); rows[:, 0] = [0.0, 1 / 1500]; rows[:, 1] = 7; rows[:, 2] = 0.1
>>> with open_table_writer(d / "t.csv", "csv") as w:
...     w.write(rows)
>>> (d / "t.csv").read_text().splitlines()[2][:40]
'0.0006666666666666666,7,0.1,0.0,0.0,0.0,'
>>> read_table(d / "t.csv")["line"].tolist()
[7, 7]

This module imports neither click nor matplotlib.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import os
import re
import secrets
import warnings
import zipfile
from fractions import Fraction
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterator

import numpy as np

from .errors import InputError

__all__ = [
    "COLUMNS", "UNITS", "FORMATS", "TableWriter", "open_table_writer", "read_table", "read_summary",
    "summary_path", "summary_to_json", "format_csv_rows", "atomic_write_text", "atomic_write_bytes",
    "atomic_path",
]  # fmt: skip

#: The table contract: one column per name, in this order (issue 4, ``docs/formats.md``).
COLUMNS: tuple[str, ...] = (
    "t_s", "line",
    "x_m", "y_m", "z_m", "alpha_rad", "beta_rad",
    "x_dot_m_s", "y_dot_m_s", "z_dot_m_s", "alpha_dot_rad_s", "beta_dot_rad_s",
    "x_ddot_m_s2", "y_ddot_m_s2", "z_ddot_m_s2", "alpha_ddot_rad_s2", "beta_ddot_rad_s2",
    "theta1_rad", "theta2_rad", "rho1_m", "rho2_m", "rho3_m",
    "theta1_dot_rad_s", "theta2_dot_rad_s", "rho1_dot_m_s", "rho2_dot_m_s", "rho3_dot_m_s",
    "theta1_ddot_rad_s2", "theta2_ddot_rad_s2", "rho1_ddot_m_s2", "rho2_ddot_m_s2", "rho3_ddot_m_s2",
)  # fmt: skip
N_COLUMNS = len(COLUMNS)
LINE_COLUMN = COLUMNS.index("line")
#: The unit of each column, read off its name's suffix.
UNITS: dict[str, str] = {
    c: ("s" if c == "t_s" else "1" if c == "line" else
        {"m": "m", "rad": "rad", "m_s": "m/s", "rad_s": "rad/s", "m_s2": "m/s^2", "rad_s2": "rad/s^2"}[
            c.split("_", 1)[1].removeprefix("dot_").removeprefix("ddot_")])
    for c in COLUMNS
}  # fmt: skip
FORMATS = ("csv", "npz", "mat")

#: Rows formatted per block by the csv writer: small enough that the block's temporaries stay in
#: the CPU cache (measured fastest on the 2-core reference machine, benchmarks/bench_writers.py).
CSV_BLOCK_ROWS = 512
#: npz/mat writers keep up to this many rows in memory, then spool them to a temporary file in the
#: target folder (memory stays bounded: 65536 rows x 32 columns x 8 bytes = 16 MiB).
SPOOL_ROWS = 65536
#: Rows transposed at a time into the spool buffer: the piece stays in the CPU cache (2.5x
#: faster than transposing a 65,536-row chunk at once on the reference machine).
_TRANSPOSE_ROWS = 1024
#: The fixed modification time of every npz member (the zip format's epoch), for determinism.
ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
#: The fixed text of the MAT-file header (116 bytes, space-padded), for determinism.
MAT_HEADER_TEXT = "MATLAB 5.0 MAT-file, written by orthoglide-cam (table contract: docs/formats.md)"


# --------------------------------------------------------------------------------------------
# Safe writes
# --------------------------------------------------------------------------------------------


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = True) -> Iterator[Path]:
    """Yield an empty temporary path next to ``path``; rename it onto ``path`` on success.

    The caller writes the complete file to the yielded path (any library that takes a file name
    can). On normal exit the temporary is (optionally) flushed to disk and renamed into place with
    :func:`os.replace`, atomically; on any exception, KeyboardInterrupt included, it is removed and
    ``path`` is left untouched.
    """
    path = Path(path)
    while True:
        tmp = _temp_name(path)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
    os.close(fd)
    try:
        yield tmp
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, fsync: bool = True) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename. Returns ``path``."""
    with atomic_path(path, fsync=fsync) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str, *, fsync: bool = True) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` safely. Returns ``path``."""
    return atomic_write_bytes(path, text.encode("utf-8"), fsync=fsync)


# --------------------------------------------------------------------------------------------
# Summary helpers
# --------------------------------------------------------------------------------------------


def summary_path(table_path: str | os.PathLike) -> Path:
    """The summary next to a table: ``DIR/STEM.summary.json`` for ``DIR/STEM.csv`` (or .npz/.mat)."""
    p = Path(table_path)
    return p.with_name(p.stem + ".summary.json")


def _plain(obj: Any) -> Any:
    """JSON-able plain data: numpy scalars/arrays to Python, NaN and infinities to None."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"summary value of type {type(obj).__name__} is not JSON-able")


def summary_to_json(summary: dict) -> str:
    """The summary as JSON text (2-space indent, keys in the dict's order, no NaN), newline-ended."""
    return json.dumps(_plain(summary), indent=2, allow_nan=False) + "\n"


# --------------------------------------------------------------------------------------------
# CSV: shortest round-trip formatting of whole blocks, vectorized
# --------------------------------------------------------------------------------------------
#
# Python's repr(float) gives the shortest decimal that reads back to the same double, but it
# costs about 0.8 us per value here (David Gay's dtoa): 40,000 rows/s for 32 columns. This is the
# same result computed for a whole block at once with numpy:
#
# 1. 17 significant digits, exactly: T = |x| * 10**s (s = 16 - floor(log10 |x|)) as a
#    double-double product (Dekker's exact product with Veltkamp splitting; 10**s is stored as an
#    unevaluated sum hi + lo of two doubles built from exact fractions). T = D17 + r, D17 an
#    integer of 17 digits, |r| <= 1/2, with an error below 1e-14 units of the last digit.
# 2. Shortest: the correctly rounded 15- or 16-digit decimal reads back to x exactly when its
#    distance to T is below half the gap to the neighbouring double (a quarter of an ulp below a
#    power of two). Any shorter decimal that reads back is the 15-digit one with trailing zeros,
#    so "15, else 16, else 17 digits, trailing zeros dropped" is what repr picks. 17 digits always
#    read back (half a unit of the 17th digit is less than half an ulp).
# 3. Values within 1e-9 units of a decision boundary (decimal ties, midpoints between doubles),
#    outside [1e-280, 1e280], or not finite, go through repr itself: rare, so still exact repr.
# 4. Layout: each field is a 48-byte template "-0.000d.d.d.d...d.e+123," holding every character
#    any layout may need (the digits with a '.' after each), as six 64-bit words built with table
#    look-ups (4 digits + 4 dots per word); a mask chosen by (layout, digit count, sign) keeps the
#    visible bytes, the others become NUL, and bytes.translate deletes the NULs.
# The result is byte-for-byte Python's repr (tests/test_output.py checks this on random doubles).

_U64 = np.uint64
_S_MIN, _S_MAX = -270, 300  # decimal scalings s covered by the power-of-ten table
_FAST_MIN, _FAST_MAX = 1e-280, 1e280  # |x| in this range: vectorized; outside: repr
_MARGIN = 1e-9  # units of the 17th digit; the arithmetic above errs by < 1e-14
_SPLIT = 134217729.0  # 2**27 + 1, Veltkamp's splitter for doubles
_XOFF, _XN = 400, 801  # per-decimal-exponent tables cover X in [-400, 400]
_P16 = 10**16
_LAY_SCI, _LAY_SCI3, _LAY_INT, _N_LAY = 20, 21, 22, 23  # layouts 0..15 fixed X>=0, 16..19 0.0ddd


def _word(bs: bytes) -> int:
    return int.from_bytes(bytes(bs).ljust(8, b"\0")[:8], "little")


@functools.cache
def _csv_tables() -> dict[str, Any]:
    """Look-up tables of the csv formatter (built once, on first use)."""
    s = list(range(_S_MIN, _S_MAX + 1))
    ph, pl, phh, phl = (np.empty(len(s)) for _ in range(4))
    for i, k in enumerate(s):
        exact = Fraction(10) ** k
        hi = float(exact)  # correctly rounded
        ph[i], pl[i] = hi, float(exact - Fraction(hi))
        m, e = math.frexp(hi)  # split in scaled form so that 1e300 * splitter cannot overflow
        c = m * _SPLIT
        mh = c - (c - m)
        phh[i], phl[i] = math.ldexp(mh, e), math.ldexp(m - mh, e)
    d = np.arange(10000)
    tab4 = np.full(10000, _word(b"\0.\0.\0.\0."), dtype=_U64)  # "d.d.d.d." for 0000..9999
    for j, div in enumerate((1000, 100, 10, 1)):
        tab4 |= ((d // div % 10) + 48).astype(_U64) << _U64(16 * j)
    exptab = np.zeros(_XN, dtype=_U64)
    layout = np.full(_XN, _LAY_SCI, dtype=np.int64)
    for i in range(_XN):
        x = i - _XOFF
        exptab[i] = _word(b"e" + (b"-" if x < 0 else b"+") + b"%03d" % min(abs(x), 999))
        if 0 <= x <= 15:
            layout[i] = x  # digits, '.', digits (repr's fixed notation)
        elif -4 <= x <= -1:
            layout[i] = 15 - x  # 0.000ddd
        elif abs(x) >= 100:
            layout[i] = _LAY_SCI3
    # Template bytes: 0 '-', 1 '0', 2 '.', 3-5 '000', 6+2j digit j (j = 0..16), 7+2j '.',
    # 40 'e', 41 exponent sign, 42-44 exponent digits, 45 separator.
    mask = np.zeros((_N_LAY, 17, 2, 48), dtype=np.uint8)
    for lay in range(_N_LAY):
        for nd in range(1, 18):
            for neg in (0, 1):
                on = [0] if neg else []
                if lay <= 15:  # fixed, decimal exponent lay >= 0
                    last = max(nd - 1, lay + 1)
                    on += [6 + 2 * j for j in range(lay + 1)] + [7 + 2 * lay]
                    on += [6 + 2 * j for j in range(lay + 1, last + 1)]
                elif lay <= 19:  # fixed, 0.ddd with z - 1 zeros after the point
                    z = lay - 15
                    on += [1, 2] + list(range(3, 2 + z)) + [6 + 2 * j for j in range(nd)]
                elif lay in (_LAY_SCI, _LAY_SCI3):
                    on += [6] + ([7] if nd > 1 else []) + [6 + 2 * j for j in range(1, nd)]
                    on += [40, 41] + ([42] if lay == _LAY_SCI3 else []) + [43, 44]
                else:  # integer
                    on += [6 + 2 * j for j in range(nd)]
                on.append(45)
                mask[lay, nd - 1, neg, on] = 255
    return dict(
        ph=ph, pl=pl, phh=phh, phl=phl, tab4=tab4, exptab=exptab, layout=layout,
        mask=mask.reshape(-1, 48).view(_U64).reshape(-1, 6),
        pow10=np.array([10**k for k in range(19)], dtype=np.int64),
        w0=_U64(_word(b"-0.000\0.")),
    )  # fmt: skip


@functools.cache
def _sep_words(n: int, ncol: int) -> np.ndarray:
    row = np.full(ncol, _word(b"\0\0\0\0\0,"), dtype=_U64)
    row[-1] = _word(b"\0\0\0\0\0\n")
    return np.tile(row, n)


def _digits17(a: np.ndarray, x0: np.ndarray, tab: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """a * 10**(16 - x0) = D + r exactly enough: D int64, r in [-1/2, 1/2]; also 10**s (hi)."""
    k = (16 - _S_MIN) - x0
    ph = np.take(tab["ph"], k)
    c = a * _SPLIT
    ah = c - (c - a)
    al = a - ah
    p = a * ph
    phh = np.take(tab["phh"], k)
    phl = np.take(tab["phl"], k)
    err = ((ah * phh - p) + ah * phl + al * phh) + al * phl
    lo = err + a * np.take(tab["pl"], k)
    kk = np.rint(lo)
    return p.astype(np.int64) + kk.astype(np.int64), lo - kk, ph


def _repr_field(v: float) -> bytes:
    return repr(v).encode()


def _format_block(x2: np.ndarray, int_col: int | None) -> bytes:
    """CSV text of a C-contiguous float64 block (n, ncol): shortest round-trip digits (repr)."""
    tab = _csv_tables()
    n, ncol = x2.shape
    x = x2.ravel()
    m = x.size
    bits = x.view(_U64)
    neg = (bits >> _U64(63)).view(np.int64)
    a = np.abs(x)
    abits = a.view(_U64)
    # fast: 1e-280 <= a <= 1e280 (one unsigned compare on the bit patterns)
    lo_b = int(np.float64(_FAST_MIN).view(_U64))
    fast = (abits - _U64(lo_b)) <= _U64(int(np.float64(_FAST_MAX).view(_U64)) - lo_b)
    if int_col is not None:
        fast[int_col::ncol] = True
        a[int_col::ncol] = 1.0
    slow = None
    if not fast.all():
        slow = np.flatnonzero(~fast)
        a[slow] = 1.0
    with np.errstate(all="ignore"):
        x0 = np.floor(np.log10(a)).astype(np.int64)
    D, r, ph = _digits17(a, x0, tab)
    for _ in range(2):  # log10 may be one off next to a power of ten
        bad = (D - _P16).view(_U64) >= _U64(9 * _P16)
        if not bad.any():
            break
        bi = np.flatnonzero(bad)
        x0[bi] += np.where(D[bi] >= 10 * _P16, 1, -1)
        D[bi], r[bi], ph[bi] = _digits17(a[bi], x0[bi], tab)
    # half the gaps to the neighbouring doubles, in units of the 17th digit
    ulp_s = ((abits & _U64(0x7FF0000000000000)) - _U64(52 << 52)).view(np.float64) * ph
    hu = ulp_s * 0.5
    hd = hu - ((abits & _U64((1 << 52) - 1)) == 0) * (ulp_s * 0.25)
    hdm, hdp, hum, hup = hd - _MARGIN, hd + _MARGIN, hu - _MARGIN, hu + _MARGIN
    q1 = D // 10
    t1 = (D - q1 * 10) + r  # T mod 10
    dn = t1 < hdm
    up = t1 > 10.0 - hum
    unsure = (dn ^ (t1 < hdp)) | (up ^ (t1 > 10.0 - hup)) | (np.abs(t1 - 5.0) < _MARGIN)
    ok1 = dn | up
    up1 = up & ((t1 > 5.0) | ~dn)
    q2 = D // 100
    t2 = (D - q2 * 100) + r  # T mod 100
    dn = t2 < hdm
    up = t2 > 100.0 - hum
    unsure |= (dn ^ (t2 < hdp)) | (up ^ (t2 > 100.0 - hup)) | (np.abs(t2 - 50.0) < _MARGIN)
    unsure |= np.abs(np.abs(r) - 0.5) < _MARGIN
    ok2 = (dn | up).view(np.int8).astype(np.int64)
    up2 = up & ((t2 > 50.0) | ~dn)
    ok1i = ok1.view(np.int8).astype(np.int64)
    D1 = q1 + up1
    Ds = D + ok1i * (D1 - D) + ok2 * ((q2 + up2) - D1)
    nd = 17 - ok1i - ok2
    X = x0  # decimal exponent of the leading digit (fixed below where a candidate rounded up)
    if slow is not None:
        Ds[slow] = 1  # placeholders (a = 1 there): keep them out of the trailing-zero pass
    if int_col is not None:
        Ds[int_col::ncol] = 1
    zi = np.flatnonzero(Ds - (Ds // 10) * 10 == 0)
    if zi.size:  # drop trailing zeros (and renormalize 10**k after rounding up)
        dz = Ds[zi]
        cz = np.zeros(zi.size, dtype=np.int64)
        for step in (8, 4, 2, 1):
            pw = 10**step
            t = (dz % pw == 0) & (dz != 0)
            dz = np.where(t, dz // pw, dz)
            cz += t * step
        e_last = X[zi] - 16 + (17 - nd[zi]) + cz
        ndz = np.maximum(np.searchsorted(tab["pow10"], dz, side="right"), 1)
        Ds[zi], nd[zi], X[zi] = dz, ndz, e_last + ndz - 1
    special = None
    if slow is not None:  # zeros are formatted here ("0.0", "-0.0"); NaN, inf, tiny, huge by repr
        Ds[slow], nd[slow], X[slow] = 0, 1, 0
        special = slow[x[slow] != 0.0]
    lay = np.take(tab["layout"], X + _XOFF)
    if int_col is not None:
        iv = np.rint(x[int_col::ncol]).astype(np.int64)
        av = np.abs(iv)
        Ds[int_col::ncol] = av
        nd[int_col::ncol] = np.maximum(np.searchsorted(tab["pow10"], av, side="right"), 1)
        neg[int_col::ncol] = iv < 0
        unsure[int_col::ncol] = False
        lay[int_col::ncol] = _LAY_INT
    key = (lay * 17 + (nd - 1)) * 2 + neg
    A = Ds * np.take(tab["pow10"], 17 - nd)  # digits left-aligned on 17
    d0 = A // _P16
    rem = A - d0 * _P16
    hi8 = rem // 100000000
    lo8 = rem - hi8 * 100000000
    g1 = hi8 // 10000
    g3 = lo8 // 10000
    tab4 = tab["tab4"]
    W = np.empty((m, 6), dtype=_U64)
    W[:, 0] = tab["w0"] | ((d0 + 48).view(_U64) << _U64(48))
    W[:, 1] = np.take(tab4, g1)
    W[:, 2] = np.take(tab4, hi8 - g1 * 10000)
    W[:, 3] = np.take(tab4, g3)
    W[:, 4] = np.take(tab4, lo8 - g3 * 10000)
    W[:, 5] = np.take(tab["exptab"], X + _XOFF) | _sep_words(n, ncol)
    W &= np.take(tab["mask"], key, axis=0)
    if special is not None and special.size:
        unsure[special] = True
    if unsure.any():
        for i in np.flatnonzero(unsure).tolist():
            s = _repr_field(float(x[i])) + (b"\n" if i % ncol == ncol - 1 else b",")
            W[i] = np.frombuffer(s.ljust(48, b"\0"), dtype=_U64)
    return W.tobytes().translate(None, b"\0")


def format_csv_rows(rows: np.ndarray, *, int_column: int | None = LINE_COLUMN) -> bytes:
    """CSV text (no header) of a float64 array (n, ncol): every value as Python's repr would give.

    Floats get the shortest decimal that reads back to the same double ("0.1", "1e-05",
    "-0.0", "nan", "inf"); column ``int_column`` (the table's ``line``) is written as an integer.
    Rows end with "\\n".

    >>> format_csv_rows(np.array([[0.1, 3.0, -0.0], [1e-05, 12.0, 2.5e300]]))
    b'0.1,3,-0.0\\n1e-05,12,2.5e+300\\n'
    """
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2:
        raise ValueError(f"rows must be 2-D, got shape {rows.shape}")
    if int_column is not None:
        li = rows[:, int_column]
        if not np.all(np.abs(li) < 2.0**62) or not np.array_equal(li, np.rint(li)):
            raise ValueError("the integer column holds a value that is not a finite integer")
    out = []
    for i in range(0, rows.shape[0], CSV_BLOCK_ROWS):
        out.append(_format_block(np.ascontiguousarray(rows[i:i + CSV_BLOCK_ROWS]), int_column))
    return b"".join(out)


# --------------------------------------------------------------------------------------------
# Writers
# --------------------------------------------------------------------------------------------


def _check_chunk(chunk: Any) -> np.ndarray:
    a = np.asarray(chunk, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != N_COLUMNS:
        raise ValueError(f"a table chunk has shape (n, {N_COLUMNS}); got {a.shape}")
    li = a[:, LINE_COLUMN]
    if not np.all(np.abs(li) < 2.0**62) or not np.array_equal(li, np.rint(li)):
        raise ValueError("the 'line' column holds a value that is not a finite integer")
    return a


class _ColumnSpool:
    """Rows received in chunks, kept column by column: in memory up to SPOOL_ROWS, then on disk.

    Rows are copied into a (32, SPOOL_ROWS) buffer; a full buffer is appended to a temporary
    spool file in the target folder as 32 column segments. :meth:`column` yields one column's
    data in row order, in blocks of at most SPOOL_ROWS values (the yielded array is reused).
    """

    def __init__(self, folder_file: Path):
        self._spool_path = _temp_name(folder_file)
        self._f: BinaryIO | None = None
        self._buf: np.ndarray | None = None
        self._fill = 0
        self._batches: list[tuple[int, int]] = []  # (offset, rows) of each spilled batch
        self._offset = 0
        self.rows = 0

    def add(self, a: np.ndarray) -> None:
        i, n = 0, a.shape[0]
        while i < n:
            if self._buf is None:
                self._buf = np.empty((N_COLUMNS, SPOOL_ROWS))
            take = min(SPOOL_ROWS - self._fill, n - i, _TRANSPOSE_ROWS)
            self._buf[:, self._fill:self._fill + take] = a[i:i + take].T
            self._fill += take
            self.rows += take
            i += take
            if self._fill == SPOOL_ROWS:
                self._spill()

    def _spill(self) -> None:
        if self._f is None:
            self._f = open(self._spool_path, "xb+")
        self._f.seek(self._offset)
        for j in range(N_COLUMNS):
            self._f.write(self._buf[j, :self._fill].view(np.uint8))
        self._batches.append((self._offset, self._fill))
        self._offset += N_COLUMNS * self._fill * 8
        self._fill = 0

    def column(self, j: int) -> Iterator[np.ndarray]:
        if self._batches:
            rb = np.empty(SPOOL_ROWS)
            for off, k in self._batches:
                self._f.seek(off + j * k * 8)
                got = self._f.readinto(rb[:k].view(np.uint8))
                if got != 8 * k:  # pragma: no cover - the spool is ours
                    raise OSError(f"short read from the spool file {self._spool_path}")
                yield rb[:k]
        if self._fill:
            yield self._buf[j, :self._fill]

    def close(self) -> None:
        self._buf = None
        if self._f is not None:
            self._f.close()
            self._f = None
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._spool_path)


class TableWriter:
    """A table being written: call :meth:`write` with (n, 32) float64 chunks, then close.

    Use it as a context manager (see :func:`open_table_writer`): leaving the block normally
    completes the file and renames it into place; leaving it by an exception (KeyboardInterrupt
    included) discards everything. ``summary`` (a JSON-able dict) may be set any time before the
    end; npz and mat embed it, csv keeps it beside the table only if the caller writes
    ``STEM.summary.json`` (:func:`summary_path`, :func:`atomic_write_text`).

    Attributes: ``path`` (final path), ``fmt``, ``rows`` (rows written so far), ``summary``.
    """

    def __init__(self, path: str | os.PathLike, fmt: str | None = None, *, summary: dict | None = None,
                 fsync: bool = True):
        self.path = Path(path)
        fmt = (fmt or self.path.suffix.lstrip(".")).lower()
        if fmt not in FORMATS:
            raise ValueError(f"unknown table format {fmt!r}; expected one of {', '.join(FORMATS)}")
        self.fmt = fmt
        self.summary = summary
        self.rows = 0
        self._fsync = fsync
        self._ctx = atomic_path(self.path, fsync=fsync)
        self._tmp = self._ctx.__enter__()
        self._closed = False
        self._f: BinaryIO | None = None
        self._spool: _ColumnSpool | None = None
        try:
            if fmt == "csv":
                self._f = open(self._tmp, "wb")
                self._f.write((",".join(COLUMNS) + "\n").encode())
            else:
                self._spool = _ColumnSpool(self.path)
        except BaseException:
            self._abort()
            raise

    # -- context manager
    def __enter__(self) -> "TableWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self._abort(exc_type, exc, tb)

    def write(self, chunk: np.ndarray) -> None:
        """Append rows: a float64 array (n, 32) in :data:`COLUMNS` order (SI units)."""
        if self._closed:
            raise ValueError("write to a closed TableWriter")
        a = _check_chunk(chunk)
        if self._f is not None:
            for i in range(0, a.shape[0], CSV_BLOCK_ROWS):
                self._f.write(_format_block(np.ascontiguousarray(a[i:i + CSV_BLOCK_ROWS]), LINE_COLUMN))
        else:
            self._spool.add(a)
        self.rows += a.shape[0]

    def close(self) -> Path:
        """Complete the file and rename it into place. Returns the path written."""
        if self._closed:
            return self.path
        try:
            if self.fmt == "csv":
                self._f.close()
                self._f = None
            else:
                with open(self._tmp, "wb") as f:
                    (_assemble_npz if self.fmt == "npz" else _assemble_mat)(f, self._spool, self.summary)
                self._spool.close()
        except BaseException as e:
            self._abort(type(e), e, e.__traceback__)
            raise
        self._closed = True
        self._ctx.__exit__(None, None, None)
        return self.path

    def abort(self) -> None:
        """Discard the output: no file at ``path`` is made or changed, no temporary is left."""
        self._abort()

    def __del__(self) -> None:  # a writer dropped without close() is discarded, never half-kept
        if not getattr(self, "_closed", True):
            with contextlib.suppress(Exception):
                self._abort()

    def _abort(self, exc_type=None, exc=None, tb=None) -> None:
        if self._closed:
            return
        self._closed = True
        if self._f is not None:
            self._f.close()
            self._f = None
        if self._spool is not None:
            self._spool.close()
        exc = exc if exc is not None else _Aborted()
        with contextlib.suppress(_Aborted):
            self._ctx.__exit__(type(exc), exc, tb)


class _Aborted(Exception):
    pass


def open_table_writer(path: str | os.PathLike, fmt: str | None = None, *, summary: dict | None = None,
                      fsync: bool = True) -> TableWriter:
    """A :class:`TableWriter` for ``path`` in format "csv", "npz" or "mat" (None: from the suffix).

    ``with open_table_writer("out/part.csv", "csv") as w: w.write(rows)`` streams any number of
    rows with bounded memory; the file appears only when the block completes. ``fsync`` flushes
    the file to disk before the rename (crash-safe; costs ~0.2 s per 250 MB here).
    """
    return TableWriter(path, fmt, summary=summary, fsync=fsync)


# -- npz ---------------------------------------------------------------------------------------


def _npy_header(dtype: np.dtype, n: int) -> bytes:
    bio = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        bio, {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False, "shape": (n,)})
    return bio.getvalue()


def _zip_member(zf: zipfile.ZipFile, name: str, parts: Callable[[], Iterator[bytes]], size: int) -> None:
    info = zipfile.ZipInfo(name, date_time=ZIP_DATE_TIME)
    info.compress_type = zipfile.ZIP_STORED
    info.external_attr = 0o644 << 16
    info.create_system = 3  # unix, whatever the host
    with zf.open(info, "w", force_zip64=size >= (1 << 31)) as out:
        for b in parts():
            out.write(b)


def _column_bytes(spool: _ColumnSpool, j: int, dtype) -> Iterator[np.ndarray]:
    for block in spool.column(j):
        yield (block.astype(dtype) if dtype != np.float64 else block).view(np.uint8)


def _assemble_npz(f: BinaryIO, spool: _ColumnSpool, summary: dict | None) -> None:
    n = spool.rows
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for j, name in enumerate(COLUMNS):
            dt = np.dtype(np.int64 if j == LINE_COLUMN else np.float64)
            hdr = _npy_header(dt, n)

            def parts(j=j, dt=dt, hdr=hdr):
                yield hdr
                yield from _column_bytes(spool, j, dt)

            _zip_member(zf, name + ".npy", parts, len(hdr) + 8 * n)
        if summary is not None:
            bio = io.BytesIO()
            np.lib.format.write_array(bio, np.array(summary_to_json(summary)), allow_pickle=False)
            data = bio.getvalue()
            _zip_member(zf, "summary_json.npy", lambda: iter([data]), len(data))


# -- mat (MATLAB level 5, written element by element so that it streams) ---------------------

_MI_INT8, _MI_INT32, _MI_UINT32, _MI_DOUBLE, _MI_MATRIX = 1, 5, 6, 9, 14
_MX_DOUBLE_CLASS = 6


def _mat_column_header(name: str, n: int) -> bytes:
    """miMATRIX element header of an n x 1 double variable, up to the start of its real data."""
    nm = name.encode("ascii")
    if len(nm) <= 4:  # small data element: type and size share one 4-byte tag (as scipy writes)
        name_el = np.array([_MI_INT8 | (len(nm) << 16)], "<u4").tobytes() + nm.ljust(4, b"\0")
    else:
        name_el = np.array([_MI_INT8, len(nm)], "<u4").tobytes() + nm.ljust(-(-len(nm) // 8) * 8, b"\0")
    body = (np.array([_MI_UINT32, 8, _MX_DOUBLE_CLASS, 0], "<u4").tobytes()  # array flags
            + np.array([_MI_INT32, 8, n, 1], "<u4").tobytes()  # dimensions n x 1
            + name_el
            + np.array([_MI_DOUBLE, 8 * n], "<u4").tobytes())  # real part tag
    if 8 * n + len(body) >= 1 << 32:
        raise ValueError("MAT level 5 holds at most 2**32 bytes per variable; use npz for this table")
    return np.array([_MI_MATRIX, len(body) + 8 * n], "<u4").tobytes() + body


def _mat_name(key: str) -> str:
    k = re.sub(r"\W", "_", str(key), flags=re.ASCII)
    if not k or not k[0].isalpha():
        k = "x" + k
    return k[:63]


def _mat_value(v: Any) -> Any:
    """Summary data as scipy.io.savemat takes it: dicts -> structs, lists of numbers -> vectors,
    lists of records with the same keys -> a struct of columns, other lists -> cells, None -> []."""
    if isinstance(v, dict):
        return {_mat_name(k): _mat_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        if v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            return np.array(v, dtype=np.float64)
        if v and all(isinstance(x, bool) for x in v):
            return np.array(v, dtype=np.uint8)
        if v and all(isinstance(x, dict) for x in v) and all(x.keys() == v[0].keys() for x in v):
            # records (violations, corners): one struct of columns, fast to write and to use
            return {_mat_name(k): _mat_value([x[k] for x in v]) for k in v[0]}
        cell = np.empty((len(v),), dtype=object)
        for i, x in enumerate(v):
            cell[i] = _mat_value(x)
        return cell
    if v is None:
        return np.zeros((0, 0))
    if isinstance(v, bool):
        return np.uint8(v)
    return v


def _mat_struct_elements(summary: dict) -> bytes:
    """The summary as a MATLAB struct ``summary`` plus its JSON text ``summary_json`` (exact)."""
    import scipy.io

    bio = io.BytesIO()
    plain = _plain(summary)
    scipy.io.savemat(bio, {"summary": _mat_value(plain), "summary_json": summary_to_json(summary)},
                     format="5", long_field_names=True, do_compression=False, oned_as="column")
    return bio.getvalue()[128:]  # its elements, without its (timestamped) header


def _mat_file_header() -> bytes:
    text = MAT_HEADER_TEXT.encode("ascii").ljust(116, b" ")[:116]
    return text + b"\0" * 8 + np.array([0x0100], "<u2").tobytes() + b"IM"


def _assemble_mat(f: BinaryIO, spool: _ColumnSpool, summary: dict | None) -> None:
    n = spool.rows
    f.write(_mat_file_header())
    for j, name in enumerate(COLUMNS):
        f.write(_mat_column_header(name, n))
        for block in spool.column(j):
            f.write(block.view(np.uint8))
    if summary is not None:
        f.write(_mat_struct_elements(summary))


# --------------------------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------------------------


def _finish_columns(cols: dict[str, np.ndarray], file: str) -> dict[str, np.ndarray]:
    missing = [c for c in COLUMNS if c not in cols]
    if missing:
        raise InputError(f"not a table: missing column(s) {', '.join(missing)}", file=file)
    n = None
    out: dict[str, np.ndarray] = {}
    for c in COLUMNS:
        v = np.asarray(cols[c])
        if v.ndim == 2 and 1 in v.shape:
            v = v.reshape(-1)
        if v.ndim != 1:
            raise InputError(f"column {c!r} is not a vector (shape {v.shape})", file=file)
        if n is None:
            n = v.size
        elif v.size != n:
            raise InputError(f"column {c!r} has {v.size} values, {COLUMNS[0]!r} has {n}", file=file)
        if not (np.issubdtype(v.dtype, np.floating) or np.issubdtype(v.dtype, np.integer)):
            raise InputError(f"column {c!r} is not numeric ({v.dtype})", file=file)
        if c == "line":
            fv = v.astype(np.float64)
            if not np.array_equal(fv, np.rint(fv)):
                raise InputError("column 'line' holds a value that is not an integer", file=file)
            out[c] = v.astype(np.int64)
        else:
            out[c] = v.astype(np.float64)
    return out


_ROW_RE = re.compile(r"at row (\d+)")


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    file = str(path)
    with open(path, "rb") as f:
        head = f.readline().decode("utf-8", "replace").strip().lstrip("\ufeff")
        names = [h.strip() for h in head.split(",")]
        if names != list(COLUMNS):
            missing = [c for c in COLUMNS if c not in names]
            extra = [c for c in names if c not in COLUMNS]
            why = (f"missing column(s) {', '.join(missing)}" if missing else
                   f"unexpected column(s) {', '.join(extra)}" if extra else "columns out of order")
            raise InputError(f"not a table: header has {len(names)} names ({why})", file=file, line=1)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "input contained no data"
                data = np.loadtxt(f, delimiter=",", dtype=np.float64, ndmin=2, comments=None)
        except ValueError as e:
            msg = str(e).splitlines()[0]
            m = _ROW_RE.search(msg)
            # numpy counts data rows from 0 in conversion errors, from 1 in column-count errors
            line = int(m.group(1)) + (1 if "number of columns" in msg else 2) if m else None
            mc = re.search(r"column (\d+)", msg)
            msg = re.sub(r";\s*use `usecols`.*", "", msg)
            msg = re.sub(r",?\s*at row \d+(, column \d+)?", "", msg).rstrip(". ")
            if mc and 1 <= int(mc.group(1)) <= N_COLUMNS:
                msg += f" (column {mc.group(1)}, {COLUMNS[int(mc.group(1)) - 1]})"
            raise InputError(f"malformed table row: {msg}", file=file, line=line) from None
    if data.size == 0:
        data = np.zeros((0, N_COLUMNS))
    if data.shape[1] != N_COLUMNS:
        raise InputError(f"rows have {data.shape[1]} values, the header {N_COLUMNS}", file=file, line=2)
    li = data[:, LINE_COLUMN]
    badl = np.flatnonzero(li != np.rint(li))
    if badl.size:
        raise InputError(f"'line' is not an integer: {li[badl[0]]!r}", file=file, line=int(badl[0]) + 2)
    return _finish_columns({c: data[:, j] for j, c in enumerate(COLUMNS)}, file)


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            cols = {c: z[c] for c in COLUMNS if c in z.files}
            missing = [c for c in COLUMNS if c not in z.files]
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise InputError(f"not a readable npz table ({e})", file=str(path)) from None
    if missing:
        raise InputError(f"not a table: missing column(s) {', '.join(missing)}", file=str(path))
    return _finish_columns(cols, str(path))


def _loadmat(path: Path, names=None) -> dict:
    import scipy.io

    try:
        return scipy.io.loadmat(path, variable_names=names)
    except (OSError, ValueError, TypeError, NotImplementedError) as e:
        raise InputError(f"not a readable MAT table ({e})", file=str(path)) from None
    except Exception as e:  # scipy raises several private error types on corrupt files
        raise InputError(f"not a readable MAT table ({type(e).__name__}: {e})", file=str(path)) from None


def _read_mat(path: Path) -> dict[str, np.ndarray]:
    d = _loadmat(path, list(COLUMNS))
    return _finish_columns({c: d[c] for c in COLUMNS if c in d}, str(path))


def read_table(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read a table (csv, npz or mat, by extension) into {column name: 1-D array}.

    Keys in :data:`COLUMNS` order; float64 arrays, ``line`` int64. A missing file, a malformed
    row or a missing column raises :class:`~orthoglide_cam.errors.InputError` naming the file
    (and, for csv, the line).
    """
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    if ext not in FORMATS:
        raise InputError(f"unknown table format {p.suffix or '(no extension)'!r}; expected .csv, .npz or .mat",
                         file=str(p))
    if not p.is_file():
        raise InputError("no such table file", file=str(p))
    return {"csv": _read_csv, "npz": _read_npz, "mat": _read_mat}[ext](p)


def read_summary(path: str | os.PathLike) -> dict | None:
    """The summary of a table: embedded (npz ``summary_json``, mat ``summary_json``) or the
    ``STEM.summary.json`` beside it; None if there is none. Bad JSON raises InputError."""
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    text = None
    src = str(p)
    try:
        if ext == "npz" and p.is_file():
            with np.load(p, allow_pickle=False) as z:
                if "summary_json" in z.files:
                    text = str(z["summary_json"][()])
        elif ext == "mat" and p.is_file():
            d = _loadmat(p, ["summary_json"])
            if "summary_json" in d:
                v = d["summary_json"]
                text = str(v[0]) if v.size else ""
    except (OSError, ValueError, zipfile.BadZipFile) as e:
        raise InputError(f"not a readable table ({e})", file=src) from None
    if text is None:
        sp = summary_path(p)
        if not sp.is_file():
            return None
        src = str(sp)
        text = sp.read_text(encoding="utf-8")
    try:
        out = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"bad summary JSON: {e.msg}", file=src, line=e.lineno, column=e.colno) from None
    if not isinstance(out, dict):
        raise InputError("bad summary JSON: not an object", file=src)
    return out
