"""The csv formatter: every field byte for byte Python's repr, the line column an integer; the
compiled kernel's bytes equal the numpy reference's."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orthoglide_cam import _numba
from orthoglide_cam.io import _csv_kernel, csv_text, format_csv_rows

#: The engines run here: the numpy reference always, the compiled kernel where numba is installed.
ENGINES = ["numpy"] + (["compiled"] if _numba.AVAILABLE else [])
needs_numba = pytest.mark.skipif(not _numba.AVAILABLE, reason="numba not installed")

TRICKY = [
    0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 0.5, 1e-5, 1e-4, 9.999999999999999e-5, 1e15, 1e16,
    9999999999999998.0, 1e22, 1e23, 1e-7, 123456.0, 2.0**52, 2.0**53, 2.0**53 + 2, 2.0**63, 2.0**-1074,
    5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308, 1e-280, 1e280,
    9.999999999999999e279, 1.0000000000000001e-280, 987947971728212.25, 5.4320884885483776e16,
    0.0006666666666666666, 299792458.0, 6.02214076e23, 1.2345678901234567e-10, 4.35e-6, 1.5e300,
    float("nan"), float("inf"), float("-inf"), 7.0e-17, -1.3877787807814457e-17,
]  # fmt: skip


def check_fields(a: np.ndarray, int_column=None, engine="auto"):
    text = format_csv_rows(a, int_column=int_column, engine=engine).decode()
    rows = text.split("\n")
    assert rows[-1] == ""
    rows = rows[:-1]
    assert len(rows) == a.shape[0]
    for i, row in enumerate(rows):
        fields = row.split(",")
        assert len(fields) == a.shape[1]
        for j, s in enumerate(fields):
            v = float(a[i, j])
            if j == int_column:
                assert s == str(int(v))
                continue
            assert s == repr(v), (i, j, s, repr(v))
            back = float(s)
            assert (np.isnan(back) and np.isnan(v)) or np.float64(back).view(np.uint64) == np.float64(v).view(np.uint64)


@pytest.mark.parametrize("engine", ENGINES)
def test_csv_fields_are_python_repr_on_tricky_values(engine):
    a = np.array(TRICKY + [-x for x in TRICKY])
    a = np.resize(a, (a.size // 4 + 1) * 4).reshape(-1, 4)
    check_fields(a, engine=engine)


#: Rows of the random tables checked field by field against repr (in Python, 10 us a field): 1,000
#: rows (32,000 values: NaNs and subnormals among the bit patterns, some 16 of each; infinities are
#: TRICKY's) in the fast tier, 3,000 in the slow.
ROWS = [1000, pytest.param(3000, marks=pytest.mark.slow)]


@pytest.mark.parametrize("n", ROWS)
@pytest.mark.parametrize("engine", ENGINES)
def test_csv_fields_are_python_repr_on_random_bit_patterns(engine, n):
    rng = np.random.default_rng(7)
    a = rng.integers(0, 2**64, size=(n, 32), dtype=np.uint64).view(np.float64)
    assert np.isnan(a).any() and (np.abs(a[np.isfinite(a)]) < 2.2250738585072014e-308).any()
    check_fields(a, engine=engine)


@pytest.mark.parametrize("n", ROWS)
@pytest.mark.parametrize("engine", ENGINES)
def test_csv_fields_are_python_repr_across_magnitudes(engine, n):
    rng = np.random.default_rng(11)
    a = rng.standard_normal((n, 32)) * 10.0 ** rng.integers(-30, 30, (n, 32))
    # values with few significant bits: exact decimal ties and midpoints between doubles
    a[::3] = np.round(a[::3] * 4) / 4 * 10.0 ** rng.integers(0, 18, a[::3].shape)
    a[1::7] = np.ldexp(1.0, rng.integers(-1000, 1000, a[1::7].shape))
    check_fields(a, engine=engine)


def round_trips_exactly(values):
    for engine in ENGINES:
        check_fields(np.array(values, dtype=np.float64).reshape(1, -1), engine=engine)


FLOAT_LISTS = st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=64)


@settings(max_examples=60, deadline=None)
@given(FLOAT_LISTS)
def test_csv_fields_round_trip_exactly(values):
    round_trips_exactly(values)


@pytest.mark.slow  # 200 more examples (other ones: hypothesis derives them from the test's name)
@settings(max_examples=200, deadline=None)
@given(FLOAT_LISTS)
def test_csv_fields_round_trip_exactly_long(values):
    round_trips_exactly(values)


@pytest.mark.parametrize("engine", ENGINES)
def test_csv_integer_column_and_layout(engine):
    a = np.array([[0.0, 0.0, -0.0], [1 / 1500, 12.0, 2.5e-7], [1.5, 123456789.0, -3.0], [-1e16, -0.0, 1e22],
                  [-7e-5, -7.0, 1234567890123456.8]])
    assert format_csv_rows(a, int_column=1, engine=engine) == (
        b"0.0,0,-0.0\n0.0006666666666666666,12,2.5e-07\n1.5,123456789,-3.0\n-1e+16,0,1e+22\n"
        b"-7e-05,-7,1234567890123456.8\n")
    with pytest.raises(ValueError):
        format_csv_rows(np.array([[0.0, 1.5]]), int_column=1, engine=engine)


def near_boundaries(rng, n: int) -> np.ndarray:
    """Doubles next to the formatter's decisions: short decimals (1 to 17 digits, any exponent)
    and the doubles either side of them, powers of ten and of two and theirs (the decimal
    exponent's estimate), doubles halfway-ish between short decimals (decimal ties), and the ends
    of the compiled range (1e-280, 1e280)."""
    digits = rng.integers(1, 18, n)
    mant = [int(rng.integers(1, 10)) * 10 ** int(d - 1) + int(rng.integers(0, 10 ** int(d - 1))) for d in digits]
    ex = rng.integers(-300, 300, n)
    short = np.array([float(f"{m}e{e}") for m, e in zip(mant, ex)])
    ties = np.array([float(f"{m}5e{e}") for m, e in zip(mant, ex)])  # one more digit, a 5
    k = np.arange(-300, 301)
    powers = np.concatenate([np.array([float(f"1e{i}") for i in k]), np.ldexp(1.0, np.arange(-1000, 1000))])
    ends = np.array([1e-280, 1e280, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308])
    base = np.concatenate([short, ties, powers, ends])
    base = base[np.isfinite(base) & (base != 0) & (base < 1.7976931348623157e308)]
    out = np.concatenate([base, np.nextafter(base, np.inf), np.nextafter(base, -np.inf)])
    out = out[np.isfinite(out)]
    return out * rng.choice([-1.0, 1.0], out.size)


def random_rows(seed: int, n: int = 4000, ncol: int = 32) -> np.ndarray:
    """Rows of every kind of double: random bit patterns (subnormals, inf, nan included), random
    magnitudes and signs, values next to decision boundaries, zeros of both signs, and an integer
    line column (column 1, negative ones included)."""
    rng = np.random.default_rng(seed)
    m = n * ncol
    parts = [rng.integers(0, 2**64, m // 4, dtype=np.uint64).view(np.float64),
             rng.standard_normal(m // 4) * 10.0 ** rng.uniform(-300, 300, m // 4),
             near_boundaries(rng, m // 12)]
    flat = np.concatenate(parts)
    flat = np.resize(flat, m)
    flat[rng.integers(0, m, m // 20)] = 0.0
    flat[rng.integers(0, m, m // 20)] = -0.0
    rng.shuffle(flat)
    a = flat.reshape(n, ncol)
    a[:, 1] = rng.integers(-10**6, 10**12, n)
    a[: n // 4, 1] = rng.integers(0, 100, n // 4)
    return a


@needs_numba
@pytest.mark.parametrize("seed, n", [(1, 1000), (2, 1000), pytest.param(1, 4000, marks=pytest.mark.slow),
                                     pytest.param(2, 4000, marks=pytest.mark.slow)])
def test_the_kernel_writes_the_reference_bytes(seed, n):
    """The kernel's bytes are the numpy reference's and repr's on random_rows (every kind of
    double, the decision boundaries' powers of ten and of two all in at any n): 1,000 rows in the
    fast tier, 4,000 in the slow."""
    a = random_rows(seed, n)
    kernel = format_csv_rows(a, int_column=1, engine="compiled")
    assert kernel == format_csv_rows(a, int_column=1, engine="numpy")
    fields = [f for row in kernel.decode().split("\n")[:-1] for f in row.split(",")]
    flat = a.ravel().tolist()
    assert len(fields) == len(flat)
    want = [str(int(v)) if i % 32 == 1 else repr(v) for i, v in enumerate(flat)]
    assert fields == want


@needs_numba
def test_the_kernel_decides_nearly_everything_itself():
    """Undecided fields (handed to repr) are rare on a table's values (SI: below 1e6 in
    magnitude), and where the kernel does not decide (outside [1e-280, 1e280], a double exactly
    halfway between two 17-digit decimals) repr fills them in place."""
    from orthoglide_cam.io.csv_text import _kernel_tables

    rng = np.random.default_rng(3)
    x2 = rng.standard_normal((2048, 32)) * 10.0 ** rng.integers(-8, 6, (2048, 32))
    x2[:, 5] = [1e-300, 1e300, 2.5e-310, 0.5] * 512  # the first three undecided
    x2[:, 6] = 160966268301831.375  # T = ...137.5: 17 digits, a tie between ...137 and ...138
    buf = np.empty(x2.size * _csv_kernel.FIELD_BYTES, dtype=np.uint8)
    odd_field, odd_at = np.empty(x2.size, dtype=np.int64), np.empty(x2.size, dtype=np.int64)
    end, nodd = _csv_kernel.format_rows(x2, x2.view(np.uint64), -1, *_kernel_tables(), buf, odd_field, odd_at)
    odd = set(odd_field[:nodd].tolist())
    planted = {i * 32 + c for i in range(2048) for c in (5, 6) if c == 6 or i % 4 != 3}
    assert planted <= odd
    assert len(odd - planted) < 10  # of 61,000 other values
    text = format_csv_rows(x2, int_column=None)
    assert text == format_csv_rows(x2, int_column=None, engine="numpy")
    assert text.split(b"\n")[0].split(b",")[5:7] == [b"1e-300", b"160966268301831.38"]


@pytest.mark.parametrize("engine", ENGINES)
def test_blocks_of_any_length_join_to_the_same_text(engine):
    """csv_blocks' blocks (KERNEL_BLOCK_ROWS or CSV_BLOCK_ROWS rows) join to the whole text."""
    a = random_rows(4, n=csv_text.KERNEL_BLOCK_ROWS + 37)
    whole = format_csv_rows(a, int_column=1, engine=engine)
    assert b"".join(csv_text.csv_blocks(a[:5], 1, engine)) + b"".join(csv_text.csv_blocks(a[5:], 1, engine)) == whole
    assert b"".join(csv_text.csv_blocks(a[:0], 1, engine)) == b""


