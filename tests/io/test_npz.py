"""The npz layout: one member per column, the summary JSON, fixed dates, nothing compressed."""

from __future__ import annotations

import json
import zipfile

import numpy as np

from orthoglide_cam.io.npz import ZIP_DATE_TIME
from orthoglide_cam.table import COLUMNS


def test_npz_layout(tmp_path, rows_of, write):
    a = rows_of(50)
    summary = {"program": "p.ngc", "cycle_time_s": 1.25, "feed_adherence": None}
    p = write(tmp_path / "t.npz", "npz", a, summary=summary)
    with np.load(p, allow_pickle=False) as z:
        assert z.files == list(COLUMNS) + ["summary_json"]
        assert z["line"].dtype == np.int64 and z["t_s"].dtype == np.float64
        assert np.array_equal(z["rho2_dot_m_s"], a[:, COLUMNS.index("rho2_dot_m_s")])
        assert json.loads(str(z["summary_json"][()])) == summary
    with zipfile.ZipFile(p) as zf:
        assert {i.date_time for i in zf.infolist()} == {ZIP_DATE_TIME}
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_STORED}
