"""Safe writes: a failed write keeps the previous file and leaves no temporary."""

from __future__ import annotations

import os

import pytest

from orthoglide_cam.io import atomic_path, atomic_write_bytes, atomic_write_text


def test_atomic_text_and_bytes(tmp_path, monkeypatch):
    p = atomic_write_text(tmp_path / "s.json", "{}\n")
    assert p.read_text() == "{}\n"
    atomic_write_bytes(p, b"[1]\n")
    assert p.read_bytes() == b"[1]\n"

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        atomic_write_text(p, "lost\n")
    assert p.read_bytes() == b"[1]\n"
    assert os.listdir(tmp_path) == ["s.json"]


def test_atomic_path_interrupted_leaves_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "x.bin") as tmp:
            tmp.write_bytes(b"half")
            assert tmp.parent == tmp_path and tmp.name.startswith(".x.bin.") and tmp.name.endswith(".tmp")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_atomic_path_permissions_follow_umask(tmp_path):
    p = atomic_write_text(tmp_path / "x.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert p.stat().st_mode & 0o777 == 0o666 & ~mask