def test_unknown_engine():
    with pytest.raises(ValueError, match="unknown engine"):
        format_csv_rows(np.zeros((2, 3)), int_column=None, engine="fortran")


@needs_numba
@pytest.mark.parametrize("scale", [0.0, float("inf")])
def test_the_tier_does_not_change_the_bytes(monkeypatch, scale):
    """"auto" is tiered (_numba.TIER_SCALE 0: the kernel at once; inf: the numpy reference, unless
    numba's cache holds the kernel): the same text either way, and rows counted otherwise."""
    from orthoglide_cam import _numba

    a = random_rows(6, n=600)
    want = format_csv_rows(a, int_column=1, engine="numpy")
    monkeypatch.setattr(_numba, "TIER_SCALE", scale)
    assert format_csv_rows(a, int_column=1) == want
    group = _csv_kernel._KERNELS
    if "_format_rows" not in group._compiled:
        assert group.work["_format_rows"] >= 600


def test_integral_line_values():
    from orthoglide_cam.io.csv_text import integral

    assert integral(np.array([0.0, -3.0, 2.0**62 - 1024, -(2.0**62) + 1024])) and integral(np.zeros(0))
    assert integral(np.arange(12.0).reshape(4, 3)[:, 1])  # a strided column
    for bad in (2.5, np.nan, np.inf, -np.inf, 2.0**62, -(2.0**62), 1e300):
        assert not integral(np.array([1.0, bad, 2.0])), bad


