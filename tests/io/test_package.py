"""The io package: its public names, and that it imports neither matplotlib nor click."""

from __future__ import annotations

import subprocess
import sys

import orthoglide_cam.io as io_package


def test_public_names():
    assert set(io_package.__all__) == {
        "FORMATS", "TableWriter", "open_table_writer", "read_table", "read_summary", "summary_path",
        "summary_to_json", "format_csv_rows", "atomic_write_text", "atomic_write_bytes", "atomic_path",
    }  # fmt: skip
    assert all(hasattr(io_package, n) for n in io_package.__all__)
    assert io_package.FORMATS == ("csv", "npz", "mat")


def test_io_imports_neither_matplotlib_nor_click():
    code = ("import sys, numpy as np, orthoglide_cam.io as o; o.format_csv_rows(np.zeros((2, 32)));"
            "print(any(m.split('.')[0] in ('matplotlib', 'click') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
