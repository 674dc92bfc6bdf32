"""Tables for the io tests: random rows over many magnitudes, written in chunks."""

from __future__ import annotations

import numpy as np
import pytest

from orthoglide_cam.io import open_table_writer


def random_rows(n: int, seed: int = 0) -> np.ndarray:
    """A random (n, 32) table: normal values over many magnitudes, zeros, integer lines."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, 32)) * 10.0 ** rng.integers(-12, 6, (n, 32))
    a[rng.random((n, 32)) < 0.05] = 0.0
    a[:, 0] = np.arange(n) / 1500.0
    a[:, 1] = rng.integers(0, 100_000, n)
    return a


def write_rows(path, fmt, rows, chunk=1000, summary=None, **writer_options):
    """Write ``rows`` to ``path`` in chunks of ``chunk`` rows; returns the path."""
    with open_table_writer(path, fmt, summary=summary, **writer_options) as w:
        for i in range(0, max(len(rows), 1), chunk):
            w.write(rows[i:i + chunk])
    return path


@pytest.fixture
def rows_of():
    """random_rows(n, seed=0): a random (n, 32) table."""
    return random_rows


@pytest.fixture
def write():
    """write_rows(path, fmt, rows, chunk=1000, summary=None, **writer_options) -> path."""
    return write_rows