@pytest.mark.parametrize("engine", ENGINES)
def test_format_into_writes_the_same_text_in_place(engine):
    """format_into: the text written into a buffer after what it holds, undecided fields (filled
    by repr there) included, equals format_csv_rows'; the buffer's bytes before it untouched."""
    a = random_rows(7, n=300)
    a[3, 5], a[7, 9], a[8, 2] = 1e-300, 160966268301831.375, float("nan")
    want = format_csv_rows(a, int_column=1, engine=engine)
    out = np.full(a.size * _csv_kernel.FIELD_BYTES + 16, 7, dtype=np.uint8)
    scratch = np.empty(2 * a.size, dtype=np.int64)
    end = csv_text.format_into(a[:100], 1, out, 3, engine, scratch)
    end = csv_text.format_into(a[100:], 1, out, end, engine)  # (its own scratch)
    assert out[:3].tolist() == [7, 7, 7]
    assert out[3:end].tobytes() == want
    assert csv_text.format_into(a[:0], 1, out, 5, engine) == 5


def fields_of(text: bytes) -> list[str]:
    return [f for row in text.decode().split("\n")[:-1] for f in row.split(",")]


@pytest.mark.parametrize("engine", ENGINES)
def test_every_layout_and_digit_count(engine):
    """Every decimal exponent of repr's two notations (fixed -4 to 15, and the scientific ones
    either side) with every number of digits, 1 to 17, both signs: the compiled layout writes
    each of them with words (the '.' inserted in the first, second or third, the zeros of
    0.000ddd, the exponent after the digits)."""
    rng = np.random.default_rng(21)
    vals = []
    for x in range(-7, 19):
        for nd in range(1, 18):
            for _ in range(3):
                m = int(rng.integers(10 ** (nd - 1), 10**nd))
                m += m % 10 == 0  # a last digit that is not 0: nd significant digits
                v = float(f"{m}e{x - nd + 1}")
                vals += [v, -v]
    a = np.array(vals)
    a = np.resize(a, (a.size // 8 + 1) * 8).reshape(-1, 8)
    check_fields(a, engine=engine)
    lens = {len(repr(abs(v)).split("e")[0].replace(".", "").lstrip("0").rstrip("0") or "0") for v in vals}
    assert lens >= set(range(1, 18))  # (the digit counts are there)


@pytest.mark.parametrize("engine", ENGINES)
def test_fifteen_sixteen_and_seventeen_shortest_digits(engine):
    """Random doubles of the table's magnitudes fall in all three of repr's lengths that the
    kernel decides between by the signs of scaled distances (15, 16, 17 digits), next to powers
    of ten and of two (where the decimal exponent and the gap below change), exact integers."""
    rng = np.random.default_rng(23)
    a = rng.standard_normal(10_000) * 10.0 ** rng.uniform(-6, 4, 10_000)
    counts = {len(repr(abs(v)).split("e")[0].replace(".", "").strip("0")) for v in a.tolist()}
    assert {15, 16, 17} <= counts
    p = np.concatenate([10.0 ** np.arange(-8, 17), np.ldexp(1.0, np.arange(-30, 55))])
    near = np.concatenate([p, np.nextafter(p, 0), np.nextafter(p, np.inf), np.nextafter(np.nextafter(p, 0), 0)])
    ints = np.concatenate([np.arange(-1000.0, 1000.0), rng.integers(-2**53, 2**53, 4000).astype(np.float64)])
    b = np.concatenate([a, near, -near, ints])
    check_fields(np.resize(b, (b.size // 32 + 1) * 32).reshape(-1, 32), engine=engine)


@needs_numba
@pytest.mark.parametrize("n", [51_200, pytest.param(200_000, marks=pytest.mark.slow),
                               pytest.param(4_000_000, marks=pytest.mark.slow)])
def test_the_kernel_is_repr_on_random_values(n):
    """The compiled kernel against repr, value by value: n values of the table's magnitudes
    (random digits) and n random bit patterns (subnormals, huge values, infinities and NaN go
    to repr's fallback; the rest the kernel decides)."""
    rng = np.random.default_rng(29 + n)
    for flat in (rng.standard_normal(n) * 10.0 ** rng.uniform(-6, 4, n),
                 rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64)):
        a = flat.reshape(-1, 32)
        assert fields_of(format_csv_rows(a, int_column=None, engine="compiled")) == [repr(v) for v in flat.tolist()]
