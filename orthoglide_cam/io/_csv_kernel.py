"""The csv formatter compiled (numba): every value's shortest round-trip digits, value by value.

The same algorithm as the numpy reference (:func:`orthoglide_cam.io.csv_text._format_block`,
whose header comment explains it) run value by value in one loop over a block's rows, the bytes
written straight into a preallocated ``uint8`` buffer (each row in passes over its fields: 1,
then 2, then 3, so that the processor overlaps the fields' independent arithmetic):

1. 17 exact significant digits ``T = |x| * 10**s = D + r`` from a double-double product with the
   same power-of-ten tables (``ph + pl``, and ``ph`` split in ``phh + phl``); the decimal
   exponent comes from the binary one and one comparison with ``p10`` (correctly rounded powers
   of ten), checked and corrected by the range of ``D`` as in the reference;
2. the correctly rounded 15- or 16-digit decimal if it provably reads back to ``x`` (its distance
   to ``T`` below half the gap to the neighbouring double), else the 17 digits; trailing zeros
   dropped;
3. repr's layout: fixed notation for decimal exponents -4 to 15, else ``d.ddde+XX``.

Fields it cannot decide (within 1e-9 units of the 17th digit of a decision boundary, a decimal
tie whose candidates may read back, magnitudes outside [1e-280, 1e280] but zero) are left
empty and listed (``odd_field``: their index in the
block, ``odd_at``: the byte offset where their text goes): the caller fills them with ``repr``.
Zeros, infinities and NaN are written here as repr writes them ("0.0", "-0.0", "inf", "-inf",
"nan"). ``tests/io/test_csv_text.py`` checks the bytes against the reference and against repr.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import Kernels

#: Bytes a field may take at most, its separator included ("-1.2345678901234567e-100,": 25; an
#: integer below 2**62 with its sign: 21).
FIELD_BYTES = 25
S_MIN = -270  # the power-of-ten tables (ph, pl, phh, phl) hold 10**s for s = S_MIN, S_MIN + 1, ...
P10_OFF = 300  # p10[k + P10_OFF] = 10.0**k (correctly rounded), k = -300..300
_FAST_MIN, _FAST_MAX = 1e-280, 1e280
_MARGIN = 1e-9
_SPLIT = 134217729.0
_LOG10_2 = 0.30102999566398120
_RINT = 6755399441055744.0  # 1.5 * 2**52
_MANT = np.uint64((1 << 52) - 1)
_P15, _P16, _P17 = 10**15, 10**16, 10**17
_DIGITS, _ZERO, _INF, _NAN, _INT, _ODD = range(6)  # the kinds of field
_ZEROS8 = np.uint64(int.from_bytes(b"0.000000", "little"))  # the word of "0.000000"


def p10_table() -> np.ndarray:
    """10**k correctly rounded (Python's float of "1eK"), k = -P10_OFF..P10_OFF."""
    return np.array([float(f"1e{k}") for k in range(-P10_OFF, P10_OFF + 1)])


def _put(out, pos, v, n, pairs):  # pragma: no cover - compiled
    """The n last decimal digits of v >= 0 (leading zeros included) at out[pos:pos + n], two at
    a time (``pairs``: "000102...99")."""
    u = np.uint64(v)
    p = pos + n - 1
    while p > pos:
        q = u // np.uint64(100)
        d = np.int64(u - q * np.uint64(100)) * 2
        out[p - 1] = pairs[d]
        out[p] = pairs[d + 1]
        u = q
        p -= 2
    if p == pos:
        out[p] = 48 + np.int64(u % np.uint64(10))


def _ascii8(u):  # pragma: no cover - compiled
    """The 8 decimal digits of 0 <= u < 10**8 as ASCII in one word, the first in its low byte:
    SWAR, the halves' quotients by 100, then the quarters' by 10, by multiplications that stay
    within their lanes (10486 / 2**20 and 103 / 2**10 are exact enough below 10**4 and 10**2)."""
    hi = u // np.uint64(10000)
    m = hi | ((u - hi * np.uint64(10000)) << np.uint64(32))  # two lanes of 4 digits
    h = ((m * np.uint64(10486)) >> np.uint64(20)) & np.uint64(0x0000007F0000007F)
    m2 = h | ((m - h * np.uint64(100)) << np.uint64(16))  # four lanes of 2 digits
    t = ((m2 * np.uint64(103)) >> np.uint64(10)) & np.uint64(0x000F000F000F000F)
    return (t | ((m2 - t * np.uint64(10)) << np.uint64(8))) + np.uint64(0x3030303030303030)


def _store8(out, pos, w):  # pragma: no cover - compiled
    """The word w's 8 bytes at out[pos:pos + 8], low byte first (unsigned indices: no negative
    index fix-up, so the compiler may merge the stores)."""
    p = np.uint64(pos)
    out[p] = np.uint8(w & np.uint64(255))
    out[p + np.uint64(1)] = np.uint8((w >> np.uint64(8)) & np.uint64(255))
    out[p + np.uint64(2)] = np.uint8((w >> np.uint64(16)) & np.uint64(255))
    out[p + np.uint64(3)] = np.uint8((w >> np.uint64(24)) & np.uint64(255))
    out[p + np.uint64(4)] = np.uint8((w >> np.uint64(32)) & np.uint64(255))
    out[p + np.uint64(5)] = np.uint8((w >> np.uint64(40)) & np.uint64(255))
    out[p + np.uint64(6)] = np.uint8((w >> np.uint64(48)) & np.uint64(255))
    out[p + np.uint64(7)] = np.uint8(w >> np.uint64(56))


def _put17(out, pos, a):  # pragma: no cover - compiled
    """The 17 decimal digits of 0 <= a < 10**17 (leading zeros included) at out[pos:pos + 17]:
    a fixed sequence, no loop whose length depends on the value (so no branch mispredicted)."""
    u = np.uint64(a)
    d0 = u // np.uint64(10**16)
    rem = u - d0 * np.uint64(10**16)
    hi = rem // np.uint64(100000000)
    out[pos] = 48 + np.int64(d0)
    _store8(out, pos + 1, _ascii8(hi))
    _store8(out, pos + 9, _ascii8(rem - hi * np.uint64(100000000)))


def _digits17(a, ph, pl, phh, phl):  # pragma: no cover - compiled
    """a * 10**s = D + r (10**s = ph + pl, ph = phh + phl): D an integer, |r| <= 1/2 (the
    reference's _digits17)."""
    c = a * _SPLIT
    ah = c - (c - a)
    al = a - ah
    p = a * ph
    err = ((ah * phh - p) + ah * phl + al * phh) + al * phl
    lo = err + a * pl
    kk = (lo + _RINT) - _RINT  # lo rounded to an integer, ties to even (|lo| < 2**51)
    return np.int64(p) + np.int64(kk), lo - kk


def _shortest(D, r, ulp_s, pow2):  # pragma: no cover - compiled
    """The shortest digits of T = D + r (17 digits) that read back: (digits, their number, 1 if
    rounding carried into an 18th place on the left else 0); (0, 0, 0) when undecided. ``ulp_s``:
    the gap to the next double up in units of T's last digit; ``pow2``: x is a power of two.
    (Bitwise operators, not ``and``/``or``: no branch on the data but the rare undecided case.)"""
    hu = ulp_s * 0.5
    hd = hu - (ulp_s * 0.25) * pow2
    hdm, hdp, hum, hup = hd - _MARGIN, hd + _MARGIN, hu - _MARGIN, hu + _MARGIN
    u = np.uint64(D)
    q1 = u // np.uint64(10)
    t1 = np.float64(np.int64(u - q1 * np.uint64(10))) + r  # T mod 10 (via int64: a cheaper conversion)
    q2 = u // np.uint64(100)
    t2 = np.float64(np.int64(u - q2 * np.uint64(100))) + r  # T mod 100
    dn1 = t1 < hdm
    up1 = t1 > 10.0 - hum
    dn2 = t2 < hdm
    up2 = t2 > 100.0 - hum
    # Undecided: a comparison within the margin, or a decimal tie that matters. (The reference
    # hands every tie to repr. A tie of T mod 10 = 5 or T mod 100 = 50 matters only if its two
    # candidates, 5 or 50 units away, may be close enough to read back; one of r = +-1/2 only if
    # the 17 digits are kept: t1 and t2 are the same for D and D + 1.)
    odd = ((dn1 ^ (t1 < hdp)) | (up1 ^ (t1 > 10.0 - hup)) | ((abs(t1 - 5.0) < _MARGIN) & (hup > 5.0 - _MARGIN))
           | (dn2 ^ (t2 < hdp)) | (up2 ^ (t2 > 100.0 - hup)) | ((abs(t2 - 50.0) < _MARGIN) & (hup > 50.0 - _MARGIN))
           | ((abs(abs(r) - 0.5) < _MARGIN) & (not (dn1 | up1 | dn2 | up2))))
    if odd:
        return np.int64(0), 0, 0
    ok1 = dn1 | up1
    ok2 = dn2 | up2
    d16 = np.int64(q1) + np.int64(up1 & ((t1 > 5.0) | (not dn1)))
    d15 = np.int64(q2) + np.int64(up2 & ((t2 > 50.0) | (not dn2)))
    o2 = np.int64(ok2)  # arithmetic, not branches: the choice is the data's
    o1 = np.int64(ok1) & (1 - o2)
    ds = D + o1 * (d16 - D) + o2 * (d15 - D)
    nd = 17 - o1 - 2 * o2
    top = _P17 - o1 * (_P17 - _P16) - o2 * (_P17 - _P15)
    carry = 0
    if ds == top:  # rounded up to 10**nd: the digit 1, one place further left
        ds, nd, carry = np.int64(1), 1, 1
    v = np.uint64(ds)
    q = v // np.uint64(10)
    while v == q * np.uint64(10):  # trailing zeros (unsigned: no floor-division fix-up)
        v = q
        q = v // np.uint64(10)
        nd -= 1
    return np.int64(v), nd, carry


def _format_rows(x2, xb, int_col, ph, pl, phh, phl, p10, out, odd_field, odd_at):  # pragma: no cover - compiled
    """CSV text of block x2 (n, ncol) (xb: its bits) into out; column int_col (-1: none) as an
    integer. Returns (bytes written, number of undecided fields listed in odd_field, odd_at).

    Row by row in passes over its fields: the 17 digits of every field as if it were in range
    (no branch), then the shortest digits and each field's kind, then the bytes."""
    n, ncol = x2.shape
    p10i = np.empty(19, dtype=np.int64)
    p10i[0] = 1
    for k in range(1, 19):
        p10i[k] = p10i[k - 1] * 10
    pairs = np.empty(200, dtype=np.uint8)
    for k in range(100):
        pairs[2 * k], pairs[2 * k + 1] = 48 + k // 10, 48 + k % 10
    ulp = np.empty(2048)  # the gap between doubles of each binary exponent field
    for k in range(2048):
        ulp[k] = math.ldexp(1.0, k - 1075)
    dig = np.empty(ncol, dtype=np.int64)  # one row's digits,
    ndig = np.empty(ncol, dtype=np.int64)  # their number,
    expo = np.empty(ncol, dtype=np.int64)  # the decimal exponent of the leading one,
    kind = np.empty(ncol, dtype=np.int64)  # _DIGITS, _ZERO, _INF, _NAN, _INT or _ODD
    d17 = np.empty(ncol, dtype=np.int64)  # the first pass's 17 digits,
    r17 = np.empty(ncol)  # what is left over,
    ulps = np.empty(ncol)  # the gap to the next double in units of the 17th digit,
    isfast = np.empty(ncol, dtype=np.bool_)  # whether it is in range
    pos = 0
    nodd = 0
    for i in range(n):
        for j in range(ncol):  # 17 digits of every field, as if it were in range (no branch)
            a = abs(x2[i, j])
            fast = (a >= _FAST_MIN) & (a <= _FAST_MAX) & (j != int_col)
            a = a if fast else 1.0
            eb = np.int64((xb[i, j] >> np.uint64(52)) & np.uint64(0x7FF)) if fast else 1023
            x0 = np.int64(math.floor((eb - 1023) * _LOG10_2))  # floor(log10 a), or one less
            x0 += np.int64(a >= p10[x0 + 1 + P10_OFF])
            k = (16 - S_MIN) - x0  # T = a * 10**(16 - x0)
            D, r = _digits17(a, ph[k], pl[k], phh[k], phl[k])
            d17[j], r17[j], expo[j], ulps[j] = D, r, x0, ulp[eb] * ph[k]
            isfast[j] = fast
        for j in range(ncol):
            if isfast[j]:
                D, r, x0 = d17[j], r17[j], expo[j]
                if D < _P16 or D >= _P17:  # a rounded power of ten misled the comparison
                    x0 += 1 if D >= _P17 else -1
                    k = (16 - S_MIN) - x0
                    a = abs(x2[i, j])
                    D, r = _digits17(a, ph[k], pl[k], phh[k], phl[k])
                    ulps[j] = ulp[np.int64((xb[i, j] >> np.uint64(52)) & np.uint64(0x7FF))] * ph[k]
                ds, nd, carry = np.int64(0), 0, 0
                if _P16 <= D < _P17:
                    ds, nd, carry = _shortest(D, r, ulps[j], (xb[i, j] & _MANT) == np.uint64(0))
                dig[j], ndig[j], expo[j] = ds, nd, x0 + carry
                kind[j] = _DIGITS if nd > 0 else _ODD
                continue
            x = x2[i, j]
            a = abs(x)
            kind[j] = _ODD
            if j == int_col:
                if a < 4.611686018427388e18:  # 2**62
                    iv = np.int64(np.rint(a))
                    nd = 1
                    while nd < 19 and iv >= p10i[nd]:
                        nd += 1
                    dig[j], ndig[j], kind[j] = iv, nd, _INT
            elif x != x:
                kind[j] = _NAN
            elif a == np.inf:
                kind[j] = _INF
            elif x == 0.0:
                kind[j] = _ZERO
        for j in range(ncol):
            kj = kind[j]
            if kj == _ODD:
                odd_field[nodd] = i * ncol + j
                odd_at[nodd] = pos
                nodd += 1
            else:
                # the sign: '-' written always, kept only where the value is negative (no branch)
                out[pos] = 45
                pos += np.int64(xb[i, j] >> np.uint64(63)) & np.int64(kj != _NAN) & np.int64((kj != _INT) | (dig[j] != 0))
                if kj == _DIGITS:
                    ds, nd, X = dig[j], ndig[j], expo[j]
                    a17 = ds * p10i[17 - nd]  # the digits left-aligned on 17 (zeros after them)
                    if 0 <= X <= 15:  # ddd.ddd, at least one digit after the point
                        nint = X + 1
                        nall = nd if nd > nint + 1 else nint + 1
                        _put17(out, pos + 1, a17)  # the digits, one place right
                        for q in range(pos, pos + nint):  # the integer part one place left
                            out[q] = out[q + 1]
                        out[pos + nint] = 46
                        pos += nall + 1
                    elif -4 <= X <= -1:  # 0.000ddd
                        _store8(out, pos, _ZEROS8)  # "0.000000": its first -X + 1 bytes, the digits over the rest
                        pos += 1 - X
                        _put17(out, pos, a17)
                        pos += nd
                    else:  # d.ddde+XX
                        _put17(out, pos + 1, a17)
                        out[pos] = out[pos + 1]
                        out[pos + 1] = 46  # overwritten by the 'e' when there is one digit only
                        pos += nd + np.int64(nd > 1)
                        out[pos] = 101
                        out[pos + 1] = 45 if X < 0 else 43
                        ax = -X if X < 0 else X
                        ne = 3 if ax >= 100 else 2
                        _put(out, pos + 2, ax, ne, pairs)
                        pos += 2 + ne
                elif kj == _INT:
                    _put(out, pos, dig[j], ndig[j], pairs)
                    pos += ndig[j]
                else:
                    if kj == _ZERO:
                        out[pos], out[pos + 1], out[pos + 2] = 48, 46, 48
                    elif kj == _INF:
                        out[pos], out[pos + 1], out[pos + 2] = 105, 110, 102
                    else:
                        out[pos], out[pos + 1], out[pos + 2] = 110, 97, 110
                    pos += 3
            out[pos] = 10 if j == ncol - 1 else 44
            pos += 1
    return pos, nodd


#: Each kernel's one signature, what the entry point calls, and its tier (``_numba.Kernels``).
_A = "float64[::1]"
_KERNELS = Kernels(globals(), {
    "_put": "(uint8[::1], int64, int64, int64, uint8[::1])",
    "_ascii8": "(uint64,)",
    "_store8": "(uint8[::1], int64, uint64)",
    "_put17": "(uint8[::1], int64, int64)",
    "_digits17": "(float64, float64, float64, float64, float64)",
    "_shortest": "(int64, float64, float64, boolean)",
    "_format_rows": f"(float64[:, ::1], uint64[:, ::1], int64, {_A}, {_A}, {_A}, {_A}, {_A}, "
                    "uint8[::1], int64[::1], int64[::1])",
}, "the csv formatter's kernel", calls={"_put17": ("_ascii8", "_store8"),
                                           "_format_rows": ("_ascii8", "_store8", "_put17", "_put", "_digits17", "_shortest")},
    tiers={"_format_rows": 4e5})  # table rows: the reference formats about as many while it compiles
format_rows = _KERNELS.get("_format_rows")
