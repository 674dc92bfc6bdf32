"""The compiled kernels' setup (orthoglide_cam._numba): one signature each, compiled on first use
with a notice when that takes long, and a cache that works from a read-only install."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import orthoglide_cam
from orthoglide_cam import _numba
from orthoglide_cam.planning import _kernel

PACKAGE = Path(orthoglide_cam.__file__).parent
needs_numba = pytest.mark.skipif(not _numba.AVAILABLE, reason="numba not installed")


def _add(a, b):  # pragma: no cover - compiled
    return a + b


def _twice(a):  # pragma: no cover - compiled
    return _add(a, a)


def test_the_fallback_folder_is_private(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    path = _numba.fallback_cache_dir()
    assert path == str(tmp_path / f"orthoglide-cam-numba-{os.getuid()}")
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o700
    assert _numba.fallback_cache_dir() == path  # made once, then reused
    os.chmod(path, 0o777)  # open to others: someone could plant machine code in it
    assert _numba.fallback_cache_dir() is None


def test_no_kernel_compiles_at_import():
    """Importing the package neither starts numba nor reads its cache (the kernels are proxies)."""
    code = "import sys, orthoglide_cam.api; print('numba' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


@needs_numba
def test_one_signature_each_and_the_notice(tmp_path, monkeypatch):
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(_numba, "NOTICE_AFTER_S", 0.0)  # any compilation "takes long"
    said = []
    monkeypatch.setattr(_numba, "_notice", said.append)
    ns = globals()  # the functions' own namespace, where _twice's compilation finds _add's dispatcher
    monkeypatch.setitem(ns, "_add", _add)  # (put back afterwards)
    monkeypatch.setitem(ns, "_twice", _twice)
    group = _numba.Kernels(ns, {"_add": "(float64, float64)", "_twice": "(float64,)"}, "the test's kernels",
                           calls={"_twice": ("_add",)})
    twice = group.get("_twice")
    assert twice(1.5) == 3.0  # 1.5 + 1.5
    time.sleep(0.05)  # the notice comes from a timer thread
    assert said == ["compiling the test's kernels (once) ..."]
    disp = group.compiled("_twice")
    assert len(disp.signatures) == 1 and len(ns["_add"].signatures) == 1
    assert twice(2) == 4.0  # an int converts to the one signature's float64; nothing compiles again
    assert len(disp.signatures) == 1
    with pytest.raises(TypeError):
        twice(np.zeros(2))  # another type is an error, not a second compilation
    assert group.compiled("_twice") is disp and said == ["compiling the test's kernels (once) ..."]


@needs_numba
def test_the_planner_kernels_have_one_signature():
    _kernel.kernel(np.array([1.0]), np.array([0.0]), np.array([1.0]), np.array([0, 1]), np.array([0.1]),
                   np.array([4.0, 4.0]), 0.0, 0.0)
    assert len(_kernel._KERNELS.compiled("_kernel").signatures) == 1


def _read_only_runner(root: Path, home: Path):
    """How to run a command with ``root`` and ``home`` read-only: ``chmod`` for a user, a read-only
    bind mount in a private mount namespace for root (whom permissions do not stop); None if neither."""
    if os.geteuid() != 0:
        for d in (root, home):
            for p in [d, *d.rglob("*")]:
                p.chmod(p.stat().st_mode & ~0o222)
        return lambda argv: argv
    if shutil.which("unshare") is None:
        return None
    probe = subprocess.run(["unshare", "-m", "sh", "-c", f"mount --bind -o ro {root} {root} && ! touch {root}/probe"],
                           capture_output=True)
    if probe.returncode != 0:
        return None
    mounts = " && ".join(f"mount --bind -o ro '{d}' '{d}'" for d in (root, home))
    return lambda argv: ["unshare", "-m", "sh", "-c", f'{mounts} && exec "$@"', "sh", *argv]


@pytest.mark.slow  # a copy of the package installed read-only, two conversions (about 5 s)
@needs_numba
def test_the_cache_works_from_a_read_only_install(tmp_path):
    """A copy of the package on a read-only folder, run by a user whose home is read-only too (no
    ``~/.cache``): numba would refuse to cache; the kernels go to TMPDIR/orthoglide-cam-numba-UID
    instead, and the second run loads them (no cache file written again). About 6 s."""
    root, home, tmp = tmp_path / "site", tmp_path / "home", tmp_path / "tmp"
    shutil.copytree(PACKAGE, root / "orthoglide_cam", ignore=shutil.ignore_patterns("__pycache__"))
    home.mkdir()
    tmp.mkdir()
    wrap = _read_only_runner(root, home)
    if wrap is None:
        pytest.skip("cannot make a folder read-only here (root without mount namespaces)")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "XDG_"))}
    env.update(PYTHONPATH=str(root), HOME=str(home), TMPDIR=str(tmp), PYTHONDONTWRITEBYTECODE="1")
    where = subprocess.run(wrap([sys.executable, "-c", "import orthoglide_cam; print(orthoglide_cam.__file__)"]),
                           capture_output=True, text=True, env=env, cwd=tmp_path)
    assert where.stdout.strip() == str(root / "orthoglide_cam" / "__init__.py"), where.stderr
    argv = wrap([sys.executable, "-m", "orthoglide_cam", "check", str(root / "orthoglide_cam" / "samples" /
                                                                         "paper_linear.ngc")])
    cache = tmp / f"orthoglide-cam-numba-{os.getuid()}"
    runs = []
    for _ in range(2):
        r = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert "cannot cache" not in r.stderr and "NumbaWarning" not in r.stderr, r.stderr
        runs.append({p: p.stat().st_mtime_ns for p in cache.rglob("*.nb[ic]")})
    assert not list(root.rglob("__pycache__"))  # nothing written into the install
    assert runs[0] and len([p for p in runs[0] if p.suffix == ".nbc"]) >= 2  # the compaction kernel and the passes
    assert runs[1] == runs[0]  # loaded, not compiled and written again
