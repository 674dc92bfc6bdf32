"""Safe writes: every file is written to a temporary next to it and renamed into place.

:func:`atomic_path` yields a temporary name in the target folder (``.NAME.XXXXXXXX.tmp``, see
:func:`temp_name`) and renames it onto ``NAME`` with :func:`os.replace` only when the block
completes; an exception or a KeyboardInterrupt removes it and leaves ``NAME`` untouched. An
OSError about the temporary (a full disk, a folder without write permission) names ``NAME``, the
file the user asked for, never its temporary (:func:`name_target`).

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(d / "a.txt", "hello\\n").read_text(), [p.name for p in d.iterdir()]
('hello\\n', ['a.txt'])
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text", "temp_name", "is_temp_name", "name_target",
           "signals_held", "worker_ignores_signals", "TEMP_EXTRA_BYTES"]


#: How many bytes longer than its target's name a temporary's name is: ``.`` + ``.XXXXXXXX.tmp``.
TEMP_EXTRA_BYTES = 14


def temp_name(path: Path) -> Path:
    """A fresh temporary name beside ``path``: ``.NAME.XXXXXXXX.tmp`` (32 random bits)."""
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")


def is_temp_name(name: str | os.PathLike, path: str | os.PathLike) -> bool:
    """Whether ``name`` is one of :func:`temp_name`'s names for ``path`` (same folder).

    >>> is_temp_name("out/.a.csv.0123abcd.tmp", "out/a.csv"), is_temp_name("out/a.csv", "out/a.csv")
    (True, False)
    """
    n, p = Path(os.fsdecode(name)), Path(os.fsdecode(path))
    return (os.path.abspath(n.parent) == os.path.abspath(p.parent) and n.name.startswith(f".{p.name}.")
            and n.name.endswith(".tmp") and len(n.name) == len(p.name) + TEMP_EXTRA_BYTES)


def name_target(e: BaseException, path: str | os.PathLike) -> None:
    """Make an OSError about a temporary of ``path`` (or about no file: a write that failed)
    name ``path`` instead, so that messages name the file the user asked for. In place."""
    if isinstance(e, OSError) and (e.filename is None or is_temp_name(e.filename, path)):
        e.filename = os.fspath(path)
        if e.filename2 is not None and os.fspath(e.filename2) == e.filename:  # a rename onto it
            e.filename2 = None


#: The signals a user stops a run with (those that exist here); held back while a temporary is
#: made and its removal set up (:func:`signals_held`).
_HELD = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold back Ctrl-C, SIGTERM and SIGHUP (in this thread, where the platform can) for the
    duration of the block: one that arrives meanwhile is raised just after it. So a temporary
    and what removes it come into being together: an interrupt between a file's creation and
    the code that owns it (a ``try``, an ``ExitStack`` entry) would leave it behind."""
    if not _HELD or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def worker_ignores_signals() -> None:
    """A worker thread's first call (a ``ThreadPoolExecutor`` initializer): Ctrl-C, SIGTERM and
    SIGHUP blocked in it, so that the kernel gives them to the main thread, which handles them and
    holds them back where it must (:func:`signals_held`)."""
    if _HELD and hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, fsync: bool = True) -> Iterator[Path]:
    """Yield an empty temporary path next to ``path``; rename it onto ``path`` on success.

    The caller writes the complete file to the yielded path (any library that takes a file name
    can). On normal exit the temporary is (optionally) flushed to disk and renamed into place with
    :func:`os.replace`, atomically; on any exception, KeyboardInterrupt included, it is removed and
    ``path`` is left untouched.
    """
    path = Path(path)
    tmp = None
    try:
        with signals_held():  # (the temporary made and owned by this try at once)
            tmp = _create(path)
        yield tmp
        if fsync:
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        os.replace(tmp, path)
    except BaseException as e:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        name_target(e, path)
        raise


def _create(path: Path) -> Path:
    """A new empty temporary beside ``path`` (:func:`temp_name`; its OSError names ``path``)."""
    while True:
        tmp = temp_name(path)
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:  # pragma: no cover - 32 random bits collided
            continue
        except OSError as e:
            name_target(e, path)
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
