"""CSV text of table rows: every value as Python's repr gives it, computed for whole blocks.

Floats get the shortest decimal that reads back to the same double; the ``line`` column is
written as an integer (``docs/formats.md``). Two engines give the same bytes: a compiled loop
(numba, :mod:`._csv_kernel`, the default where numba is installed) and the numpy reference below
(``engine="numpy"``, and wherever numba is missing).

>>> format_csv_rows(np.array([[0.1, 3.0, -0.0], [1e-05, 12.0, 2.5e300]]))
b'0.1,3,-0.0\\n1e-05,12,2.5e+300\\n'
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from typing import Any, Iterator

import numpy as np

from .._numba import use_compiled
from ..table import LINE_COLUMN
from . import _csv_kernel

__all__ = ["format_csv_rows", "csv_blocks", "format_into", "integral", "CSV_BLOCK_ROWS", "KERNEL_BLOCK_ROWS"]

#: Rows formatted per block by the csv writer: small enough that the block's temporaries stay in
#: the CPU cache (measured fastest on the 2-core reference machine, benchmarks/bench_writers.py).
CSV_BLOCK_ROWS = 512
#: Rows formatted per call of the compiled kernel (its buffer: 25 bytes per field, 820 kB, stays
#: in the L2 cache; blocks of 256 to 4,096 rows formatted bench_writers' table equally fast).
KERNEL_BLOCK_ROWS = 1024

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
# The result is byte-for-byte Python's repr (tests/io/test_csv_text.py checks it on random doubles).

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


#: The error of a table chunk whose line column (an integer column) is not whole numbers.
NOT_INTEGRAL = "the 'line' column holds a value that is not a finite integer"


def integral(values: np.ndarray) -> bool:
    """Whether every value is a whole number below 2**62 in magnitude (so, finite)."""
    c = np.ascontiguousarray(values)  # one pass over a strided column, then contiguous ones
    return bool(np.array_equal(np.rint(c), c) and (c.size == 0 or (-2.0**62 < c.min() and c.max() < 2.0**62)))


@functools.cache
def _kernel_tables() -> tuple[np.ndarray, ...]:
    """The kernel's tables: the reference's powers of ten (ph, pl, phh, phl) and its own
    (``_csv_kernel.tables``)."""
    tab = _csv_tables()
    return (tab["ph"], tab["pl"], tab["phh"], tab["phl"], *_csv_kernel.tables())


def _compiled_blocks(rows: np.ndarray, int_column: int | None) -> Iterator[bytes]:
    """The compiled kernel's text of rows, block by block; the fields it leaves undecided (rare)
    filled with repr here, a block's at once."""
    ncol = rows.shape[1]
    nb = min(KERNEL_BLOCK_ROWS, rows.shape[0]) * ncol
    buf = np.empty(nb * _csv_kernel.FIELD_BYTES, dtype=np.uint8)
    odd_field = np.empty(nb, dtype=np.int64)
    odd_at = np.empty(nb, dtype=np.int64)
    tables = _kernel_tables()
    icol = -1 if int_column is None else int(int_column)
    for i in range(0, rows.shape[0], KERNEL_BLOCK_ROWS):
        x2 = np.ascontiguousarray(rows[i:i + KERNEL_BLOCK_ROWS], dtype=np.float64)
        end, nodd = _csv_kernel.format_rows(x2, x2.view(_U64), icol, *tables, buf, odd_field, odd_at)
        if not nodd:
            yield buf[:end].tobytes()
            continue
        flat = x2.ravel()
        parts, prev = [], 0
        for f, at in zip(odd_field[:nodd].tolist(), odd_at[:nodd].tolist()):
            v = float(flat[f])
            parts += [buf[prev:at].tobytes(), (str(int(v)) if f % ncol == icol and math.isfinite(v)
                                               else repr(v)).encode()]
            prev = at
        parts.append(buf[prev:end].tobytes())
        yield b"".join(parts)


