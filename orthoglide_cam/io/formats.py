"""The table formats, and the format a file name implies.

>>> FORMATS, format_of("out/Part.MAT")
(('csv', 'npz', 'mat'), 'mat')
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["FORMATS", "format_of"]

#: The formats of the table (``docs/formats.md``), each named as its file's extension.
FORMATS = ("csv", "npz", "mat")


def format_of(path: str | os.PathLike) -> str:
    """The format named by a file's extension, lower-case without the dot ('' without one)."""
    return Path(path).suffix.lower().lstrip(".")
