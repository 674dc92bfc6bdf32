"""run.checks.table_rows: a block's rows of the table by the compiled kernel (row by row) and by
numpy's column copies, the same values; the columns where docs/formats.md puts them."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.run._checks_kernel import rows as kernel
from orthoglide_cam.run.checks import table_rows
from orthoglide_cam.table import COLUMNS, JOINTS_DDOT, POSE

pytestmark = pytest.mark.skipif(kernel is None, reason="numba not installed: only the reference")


def test_the_kernel_writes_the_reference_rows():
    rng = np.random.default_rng(4)
    n = 777
    t, lines = rng.uniform(0, 10, n), rng.integers(0, 10 ** 7, n)
    X, V, A, q, qd, qdd = (rng.normal(size=(n, 5)) for _ in range(6))
    qdd[3, 2] = np.nan
    got = table_rows(t, lines, X, V, A, q, qd, qdd, engine="compiled")
    want = table_rows(t, lines, X, V, A, q, qd, qdd, engine="numpy")
    np.testing.assert_array_equal(got, want)
    assert got.shape == (n, len(COLUMNS))
    np.testing.assert_array_equal(got[:, 0], t)
    np.testing.assert_array_equal(got[:, 1], lines.astype(float))
    np.testing.assert_array_equal(got[:, POSE:POSE + 5], X)
    np.testing.assert_array_equal(got[:, JOINTS_DDOT:JOINTS_DDOT + 5], qdd)
    # views of wider arrays (not contiguous) as the pipeline may hand them
    wide = rng.normal(size=(n, 7))
    np.testing.assert_array_equal(table_rows(t, lines, wide[:, :5], V, A, q, qd, qdd, engine="compiled")[:, POSE:POSE + 5],
                                  wide[:, :5])