def _fill_odd(x2: np.ndarray, icol: int, out: np.ndarray, pos: int, end: int, odd_field: np.ndarray,
              odd_at: np.ndarray, nodd: int) -> int:
    """The fields the kernel left undecided (rare) filled with repr, in place: out[pos:end] holds
    the kernel's text of block x2 (odd_at: offsets from pos); returns the new end."""
    flat = x2.ravel()
    parts, prev = [], pos
    for f, at in zip(odd_field[:nodd].tolist(), odd_at[:nodd].tolist()):
        v = float(flat[f])
        parts += [out[prev:pos + at].tobytes(), (str(int(v)) if f % x2.shape[1] == icol and math.isfinite(v)
                                                 else repr(v)).encode()]
        prev = pos + at
    parts.append(out[prev:end].tobytes())
    text = b"".join(parts)
    out[pos:pos + len(text)] = np.frombuffer(text, dtype=np.uint8)
    return pos + len(text)


def format_into(rows: np.ndarray, int_column: int | None, out: np.ndarray, pos: int, engine: str = "auto",
                scratch: np.ndarray | None = None) -> int:
    """The CSV text of float64 rows (n, ncol) (unchecked) written into the ``uint8`` buffer ``out``
    from ``pos`` (room needed: n * ncol * ``_csv_kernel.FIELD_BYTES`` bytes); returns where the
    text ends. The same bytes as :func:`csv_blocks` (``engine`` likewise), without a bytes object
    per block: the compiled kernel writes into ``out`` itself. ``scratch``: an int64 array of
    2 * n * ncol values or more, reused between calls (None: allocated here)."""
    n, ncol = rows.shape
    if not n:
        return pos
    if not use_compiled(engine, _csv_kernel.format_rows, n):
        for text in csv_blocks(rows, int_column, "numpy"):
            out[pos:pos + len(text)] = np.frombuffer(text, dtype=np.uint8)
            pos += len(text)
        return pos
    x2 = np.ascontiguousarray(rows, dtype=np.float64)
    if scratch is None or scratch.size < 2 * n * ncol:
        scratch = np.empty(2 * n * ncol, dtype=np.int64)
    odd_field, odd_at = scratch[:n * ncol], scratch[n * ncol:2 * n * ncol]
    icol = -1 if int_column is None else int(int_column)
    end, nodd = _csv_kernel.format_rows(x2, x2.view(_U64), icol, *_kernel_tables(), out[pos:], odd_field, odd_at)
    if not nodd:
        return pos + end
    return _fill_odd(x2, icol, out, pos, pos + end, odd_field, odd_at, nodd)


def csv_blocks(rows: np.ndarray, int_column: int | None, engine: str = "auto") -> Iterator[bytes]:
    """The CSV text of float64 rows (n, ncol), a block of rows at a time (unchecked).

    ``engine`` (``orthoglide_cam._numba.ENGINES``): "auto" (tiered: the numpy reference until the
    rows it formatted in this process pass the kernel's threshold, then the compiled kernel,
    :data:`KERNEL_BLOCK_ROWS` rows a block; at once if numba's cache holds it), "compiled" (an
    error without numba), or "numpy" (the reference, :data:`CSV_BLOCK_ROWS` rows a block); the
    same bytes either way."""
    if use_compiled(engine, _csv_kernel.format_rows, rows.shape[0]) and rows.shape[0]:
        yield from _compiled_blocks(rows, int_column)
        return
    for i in range(0, rows.shape[0], CSV_BLOCK_ROWS):
        yield _format_block(np.ascontiguousarray(rows[i:i + CSV_BLOCK_ROWS]), int_column)


def format_csv_rows(rows: np.ndarray, *, int_column: int | None = LINE_COLUMN, engine: str = "auto") -> bytes:
    """CSV text (no header) of a float64 array (n, ncol): every value as Python's repr would give.

    Floats get the shortest decimal that reads back to the same double ("0.1", "1e-05",
    "-0.0", "nan", "inf"); column ``int_column`` (the table's ``line``) is written as an integer.
    Rows end with "\\n". ``engine``: see :func:`csv_blocks`.
    """
    rows = np.asarray(rows, dtype=np.float64)
    if rows.ndim != 2:
        raise ValueError(f"rows must be 2-D, got shape {rows.shape}")
    if int_column is not None and not integral(rows[:, int_column]):
        raise ValueError("the integer column holds a value that is not a finite integer")
    return b"".join(csv_blocks(rows, int_column, engine))
