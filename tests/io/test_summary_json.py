"""The summary JSON: plain data, deterministic text."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from orthoglide_cam.io import summary_path, summary_to_json


def test_summary_json_is_plain_and_deterministic():
    s = {"b": np.float64(1.5), "a": np.int64(3), "c": [np.nan, np.inf, True], "d": np.arange(2), "p": Path("x.ngc")}
    text = summary_to_json(s)
    assert json.loads(text) == {"b": 1.5, "a": 3, "c": [None, None, True], "d": [0, 1], "p": "x.ngc"}
    assert list(json.loads(text)) == ["b", "a", "c", "d", "p"]
    assert text == summary_to_json(dict(s)) and text.endswith("\n")
    with pytest.raises(TypeError, match="set"):
        summary_to_json({"s": {1, 2}})


def test_summary_path():
    assert summary_path(Path("out/part.npz")) == Path("out/part.summary.json")
