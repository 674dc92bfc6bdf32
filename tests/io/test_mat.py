"""The MAT-file layout: scipy's own bytes per column, the summary as a struct and as JSON."""

from __future__ import annotations

import io

import numpy as np
import pytest

from orthoglide_cam.io import read_summary
from orthoglide_cam.io.mat import MAT_HEADER_TEXT
from orthoglide_cam.table import COLUMNS


def test_mat_layout(tmp_path, rows_of, write):
    scipy_io = pytest.importorskip("scipy.io")
    a = rows_of(40)
    summary = {
        "program": "p.ngc", "feasible": True, "cycle_time_s": 1.25, "feed_adherence": None,
        "peak_ratio": {"rho1": {"speed": 0.5, "speed_line": 3}}, "warnings": ["w1", "w2"],
        "violations": [{"line": 4, "quantity": "rho1 speed", "value": 1.3, "limit": 1.2, "unit": "m/s"}],
        "machine": {"joints": {"rho_range_mm": [317.0, 959.5]}, "tools": {}}, "bad key!": 1,
    }  # fmt: skip
    p = write(tmp_path / "t.mat", "mat", a, summary=summary)
    raw = p.read_bytes()
    assert raw[:116].decode().rstrip() == MAT_HEADER_TEXT
    m = scipy_io.loadmat(p, simplify_cells=True)
    assert m["t_s"].shape == (40,) and np.array_equal(m["rho3_ddot_m_s2"], a[:, COLUMNS.index("rho3_ddot_m_s2")])
    s = m["summary"]
    assert s["program"] == "p.ngc" and s["cycle_time_s"] == 1.25
    assert s["peak_ratio"]["rho1"]["speed_line"] == 3 and s["bad_key_"] == 1
    assert list(s["warnings"]) == ["w1", "w2"]
    assert s["violations"]["line"] == 4 and s["violations"]["unit"] == "m/s"  # records: struct of columns
    assert read_summary(p) == summary
    # each column is exactly what scipy.io.savemat writes for that variable alone
    for name in ("t_s", "x_m", "theta1_ddot_rad_s2"):
        bio = io.BytesIO()
        scipy_io.savemat(bio, {name: a[:, COLUMNS.index(name)]}, oned_as="column", do_compression=False)
        assert bio.getvalue()[128:] in raw
