"""The csv formatter: every field byte for byte Python's repr, the line column an integer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orthoglide_cam.io import format_csv_rows

TRICKY = [
    0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 0.5, 1e-5, 1e-4, 9.999999999999999e-5, 1e15, 1e16,
    9999999999999998.0, 1e22, 1e23, 1e-7, 123456.0, 2.0**52, 2.0**53, 2.0**53 + 2, 2.0**63, 2.0**-1074,
    5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308, 1e-280, 1e280,
    9.999999999999999e279, 1.0000000000000001e-280, 987947971728212.25, 5.4320884885483776e16,
    0.0006666666666666666, 299792458.0, 6.02214076e23, 1.2345678901234567e-10, 4.35e-6, 1.5e300,
    float("nan"), float("inf"), float("-inf"), 7.0e-17, -1.3877787807814457e-17,
]  # fmt: skip


def check_fields(a: np.ndarray, int_column=None):
    text = format_csv_rows(a, int_column=int_column).decode()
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


def test_csv_fields_are_python_repr_on_tricky_values():
    a = np.array(TRICKY + [-x for x in TRICKY])
    a = np.resize(a, (a.size // 4 + 1) * 4).reshape(-1, 4)
    check_fields(a)


def test_csv_fields_are_python_repr_on_random_bit_patterns():
    rng = np.random.default_rng(7)
    a = rng.integers(0, 2**64, size=(3000, 32), dtype=np.uint64).view(np.float64)
    check_fields(a)


def test_csv_fields_are_python_repr_across_magnitudes():
    rng = np.random.default_rng(11)
    a = rng.standard_normal((3000, 32)) * 10.0 ** rng.integers(-30, 30, (3000, 32))
    # values with few significant bits: exact decimal ties and midpoints between doubles
    a[::3] = np.round(a[::3] * 4) / 4 * 10.0 ** rng.integers(0, 18, (1000, 32))
    a[1::7] = np.ldexp(1.0, rng.integers(-1000, 1000, a[1::7].shape))
    check_fields(a)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=64))
def test_csv_fields_round_trip_exactly(values):
    check_fields(np.array(values, dtype=np.float64).reshape(1, -1))


def test_csv_integer_column_and_layout():
    a = np.array([[0.0, 0.0, -0.0], [1 / 1500, 12.0, 2.5e-7], [1.5, 123456789.0, -3.0]])
    assert format_csv_rows(a, int_column=1) == b"0.0,0,-0.0\n0.0006666666666666666,12,2.5e-07\n1.5,123456789,-3.0\n"
    with pytest.raises(ValueError):
        format_csv_rows(np.array([[0.0, 1.5]]), int_column=1)
