"""Safe writes: every file is written to a temporary next to it and renamed into place.

:func:`atomic_path` yields a temporary name in the target folder (``.NAME.XXXXXXXX.tmp``, see
:func:`temp_name`) and renames it onto ``NAME`` with :func:`os.replace` only when the block
completes; an exception or a KeyboardInterrupt removes it and leaves ``NAME`` untouched.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(d / "a.txt", "hello\\n").read_text(), [p.name for p in d.iterdir()]
('hello\\n', ['a.txt'])
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "temp_name"]


def temp_name(path: Path) -> Path:
    """A fresh temporary name beside ``path``: ``.NAME.XXXXXXXX.tmp`` (32 random bits)."""
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = True) -> Iterator[Path]:
    """Yield an empty temporary path next to ``path``; rename it onto ``path`` on success.

    The caller writes the complete file to the yielded path (any library that takes a file name
    can). On normal exit the temporary is (optionally) flushed to disk and renamed into place with
    :func:`os.replace`, atomically; on any exception, KeyboardInterrupt included, it is removed and
    ``path`` is left untouched.
    """
    path = Path(path)
    while True:
        tmp = temp_name(path)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
    os.close(fd)
    try:
        yield tmp
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *, fsync: bool = True) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename. Returns ``path``."""
    with atomic_path(path, fsync=fsync) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return Path(path)


def atomic_write_text(path: str | os.PathLike, text: str, *, fsync: bool = True) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` safely. Returns ``path``."""
    return atomic_write_bytes(path, text.encode("utf-8"), fsync=fsync)
