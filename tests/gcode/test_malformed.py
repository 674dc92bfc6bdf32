"""The malformed corpus (issue 8): tests/gcode/malformed/*.ngc, each with the error it must produce in
tests/gcode/malformed/expected.toml (see its header for the format).

Every case goes through the reader API (read_program on the file, and on its bytes with name=)
and through the command line in-process (click's CliRunner); a sample also through the installed
``orthoglide-cam`` in a real process.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from orthoglide_cam.cli import cli
from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import read_program
from orthoglide_cam.machine import default_machine

HERE = Path(__file__).resolve().parent / "malformed"
CASES = tomllib.loads((HERE / "expected.toml").read_text(encoding="utf-8"))["case"]
BY_FILE = {c["file"]: c for c in CASES}
IDS = [c["file"].removesuffix(".ngc") for c in CASES]
HOME = default_machine().home_pose
EXE = Path(sys.executable).with_name("orthoglide-cam")


def test_corpus_is_complete():
    """At least 40 malformed programs; every file has its expectation and the other way round."""
    files = {p.name for p in HERE.glob("*.ngc")}
    assert files == set(BY_FILE)
    assert len(CASES) == len(BY_FILE)
    assert sum(c["exit"] == 2 for c in CASES) >= 40
    assert any(c["exit"] == 1 for c in CASES) and any(c["exit"] == 0 for c in CASES)
    for c in CASES:
        assert c["exit"] in (0, 1, 2), c
        if c["exit"] == 2:
            assert {"line", "column", "phrase"} <= set(c), c
        if c["exit"] == 1:
            assert {"line", "phrase"} <= set(c), c


# --- the reader ---------------------------------------------------------------------------------

@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_reader(case):
    path = HERE / case["file"]
    data = path.read_bytes()
    if case["exit"] != 2:
        from_file = read_program(path, start_pose=HOME)
        from_bytes = read_program(data, name=case["file"], start_pose=HOME)
        assert len(from_file) == len(from_bytes) >= 1
        return
    prefix = f"{case['line']}:{case['column']}: "
    with pytest.raises(GCodeError) as info:
        read_program(str(path), start_pose=HOME)
    e = info.value
    assert str(e).startswith(f"{path}:{prefix}"), str(e)
    assert (e.file, e.line, e.column) == (str(path), case["line"], case["column"])
    assert case["phrase"] in e.message, str(e)
    assert "\n" not in str(e) and len(str(e)) < 300
    # the same bytes in memory, labelled with name=: the same error
    with pytest.raises(GCodeError) as info:
        read_program(data, name=case["file"], start_pose=HOME)
    assert str(info.value) == f"{case['file']}:{prefix}{e.message}"


def test_content_after_m30_is_not_read():
    """The positive control: what follows M30 (junk, unsupported codes, bytes that are not UTF-8,
    an unclosed comment) is ignored, not an error; the rows stop at M30."""
    p = read_program(HERE / "after_m30_ignored.ngc", start_pose=HOME)
    assert p.line.tolist() == [3, 4]


# --- the command line, in-process ---------------------------------------------------------------

RUNNER = CliRunner()


def _convert(path: Path, out: Path):
    res = RUNNER.invoke(cli, ["convert", str(path), "-o", str(out), "--plots", "none"])
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception
    assert "Traceback" not in res.stdout + res.stderr
    return res


def check_cli_outcome(case: dict, path: Path, code: int, stderr: str, out: Path) -> None:
    assert code == case["exit"], stderr
    files = sorted(os.listdir(out)) if out.exists() else []
    stem = path.stem
    # (a cold numba cache's one-line notice, when a kernel's first compilation runs long, is no error)
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not re.fullmatch(r"compiling .* \(once\) \.\.\.", ln)]
    if code == 2:
        assert len(lines) == 1, stderr
        assert lines[0].startswith(f"orthoglide-cam: {path}:{case['line']}:{case['column']}: "), lines[0]
        assert case["phrase"] in lines[0], lines[0]
        assert files == []
    elif code == 1:
        lines = [ln for ln in lines if not ln.startswith("warning: ")]  # how it was read or planned
        first = re.match(rf"{re.escape(str(path))}:(\d+): ", lines[0])
        assert first and int(first[1]) == case["line"], lines[0]
        assert any(ln.startswith(f"{path}:{case['line']}: {case['phrase']}") and "beyond its limit" in ln
                   for ln in lines), stderr
        assert files == [f"{stem}.summary.json"]
        s = json.loads((out / f"{stem}.summary.json").read_text())
        assert s["feasible"] is False and any(v["line"] == case["line"] for v in s["violations"])
    else:
        assert lines == [], stderr
        assert files == sorted([f"{stem}.csv", f"{stem}.summary.json"])


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_cli(case, tmp_path):
    path = HERE / case["file"]
    out = tmp_path / "out"
    res = _convert(path, out)
    check_cli_outcome(case, path, res.exit_code, res.stderr, out)


# --- a sample through the installed command ------------------------------------------------------

#: What a real process adds to the in-process runs above: bytes that are not text in the message
#: it writes to a real stderr (non_utf8_byte's U+FFFD), and the exit code of a violation. (Exit 0,
#: exit 1 out of the workspace, exit 2 on plain lines and on random bytes: tests/test_fuzz.py's real
#: processes, in the fast tier; so the NUL byte, escaped as ASCII in its message, and the violation
#: here are in the slow tier.)
SAMPLE = ["non_utf8_byte.ngc", pytest.param("nul_byte.ngc", marks=pytest.mark.slow),
          pytest.param("out_of_workspace_x.ngc", marks=pytest.mark.slow)]


@pytest.mark.parametrize("file", SAMPLE)
def test_subprocess(file, tmp_path):
    if not EXE.exists():
        pytest.skip(f"{EXE} not installed")
    case = BY_FILE[file]
    path = HERE / file
    out = tmp_path / "out"
    proc = subprocess.run([str(EXE), "convert", str(path), "-o", str(out), "--plots", "none"],
                          capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stdout + proc.stderr, proc.stderr
    check_cli_outcome(case, path, proc.returncode, proc.stderr, out)
