"""The run's summary as JSON: plain data, deterministic text, and its file beside the table.

>>> summary_to_json({"b": np.float64(1.5), "a": [np.nan, np.int64(2)]})
'{\\n  "b": 1.5,\\n  "a": [\\n    null,\\n    2\\n  ]\\n}\\n'
>>> summary_path("out/part.csv").as_posix()
'out/part.summary.json'
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .outputs import summary_name

__all__ = ["plain", "summary_to_json", "summary_path"]


def summary_path(table_path: str | os.PathLike) -> Path:
    """The summary next to a table: ``DIR/STEM.summary.json`` for ``DIR/STEM.csv`` (or .npz/.mat)."""
    p = Path(table_path)
    return p.with_name(summary_name(p.stem))


def plain(obj: Any) -> Any:
    """JSON-able plain data: numpy scalars/arrays to Python, NaN and infinities to None."""
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"summary value of type {type(obj).__name__} is not JSON-able")


def summary_to_json(summary: dict) -> str:
    """The summary as JSON text (2-space indent, keys in the dict's order, no NaN), newline-ended."""
    return json.dumps(plain(summary), indent=2, allow_nan=False) + "\n"
