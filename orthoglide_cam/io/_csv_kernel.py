"""The csv formatter compiled (numba): every value's shortest round-trip digits, value by value.

The same algorithm as the numpy reference (:func:`orthoglide_cam.io.csv_text._format_block`,
whose header comment explains it) run value by value over a block's rows, the bytes written
straight into a preallocated ``uint8`` buffer. A few rows at a time (:data:`_ROWS`) go through
three passes over their fields (1, 2, then 3 and 4), each a short loop whose iterations do not
depend on each other but through the text's length (so that the processor overlaps many fields'
arithmetic), indexed by unsigned integers (no negative index fix-ups):

1. 17 exact significant digits ``T = |x| * 10**s = D + r`` from a double-double product with the
   same power-of-ten tables (``ph + pl``, and ``ph`` split in ``phh + phl``); the decimal
   exponent from two tables of the binary exponent (its estimate, and the power of ten that
   tells whether it is one less), checked and corrected by the range of ``D`` as in the reference;
2. the correctly rounded 15- or 16-digit decimal if it provably reads back to ``x`` (its distance
   to ``T`` below half the gap to the neighbouring double), else the 17 digits: every decision
   the sign of an integer (the distances in units of 2**-40 of the 17th digit), taken as a mask
   by a shift, so no branch on the digits;
3. the digits (left-aligned on 17 places) as ASCII words, four at a time from a table of
   "0000" to "9999"; their number without trailing zeros from the words' '0' bytes, no division;
4. repr's layout: fixed notation for decimal exponents -4 to 15, else ``d.ddde+XX``, written a
   word (8 bytes) at a time, the '.' inserted into a word by masks.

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
_SCALE = 2.0**40  # the unit of the shortest-digit decisions: 2**-40 of the 17th digit
_MARGIN_I = int(_MARGIN * _SCALE)  # the margin in that unit
_S5, _S10, _S100, _SHALF = 5 << 40, 10 << 40, 100 << 40, 1 << 39  # 5, 10, 100, 1/2 in that unit
_BIG5 = _S5 - 2 * _MARGIN_I  # half the gap above it: both 16-digit candidates, 5 units away, may read back
_ROWS = 4  # rows formatted together, pass by pass (2 to 16 were within a few percent)
_SPLIT = 134217729.0
_LOG10_2 = 0.30102999566398120
_RINT = 6755399441055744.0  # 1.5 * 2**52
_MANT = np.uint64((1 << 52) - 1)
_P16, _P17 = 10**16, 10**17
_DIGITS, _ZERO, _INF, _NAN, _INT, _ODD = range(6)  # the kinds of field
_ZEROS8 = np.uint64(int.from_bytes(b"0.000000", "little"))  # the word of "0.000000"


def p10_table() -> np.ndarray:
    """10**k correctly rounded (Python's float of "1eK"), k = -P10_OFF..P10_OFF."""
    return np.array([float(f"1e{k}") for k in range(-P10_OFF, P10_OFF + 1)])


def tables() -> tuple[np.ndarray, ...]:
    """The kernel's own tables (its caller builds them once): for each binary exponent field of a
    double, ``x0_eb`` (floor(log10 a), or one less), ``p10_eb`` (10 ** (x0_eb + 1): a at or above
    it, x0_eb is one less) and ``ulp`` (the gap between doubles); ``tab4[k]``: the 4 ASCII digits
    of k < 10**4 in one uint32, the first in the low byte."""
    eb = np.arange(2048)
    x0_eb = np.floor((eb - 1023) * _LOG10_2).astype(np.int64)
    p10_eb = p10_table()[np.clip(x0_eb + 1 + P10_OFF, 0, 2 * P10_OFF)]
    ulp = np.ldexp(1.0, eb - 1075)
    k = np.arange(10000)
    tab4 = sum((48 + k // 10 ** (3 - i) % 10) << (8 * i) for i in range(4)).astype(np.uint32)
    return x0_eb, p10_eb, ulp, tab4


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


def _words17(a, lz8, tab4):  # pragma: no cover - compiled
    """The 17 decimal digits of 10**16 <= a < 10**17 (or 0) as ASCII in three words, the first
    digit in the low byte of the first (the third holds the 17th digit only), and how many are
    left when the trailing zeros are dropped. ``tab4[k]``: the 4 ASCII digits of k < 10**4 in
    one uint32; ``lz8[k]``: the zero bits above the highest one of an 8-bit mask (8 for 0)."""
    u = np.uint64(a)
    d0 = u // np.uint64(10**16)
    rem = u - d0 * np.uint64(10**16)
    hi = rem // np.uint64(100000000)
    lo = rem - hi * np.uint64(100000000)
    h1 = hi // np.uint64(10000)
    l1 = lo // np.uint64(10000)
    w1 = np.uint64(tab4[h1]) | (np.uint64(tab4[hi - h1 * np.uint64(10000)]) << np.uint64(32))
    w2 = np.uint64(tab4[l1]) | (np.uint64(tab4[lo - l1 * np.uint64(10000)]) << np.uint64(32))
    m2 = _nonzero8(w2)  # the digits 10 to 17 that are not '0'
    nd = 17 - lz8[m2] - np.int64(m2 == np.uint64(0)) * lz8[_nonzero8(w1)]
    return ((np.uint64(48) + d0) | (w1 << np.uint64(8)), (w1 >> np.uint64(56)) | (w2 << np.uint64(8)),
            w2 >> np.uint64(56), nd)


def _nonzero8(w):  # pragma: no cover - compiled
    """An 8-bit mask of the digits of ASCII word w (8 digits) that are not '0', bit k for byte k:
    each byte's '0' is cleared, 0x7F added (no carry into the next byte), the high bits gathered
    by one multiplication."""
    y = ((w ^ np.uint64(0x3030303030303030)) + np.uint64(0x7F7F7F7F7F7F7F7F)) & np.uint64(0x8080808080808080)
    return (y * np.uint64(0x02040810204081)) >> np.uint64(56)


def _insert_dot(w, p, lo):  # pragma: no cover - compiled
    """Word w with a '.' inserted before its byte p (0 <= p <= 7; the bytes from p on moved one
    place up, the last one out). ``lo[k]``: the word of k low bytes set."""
    up = np.uint64(p)
    return (w & lo[up]) | (np.uint64(46) << (up << np.uint64(3))) | ((w << np.uint64(8)) & ~lo[up + np.uint64(1)])


def _format_rows(x2, xb, int_col, ph, pl, phh, phl, x0_eb, p10_eb, ulp, tab4, out, odd_field, odd_at):  # pragma: no cover - compiled
    """CSV text of block x2 (n, ncol) (xb: its bits) into out; column int_col (-1: none) as an
    integer. Returns (bytes written, number of undecided fields listed in odd_field, odd_at).

    A few rows at a time (:data:`_ROWS`), in the module docstring's passes over their fields:
    the 17 digits of every field as if it were in range (no branch), the shortest digits and
    each field's kind, the bytes."""
    n, ncol = x2.shape
    p10i = np.empty(19, dtype=np.int64)
    p10i[0] = 1
    for k in range(1, 19):
        p10i[k] = p10i[k - 1] * 10
    pairs = np.empty(200, dtype=np.uint8)
    for k in range(100):
        pairs[2 * k], pairs[2 * k + 1] = 48 + k // 10, 48 + k % 10
    lz8 = np.empty(256, dtype=np.int64)  # zero bits above an 8-bit mask's highest one
    lz8[0] = 8
    for k in range(1, 256):
        lz8[k] = 7 - np.int64(math.floor(math.log2(k)))
    lo = np.empty(9, dtype=np.uint64)  # lo[k]: the k low bytes set
    lo[0] = 0
    for k in range(1, 9):
        lo[k] = (lo[k - 1] << np.uint64(8)) | np.uint64(255)
    m = _ROWS * ncol
    d17 = np.empty(m, dtype=np.int64)  # the 17 digits, then the shortest left-aligned on 17 (0: undecided)
    r17 = np.empty(m)  # what is left over,
    ulps = np.empty(m)  # the gap to the next double in units of the 17th digit,
    expo = np.empty(m, dtype=np.int64)  # the decimal exponent of the leading digit (an integer's digits),
    isfast = np.empty(m, dtype=np.bool_)  # whether it is in range
    kind = np.empty(m, dtype=np.int64)  # _DIGITS, _ZERO, _INF, _NAN, _INT or _ODD
    ival = np.empty(m, dtype=np.int64)  # an integer's value
    xf, xbf = x2.reshape(n * ncol), xb.reshape(n * ncol)
    pos = 0
    nodd = 0
    for i0 in range(0, n, _ROWS):
        i1 = min(n, i0 + _ROWS)
        nt = (i1 - i0) * ncol
        f0 = i0 * ncol
        for t in range(nt):  # 17 digits of every field, as if it were in range (no branch)
            ut, uf = np.uint64(t), np.uint64(f0 + t)  # (unsigned indices: no negative index fix-up)
            a = abs(xf[uf])
            fast = (a >= _FAST_MIN) & (a <= _FAST_MAX)
            a = a if fast else 1.0
            eb = np.uint64((xbf[uf] >> np.uint64(52)) & np.uint64(0x7FF)) if fast else np.uint64(1023)
            x0 = x0_eb[eb] + np.int64(a >= p10_eb[eb])  # floor(log10 a)
            k = np.uint64((16 - S_MIN) - x0)  # T = a * 10**(16 - x0)
            h = ph[k]
            D, r = _digits17(a, h, pl[k], phh[k], phl[k])
            d17[ut], r17[ut], expo[ut], ulps[ut] = D, r, x0, ulp[eb] * h
            isfast[ut] = fast
        if int_col >= 0:
            for t in range(int_col, nt, ncol):
                isfast[t] = False
        for t in range(nt):  # the shortest digits, each field's kind
            ut, uf = np.uint64(t), np.uint64(f0 + t)
            if isfast[ut]:
                D, r, x0 = d17[ut], r17[ut], expo[ut]
                if D < _P16 or D >= _P17:  # a rounded power of ten misled the comparison
                    x0 += 1 if D >= _P17 else -1
                    k = (16 - S_MIN) - x0
                    a = abs(xf[uf])
                    D, r = _digits17(a, ph[k], pl[k], phh[k], phl[k])
                    ulps[ut] = ulp[np.int64((xbf[uf] >> np.uint64(52)) & np.uint64(0x7FF))] * ph[k]
                # The shortest digits that read back (the reference's step 2), every distance in
                # units of 2**-40 of the 17th digit, as an integer (the conversions err by a unit,
                # the arithmetic before them by < 1e-14 of the 17th digit: far below the margin).
                # A sign is a decision, taken by a shift; a distance within the margin leaves the
                # field undecided, so that every sign taken is the exact one.
                pow2 = (xbf[uf] & _MANT) == np.uint64(0)  # x a power of two: the gap below is half
                R = np.int64(r * _SCALE)
                HU = np.int64(ulps[ut] * (0.5 * _SCALE))  # half the gap to the next double up
                HD = HU - ((HU >> 1) & -np.int64(pow2))  # and down
                u = np.uint64(D)
                q1 = u // np.uint64(10)
                q2 = u // np.uint64(100)
                t1 = (np.int64(u - q1 * np.uint64(10)) << 40) + R  # T mod 10
                t2 = (np.int64(u - q2 * np.uint64(100)) << 40) + R  # T mod 100
                e_dn1 = t1 - HD  # < 0: the 16 digits rounded down read back
                e_up1 = t1 - (_S10 - HU)  # > 0: rounded up, they do
                e_5 = t1 - _S5  # > 0: up is the nearer
                e_dn2 = t2 - HD  # the same for 15 digits (hu < 11.2 units: down and up never
                e_up2 = t2 - (_S100 - HU)  # both read back, and their tie at 50 never matters)
                e_r = (R ^ (R >> 63)) - _SHALF  # |r| - 1/2 (within a unit): a tie of the 17 digits
                ok2 = (e_dn2 | -e_up2) >> 63  # -1: 15 digits read back
                ok1 = ((e_dn1 | -e_up1) & ~ok2) >> 63  # -1: 16 digits do, 15 do not
                MI = _MARGIN_I  # (e + MI) ^ (e - MI) < 0: |e| < MI
                near = (((e_dn1 + MI) ^ (e_dn1 - MI)) | ((e_up1 + MI) ^ (e_up1 - MI)) | ((e_dn2 + MI) ^ (e_dn2 - MI))
                        | ((e_up2 + MI) ^ (e_up2 - MI)) | (((e_5 + MI) ^ (e_5 - MI)) & (_BIG5 - HU))
                        | (((e_r + MI) ^ (e_r - MI)) & ~(ok1 | ok2)) | (D - _P16) | ((_P17 - 1) - D)) >> 63
                up1 = np.uint64(-e_up1 & (-e_5 | ~e_dn1)) >> np.uint64(63)  # 1: up (down does not read back, or up is nearer)
                up2 = np.uint64(-e_up2) >> np.uint64(63)
                d16 = np.int64(q1 + up1) * 10
                d15 = np.int64(q2 + up2) * 100
                a17 = (D + (ok1 & (d16 - D)) + (ok2 & (d15 - D))) & ~near  # left-aligned on 17; 0: undecided
                c = np.int64(a17 == _P17)  # rounded up to 10**17: the digit 1, one place further left
                d17[ut] = a17 - c * (_P17 - _P16)
                expo[ut] = x0 + c
                kind[ut] = _DIGITS if a17 != 0 else _ODD
            else:
                d17[ut] = 0
                x = xf[uf]
                a = abs(x)
                kind[ut] = _ODD
                if t % ncol == int_col:
                    if a < 4.611686018427388e18:  # 2**62
                        iv = np.int64(np.rint(a))
                        nd = 1
                        while nd < 19 and iv >= p10i[nd]:
                            nd += 1
                        ival[ut], kind[ut] = iv, _INT
                        expo[ut] = nd
                elif x != x:
                    kind[ut] = _NAN
                elif a == np.inf:
                    kind[ut] = _INF
                elif x == 0.0:
                    kind[ut] = _ZERO
        t = 0
        for i in range(i0, i1):  # the bytes
            for j in range(ncol):
                ut = np.uint64(t)
                kj = kind[ut]
                if kj == _ODD:
                    odd_field[nodd] = i * ncol + j
                    odd_at[nodd] = pos
                    nodd += 1
                else:
                    # the sign: '-' written always, kept only where the value is negative (no branch)
                    out[np.uint64(pos)] = 45
                    pos += np.int64(xbf[np.uint64(f0 + t)] >> np.uint64(63)) & np.int64(kj != _NAN) & np.int64((kj != _INT) | (ival[ut] != 0))
                    if kj == _DIGITS:
                        w0, w1, w2, nd = _words17(d17[ut], lz8, tab4)
                        X = expo[ut]
                        if 0 <= X <= 15:  # ddd.ddd, at least one digit after the point
                            p = X + 1  # the '.' goes before digit p (of 0..16)
                            if p <= 7:
                                _store8(out, pos, _insert_dot(w0, p, lo))
                                _store8(out, pos + 8, (w0 >> np.uint64(56)) | (w1 << np.uint64(8)))
                                _store8(out, pos + 16, (w1 >> np.uint64(56)) | (w2 << np.uint64(8)))
                            else:
                                _store8(out, pos, w0)
                                if p <= 15:
                                    _store8(out, pos + 8, _insert_dot(w1, p - 8, lo))
                                    _store8(out, pos + 16, (w1 >> np.uint64(56)) | (w2 << np.uint64(8)))
                                else:
                                    _store8(out, pos + 8, w1)
                                    _store8(out, pos + 16, np.uint64(46) | (w2 << np.uint64(8)))
                            pos += (nd if nd > p + 1 else p + 1) + 1
                        elif -4 <= X <= -1:  # 0.000ddd
                            _store8(out, pos, _ZEROS8)  # "0.000000": its first -X + 1 bytes, the digits over the rest
                            pos += 1 - X
                            _store8(out, pos, w0)
                            _store8(out, pos + 8, w1)
                            out[np.uint64(pos + 16)] = np.uint8(w2)
                            pos += nd
                        else:  # d.ddde+XX
                            _store8(out, pos, _insert_dot(w0, 1, lo))
                            _store8(out, pos + 8, (w0 >> np.uint64(56)) | (w1 << np.uint64(8)))
                            out[np.uint64(pos + 16)] = np.uint8(w1 >> np.uint64(56))
                            out[np.uint64(pos + 17)] = np.uint8(w2)
                            pos += nd + np.int64(nd > 1)  # (one digit: the 'e' over the '.')
                            out[np.uint64(pos)] = 101
                            out[np.uint64(pos + 1)] = 45 if X < 0 else 43
                            ax = -X if X < 0 else X
                            ne = 3 if ax >= 100 else 2
                            _put(out, pos + 2, ax, ne, pairs)
                            pos += 2 + ne
                    elif kj == _INT:
                        _put(out, pos, ival[ut], expo[ut], pairs)
                        pos += expo[ut]
                    else:
                        if kj == _ZERO:
                            out[np.uint64(pos)], out[np.uint64(pos + 1)], out[np.uint64(pos + 2)] = 48, 46, 48
                        elif kj == _INF:
                            out[np.uint64(pos)], out[np.uint64(pos + 1)], out[np.uint64(pos + 2)] = 105, 110, 102
                        else:
                            out[np.uint64(pos)], out[np.uint64(pos + 1)], out[np.uint64(pos + 2)] = 110, 97, 110
                        pos += 3
                out[np.uint64(pos)] = 10 if j == ncol - 1 else 44
                pos += 1
                t += 1
    return pos, nodd


#: Each kernel's one signature, what the entry point calls, and its tier (``_numba.Kernels``).
_A = "float64[::1]"
_KERNELS = Kernels(globals(), {
    "_put": "(uint8[::1], int64, int64, int64, uint8[::1])",
    "_store8": "(uint8[::1], int64, uint64)",
    "_digits17": "(float64, float64, float64, float64, float64)",
    "_words17": "(int64, int64[::1], uint32[::1])",
    "_nonzero8": "(uint64,)",
    "_insert_dot": "(uint64, int64, uint64[::1])",
    "_format_rows": f"(float64[:, ::1], uint64[:, ::1], int64, {_A}, {_A}, {_A}, {_A}, int64[::1], {_A}, {_A}, "
                    "uint32[::1], uint8[::1], int64[::1], int64[::1])",
}, "the csv formatter's kernel", calls={"_words17": ("_nonzero8",),
                                           "_format_rows": ("_store8", "_put", "_digits17",
                                                            "_nonzero8", "_words17", "_insert_dot")},
    tiers={"_format_rows": 4e5})  # table rows: the reference formats about as many while it compiles
format_rows = _KERNELS.get("_format_rows")
