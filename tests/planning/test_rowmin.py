"""grid.rowmin (the pipeline's leg margin per sample) is min(axis=1), NaN included."""

from __future__ import annotations

import numpy as np

from orthoglide_cam.planning.grid import rowmax, rowmin


def test_rowmin_and_rowmax_are_numpys():
    rng = np.random.default_rng(2)
    for k in (1, 3, 5):
        a = rng.normal(size=(1000, k))
        a[7, k - 1] = np.nan
        np.testing.assert_array_equal(rowmin(a), a.min(axis=1))
        np.testing.assert_array_equal(rowmax(a), a.max(axis=1))
        assert np.isnan(rowmin(a)[7])
    a = rng.normal(size=(10, 3))
    before = a.copy()
    rowmin(a)
    np.testing.assert_array_equal(a, before)  # (its input untouched)
