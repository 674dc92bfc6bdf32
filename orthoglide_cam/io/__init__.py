"""Joint tables on disk: streaming writers (csv, npz, mat), readers, the summary JSON, safe writes.

A table is one row per controller sample and the 32 columns of
:data:`orthoglide_cam.table.COLUMNS`, in SI units (``docs/formats.md``). The writers take chunks
as a :class:`~orthoglide_cam.table.Table` or an (n, 32) float64 array; :func:`read_table` gives
a Table back. Every file is written to a temporary in the target folder and renamed into place
only when complete. This package imports neither click nor matplotlib.

- :mod:`.atomic`: safe writes (:func:`atomic_path`, :func:`atomic_write_text`, ...);
- :mod:`.csv_text`: the csv formatter (shortest round-trip digits: the numpy reference, and the
  compiled kernel of :mod:`._csv_kernel`);
- :mod:`.writers`: :class:`TableWriter`, :func:`open_table_writer` (``write(chunk, owned=True)``:
  rows handed over, not copied), with :mod:`.csv_stream` (csv formatted in a thread of its own
  into staging buffers written with O_DIRECT), :mod:`.npz_stream` (npz written in place as the
  rows stream, where the file system collapses ranges), :mod:`.spool` (rows kept column by
  column), :mod:`.npz` (the npz layout) and :mod:`.mat` (files assembled from the spool);
- :mod:`.readers`: :func:`read_table`, :func:`read_summary`;
- :mod:`.summary_json`: :func:`summary_to_json`, :func:`summary_path`.

>>> import numpy as np, tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> rows = np.zeros((2, 32)); rows[:, 1] = 7; rows[:, 2] = 0.1
>>> with open_table_writer(d / "t.csv", "csv") as w:
...     w.write(rows)
>>> t = read_table(d / "t.csv"); t["line"].tolist(), t["x_m"].tolist()
([7, 7], [0.1, 0.1])
"""

from .atomic import atomic_path, atomic_write_bytes, atomic_write_text
from .csv_text import format_csv_rows
from .formats import FORMATS
from .readers import read_summary, read_table
from .summary_json import summary_path, summary_to_json
from .writers import TableWriter, open_table_writer

__all__ = [
    "FORMATS", "TableWriter", "open_table_writer", "read_table", "read_summary", "summary_path",
    "summary_to_json", "format_csv_rows", "atomic_write_text", "atomic_write_bytes", "atomic_path",
]  # fmt: skip
