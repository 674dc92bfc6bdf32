"""The files of one program's run in its output folder: their names, their hashes, and the checks
made before any of them is written.

A run of ``convert`` owns every name :func:`stem_outputs` gives for its stem: it writes some of
them and removes the others (:func:`remove_outputs`), so that no table of an earlier run is
left beside a summary that does not name it. Before writing, :func:`check_names` refuses a stem
whose temporary names would not fit in the folder, and :func:`refuse_inputs` an output that is
one of the run's inputs (the program, the machine file), also through a symbolic or hard link.

>>> stem_outputs("part", ["tip", "path"])
('part.csv', 'part.npz', 'part.mat', 'part.tip.png', 'part.path.png', 'part.report.pdf', 'part.summary.json')
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Iterable, Mapping

from ..errors import InputError
from .atomic import TEMP_EXTRA_BYTES
from .formats import FORMATS

__all__ = ["stem_outputs", "summary_name", "figure_name", "REPORT_NAME", "sha256_of", "check_names",
           "refuse_inputs", "remove_outputs", "name_max"]

#: The PDF report's part of its name: ``STEM.report.pdf``.
REPORT_NAME = "report"


def summary_name(stem: str) -> str:
    """``STEM.summary.json``."""
    return f"{stem}.summary.json"


def figure_name(stem: str, figure: str, fmt: str) -> str:
    """A figure's file: ``STEM.FIGURE.png``, or the report ``STEM.report.pdf`` (fmt "pdf")."""
    return f"{stem}.{REPORT_NAME}.pdf" if fmt == "pdf" else f"{stem}.{figure}.png"


def stem_outputs(stem: str, figures: Iterable[str]) -> tuple[str, ...]:
    """Every file name a run of ``stem`` may write: the tables (one per format), the figures
    (``figures``: their names, ``plots.FIGURES``) as png and the report, the summary last."""
    return (*(f"{stem}.{fmt}" for fmt in FORMATS), *(figure_name(stem, f, "png") for f in figures),
            figure_name(stem, "", "pdf"), summary_name(stem))


def sha256_of(path: str | os.PathLike, *, block_bytes: int = 1 << 20) -> str:
    """The SHA-256 of a file's bytes, hex (read in blocks: bounded memory)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(block_bytes):
            h.update(block)
    return h.hexdigest()


def name_max(folder: str | os.PathLike) -> int:
    """The longest file name the folder (or, when it does not exist yet, its nearest existing
    parent) takes, in bytes (``PC_NAME_MAX``; 255 where the system does not say)."""
    p = Path(os.path.abspath(folder))
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return int(os.pathconf(p, "PC_NAME_MAX"))
    except (OSError, ValueError):  # pragma: no cover - a system without pathconf
        return 255


def check_names(folder: str | os.PathLike, stem: str, names: Iterable[str], *, source: str) -> None:
    """Refuse (InputError naming ``source``) a stem whose files or their temporaries
    (``.NAME.XXXXXXXX.tmp``) would have names longer than the folder allows."""
    limit = name_max(folder)
    longest = max(names, key=lambda n: len(os.fsencode(n)))
    size = len(os.fsencode(longest)) + TEMP_EXTRA_BYTES
    if size > limit:
        room = limit - (size - len(os.fsencode(stem)))
        raise InputError(f"the output name stem {stem!r} is too long: {longest} and its temporary need {size} bytes, "
                         f"the folder {os.fspath(folder)} takes {limit} (a stem of at most {max(room, 0)} bytes)",
                         file=source)


def _identity(path: str | os.PathLike) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


def refuse_inputs(folder: str | os.PathLike, names: Iterable[str], inputs: Mapping[str, str | os.PathLike]) -> None:
    """Refuse (InputError naming the input) an output that is an input of the run.

    ``names``: the files of the run in ``folder`` (those it writes and those it removes);
    ``inputs``: what each input is ("the program") -> its path. Files are compared by device
    and inode, so a symbolic or hard link to an input is that input.
    """
    ids = {}
    for what, path in inputs.items():
        key = _identity(path)
        if key is not None:
            ids.setdefault(key, (what, path))
    if not ids:
        return
    for name in names:
        out = Path(folder) / name
        hit = ids.get(_identity(out))
        if hit is not None:
            what, path = hit
            raise InputError(f"{what} is also an output of this run ({out}): an input is never overwritten; "
                             f"choose another output folder", file=os.fspath(path))


def remove_outputs(folder: str | os.PathLike, names: Iterable[str]) -> list[Path]:
    """Remove these files from ``folder`` where they exist (a folder of that name is left);
    returns those removed. An OSError names the file."""
    removed = []
    for name in names:
        p = Path(folder) / name
        try:
            os.unlink(p)
        except FileNotFoundError:
            continue
        except IsADirectoryError:
            continue
        except PermissionError:
            if p.is_dir():  # (unlink of a folder is EPERM on some systems)
                continue
            raise
        removed.append(p)
    return removed
