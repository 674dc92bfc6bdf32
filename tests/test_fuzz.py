"""Fuzzing the reader and the whole ``convert`` (issue 8, robustness).

Random bytes (not UTF-8 too), very long lines, NUL bytes, CR/CRLF, huge and tiny numbers, deep
parentheses, and valid programs (inside the workspace) with random mutations go through

* the reader: in ``tests/gcode/test_fuzz_reader.py``, with the generators and checks of this
  module;
* ``convert`` in-process (click's CliRunner on ``orthoglide_cam.cli.cli``) and a few real
  subprocess runs of the installed ``orthoglide-cam``.

Invariants: never a traceback; exit code 0, 1 or 2; no NaN or infinity in any output (tables,
summary JSON, the Program's columns, program_stats); every error names a line
(``FILE:LINE:COL:`` for reading errors, ``FILE:LINE:`` for violations; file-level errors
aside); no partial output file; reading time linear in the input size.

Deterministic (derandomize=True, no example database). For a longer local run, ``FUZZ_SCALE=10``
multiplies the number of examples and ``FUZZ_RANDOM=1`` draws new ones each run.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis.errors import InvalidArgument
from hypothesis import HealthCheck, event, given, settings, strategies as st

from orthoglide_cam.cli import cli
from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import MoveKind, arc_sweep_rad, program_stats, read_program
from orthoglide_cam.gcode.reader import CR_PROBE_BYTES
from orthoglide_cam.machine import default_machine

SCALE = max(1, int(os.environ.get("FUZZ_SCALE", "1")))
RANDOM = bool(os.environ.get("FUZZ_RANDOM"))  # explore new examples (not for CI)
HOME = default_machine().home_pose
EXE = Path(sys.executable).with_name("orthoglide-cam")
NAME = "fuzz.ngc"


def fuzz(n: int, **kw):
    """Hypothesis settings of these tests: n examples (times FUZZ_SCALE), deterministic."""
    return settings(max_examples=n * SCALE, deadline=None, derandomize=not RANDOM, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much], **kw)


def _event(what: str) -> None:
    """hypothesis.event (shown with --hypothesis-show-statistics), also callable outside a test."""
    try:
        event(what)
    except InvalidArgument:
        pass


# --- programs inside the workspace ----------------------------------------------------------

#: Tip box of the generated programs [mm] (the wrist centre then stays well inside its cube),
#: and the orientation range [deg].
LO = {"X": -100.0, "Y": -100.0, "Z": -200.0}
HI = {"X": 50.0, "Y": 50.0, "Z": -90.0}
ANG = 30.0
PLANES = {17: ("X", "Y", "Z", "IJ"), 18: ("Z", "X", "Y", "KI"), 19: ("Y", "Z", "X", "JK")}
CENTRE_LETTER = {"X": "I", "Y": "J", "Z": "K"}


def _fmt(v: float, decimals: int) -> str:
    s = f"{v:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


@st.composite
def programs(draw, max_moves: int = 7, outside: bool = False) -> str:
    """A valid program (as text): G00-G03 (arcs in all planes, I/J/K or R, helices, full
    circles, turns), dwells, mm or inch, absolute or incremental, blending or exact stop,
    comments, N words, lowercase, CRLF, '%' wrapping, junk after M30. With ``outside``, one
    move leaves the workspace (by 250 to 400 mm)."""
    inch = draw(st.booleans())
    k = 1 / 25.4 if inch else 1.0
    dec = 6 if inch else 4
    incremental = draw(st.booleans())
    lower = draw(st.booleans())
    pos = {"X": -20.0, "Y": -20.0, "Z": -120.0, "A": 0.0, "B": 0.0}
    out: list[str] = []

    def num(v):
        return _fmt(v * k, dec)

    def axes(target: dict) -> str:
        words = []
        for L in "XYZAB":
            if L in target:
                v = target[L]
                if incremental:
                    txt = _fmt((v - pos[L]) * (k if L in "XYZ" else 1), dec)
                else:
                    txt = num(v) if L in "XYZ" else _fmt(v, 4)
                words.append(L + txt)
        return " ".join(words)

    def commit(target: dict) -> None:  # the intended pose (G91 rounding drifts far below the arc tolerance)
        for L, v in target.items():
            pos[L] = v

    feed = draw(st.integers(1500, 9000))
    head = ["G20" if inch else "G21", "G90", "G94", draw(st.sampled_from(["G61", "G64", "G64 P0.02", "G61.1"]))]
    out.append(" ".join(head) + draw(st.sampled_from(["", " (header)", " ; setup"])))
    out.append(draw(st.sampled_from(["", "T1 M06", "M03 S12000", "M08", "(tool 1)"])))
    # reach the start point with absolute coordinates, then switch to incremental if chosen
    out.append("G00 " + " ".join(f"{L}{num(pos[L]) if L in 'XYZ' else _fmt(pos[L], 4)}" for L in "XYZAB"))
    if incremental:
        out.append("G91")
    out.append(f"G01 F{num(feed)}")
    plane = 17
    n = draw(st.integers(1, max_moves))
    bad_at = draw(st.integers(0, n - 1)) if outside else -1
    for i in range(n):
        kind = draw(st.sampled_from(["line", "line", "rapid", "arc", "arc", "dwell", "rot", "zero"]))
        pre = draw(st.sampled_from(["", "", "", f"N{10 * (i + 1)} "]))
        if i == bad_at:
            L = draw(st.sampled_from("XYZ"))  # (an A beyond the wrist's range is refused as it is read)
            if L == "Z":
                target = {"Z": round(LO["Z"] - draw(st.floats(250, 400)), 3)}
            else:
                target = {L: round(HI[L] + draw(st.floats(250, 400)), 3)}
            out.append(pre + "G01 " + axes(target))
            commit(target)
            continue
        if kind in ("line", "rapid"):
            target = {}
            for L in draw(st.sets(st.sampled_from("XYZAB"), min_size=1)):
                if L in "XYZ":
                    target[L] = round(draw(st.floats(LO[L], HI[L])), 3)
                else:
                    target[L] = round(draw(st.floats(-ANG, ANG)), 3)
            code = "G00" if kind == "rapid" else "G01"
            out.append(pre + code + " " + axes(target))
            commit(target)
        elif kind == "rot":
            target = {"A": round(draw(st.floats(-ANG, ANG)), 2), "B": round(draw(st.floats(-ANG, ANG)), 2)}
            out.append(pre + "G01 " + axes(target) + f" F{draw(st.integers(2000, 9000))}")
            out.append(f"G01 F{num(feed)}")  # back to the tip feed (that line only sets F)
            commit(target)
        elif kind == "zero":
            out.append(pre + "G01 " + axes({"X": pos["X"]}))
        elif kind == "dwell":
            out.append(pre + draw(st.sampled_from(["G04 P0.05", "G4 P0", "M00", "M01"])))
        else:
            new_plane = draw(st.sampled_from([17, 17, 18, 19]))
            p, q, nrm, _ = PLANES[new_plane]
            r = draw(st.floats(2.0, 20.0))
            phi0 = draw(st.floats(0, 2 * math.pi))
            cp, cq = pos[p] - r * math.cos(phi0), pos[q] - r * math.sin(phi0)
            if not (LO[p] <= cp - r and cp + r <= HI[p] and LO[q] <= cq - r and cq + r <= HI[q]):
                out.append(pre + "G01 " + axes({p: pos[p]}))
                continue
            if new_plane != plane:
                out.append(f"G{new_plane}")
                plane = new_plane
            full = draw(st.integers(0, 5)) == 0
            sweep = 2 * math.pi if full else draw(st.floats(0.2, 2 * math.pi - 0.2))
            ccw = draw(st.booleans())
            phi1 = phi0 + (sweep if ccw else -sweep)
            target = {p: round(cp + r * math.cos(phi1), 4), q: round(cq + r * math.sin(phi1), 4)}
            if full:
                target = {p: pos[p], q: pos[q]}
            if draw(st.booleans()):  # helix
                target[nrm] = round(min(max(pos[nrm] + draw(st.floats(-5, 5)), LO[nrm]), HI[nrm]), 3)
            if draw(st.booleans()):
                target["A"] = round(draw(st.floats(-ANG, ANG)), 2)
            words = [("G03" if ccw else "G02"), axes(target)]
            use_r = not full and draw(st.booleans())
            if use_r:
                words.append("R" + num(r if sweep <= math.pi else -r))
            else:
                words.append(CENTRE_LETTER[p] + num(cp - pos[p]))
                words.append(CENTRE_LETTER[q] + num(cq - pos[q]))
                if full and draw(st.integers(0, 3)) == 0:
                    words.append("P2")
            out.append(pre + " ".join(w for w in words if w))
            commit(target)
        if draw(st.integers(0, 4)) == 0:
            out.append(draw(st.sampled_from(["", "(comment)", "; note", "/G00 X999 (block delete)",
                                             "M05", "S8000 M03", "G64 P0.01", "G61"])))
    out.append(draw(st.sampled_from(["M30", "M02", "M30 (end)"])))
    if draw(st.booleans()):  # after M30 nothing is read, not even errors
        out.append(draw(st.sampled_from(["G01 X9999 F1", "garbage & #1 [2]", "G05.1 X1", "%", "\x00\xff"])))
    if draw(st.integers(0, 3)) == 0:
        out = ["%"] + out + ["%"]
    text = (draw(st.sampled_from(["\n", "\r\n"]))).join(out) + draw(st.sampled_from(["\n", "", "\r\n"]))
    return text.lower() if lower else text


#: What mutations insert.
NASTY = [
    "1e308", "1e-320", "9" * 400, "0." + "0" * 330 + "1", "nan", "inf", "-inf", "NaN", "Infinity",
    "(" * 40 + ")" * 40, "((((", "))", "(", ")", ";", "%", "/", "#1", "#<x>", "[1+2]", "\x00",
    "\r", "\r\n", "\n", "\t", " ", "\xff", "\xc3", "\xef\xbb\xbf", "\xe9", "G2", "G3", "G91", "G90",
    "G20", "G21", "G93", "G41", "G92", "G81", "G5.1", "G18", "G19", "G90.1", "M30", "M2", "M6",
    "M99", "O100", "X", "F", "F0", "F-1", "P2", "P0.5", "R5", "R-5", "I5", "K3", "C1", "U2", "E3",
    "N5", "T1", "T-1", "H1", "Q1", "D1", "L2", "--", "..", "+", "-", ".", "1.2.3", "X1X2", "G0G1",
    "&", "@", "$", "\x01", "\x7f", "\u00e9", "G04 P-1", "G64 P-1", "G4",
]
_WORD = re.compile(rb"[A-Za-z][ \t]*[-+.0-9]*")
_NUMBER = re.compile(rb"(?<=[A-Za-z])[-+]?[0-9]*\.?[0-9]+")
#: Values that number mutations put in.
NUMBERS = ["0", "-0", "0.000001", "0.000000001", "-0.0001", "1", "2", "-1", "0.5", "45", "-45", "45.0001",
           "90", "180", "-180", "359.9999", "360", "720", "1000", "5000", "-5000", "99999", "1" + "0" * 20]


@st.composite
def mutated(draw, base=None) -> bytes:
    """A valid program with 1 to 4 random mutations: characters inserted, deleted or replaced,
    a word duplicated, a line end dropped, a nasty token inserted."""
    b = bytearray(draw(base if base is not None else programs()).encode("utf-8", "surrogatepass"))
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["insert", "delete", "replace", "duplicate", "join", "nasty", "nasty",
                                   "number", "number", "number"]))
        at = draw(st.integers(0, max(len(b) - 1, 0)))
        if op == "insert":
            b[at:at] = draw(st.binary(min_size=1, max_size=3))
        elif op == "delete":
            del b[at:at + draw(st.integers(1, 3))]
        elif op == "replace" and b:
            b[at] = draw(st.integers(0, 255))
        elif op == "duplicate":
            m = _WORD.search(bytes(b), at)
            if m:
                b[m.end():m.end()] = b" " + m.group()
        elif op == "join":
            nl = b.find(b"\n", at)
            if nl >= 0:
                del b[nl]
        elif op == "number":  # a valid program with odd values: tiny, zero, large, negative
            m = _NUMBER.search(bytes(b), at)
            if m:
                b[m.start():m.end()] = draw(st.one_of(
                    st.sampled_from(NUMBERS),
                    st.floats(-500, 500).map(lambda v: f"{v:.4f}"))).encode()
        else:
            b[at:at] = draw(st.sampled_from(NASTY)).encode("utf-8", "surrogatepass")
    return bytes(b)


#: Text of G-code-like tokens: letters, digits, signs, blanks, comments, junk, and some words.
_AXIS_NUMBER = re.compile(rb"(?<=[XYZABFRPxyzabfrp])[-+]?[0-9]*\.?[0-9]+")


@st.composite
def renumbered(draw, base=None) -> bytes:
    """A valid program with 1 to 3 axis, feed, radius or P values replaced by odd ones (zero,
    tiny, large, negative, just beyond a limit): syntax intact, geometry odd."""
    b = bytearray(draw(base if base is not None else programs(max_moves=5)).encode())
    for _ in range(draw(st.integers(1, 3))):
        found = list(_AXIS_NUMBER.finditer(bytes(b)))
        if not found:
            break
        m = draw(st.sampled_from(found))
        value = draw(st.one_of(st.sampled_from(NUMBERS), st.floats(-300, 300).map(lambda v: f"{v:.3f}")))
        b[m.start():m.end()] = value.encode()
    return bytes(b)


gcodeish = st.lists(st.sampled_from(
    list("GMXYZABFIJKRPNTSHQCUVWEDLOgxyzfm0123456789.-+ \t\r\n()%;/#[]&\x00")
    + ["\n", "1", "0", ".", " ", "G1 ", "G2 ", "X1 ", "F100 ", "\u00e9", "\udcff"]), max_size=120).map("".join)


# --- reader invariants -------------------------------------------------------------------------

def _lines(data: bytes) -> list[str]:
    data = data.removeprefix(b"\xef\xbb\xbf")
    head = data[:CR_PROBE_BYTES]
    if b"\n" not in head and b"\r" in head:  # CR line ends (docs/gcode.md)
        data = data.replace(b"\r", b"\n")
    return [ln.decode("utf-8", "replace") for ln in data.split(b"\n")]


def check_error(e: GCodeError, data: bytes, name: str = NAME) -> None:
    """A reading error: ``NAME:LINE:COL: message``, one short line, at a real place."""
    s = str(e)
    m = re.match(rf"{re.escape(name)}:(\d+):(\d+): (.+)\Z", s, re.S)
    assert m, s
    assert "\n" not in s and len(s) < 400, s
    assert (int(m[1]), int(m[2])) == (e.line, e.column)
    lines = _lines(data)
    assert 1 <= e.line <= len(lines), (s, len(lines))
    assert 1 <= e.column <= len(lines[e.line - 1]) + 1, (s, lines[e.line - 1][:100])


def check_program(p, data: bytes) -> None:
    """A program read: every column finite where it has a value, the NaNs where documented."""
    n = len(p)
    kind = p.kind
    assert set(np.unique(kind).tolist()) <= {0, 1, 2, 3, 4}
    nlines = len(_lines(data))
    assert ((p.line >= 1) & (p.line <= nlines)).all() and (np.diff(p.line) >= 0).all()
    assert p.end.shape == (n, 5) and np.isfinite(p.end).all()
    assert np.isfinite(p.start).all()
    feed_rows = (kind == MoveKind.LINE) | (kind == MoveKind.ARC_CW) | (kind == MoveKind.ARC_CCW)
    assert np.isfinite(p.feed_m_s[feed_rows]).all() and (p.feed_m_s[feed_rows] > 0).all()
    assert np.isnan(p.feed_m_s[~feed_rows]).all()
    arcs = (kind == MoveKind.ARC_CW) | (kind == MoveKind.ARC_CCW)
    assert np.isfinite(p.centre[arcs]).all() and np.isnan(p.centre[~arcs]).all()
    assert (p.turns[arcs] >= 1).all() and (p.turns[~arcs] == 0).all()
    sweep = arc_sweep_rad(p)
    assert np.isfinite(sweep[arcs]).all() and (sweep[arcs] > 0).all()
    tol = p.tolerance_m[~np.isnan(p.tolerance_m)]
    assert np.isfinite(tol).all() and (tol > 0).all()
    assert np.isfinite(p.dwell_s).all() and (p.dwell_s >= 0).all()
    tl = p.tool_length_m[~np.isnan(p.tool_length_m)]
    assert np.isfinite(tl).all()
    assert set(np.unique(p.plane).tolist()) <= {17, 18, 19}
    stats = program_stats(p)
    json.dumps(stats, allow_nan=False)  # raises on NaN or infinity


def read_checked(data: bytes | str, name: str = NAME):
    """Read with every invariant checked; return the outcome."""
    raw = data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data
    try:
        p = read_program(data, name=name, start_pose=HOME)
    except GCodeError as e:
        check_error(e, raw, name)
        _event("read: error")
        return "error", str(e)
    _event("read: ok")
    check_program(p, raw)
    return "ok", p


# --- convert --------------------------------------------------------------------------------

RUNNER = CliRunner()
FILE_LINE = r"(\d+)"


def _no_nonfinite(obj, where="summary"):
    if isinstance(obj, float):
        assert math.isfinite(obj), where
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _no_nonfinite(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _no_nonfinite(v, f"{where}[{i}]")


def _reject_constant(c):
    raise AssertionError(f"{c} in a JSON output")


def check_summary(path: Path) -> dict:
    text = path.read_text()
    s = json.loads(text, parse_constant=_reject_constant)
    _no_nonfinite(s)
    return s


def check_table(path: Path, fmt: str) -> int:
    if fmt == "csv":
        with open(path) as fh:
            header = fh.readline().strip().split(",")
        assert len(header) == 32
        body = path.read_text().lower()
        assert "nan" not in body and "inf" not in body
        a = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    elif fmt == "npz":
        with np.load(path) as z:
            a = np.column_stack([np.asarray(z[k], dtype=float).ravel() for k in z.files if k != "summary"
                                 and np.asarray(z[k]).dtype.kind in "fiu"])
    else:
        from scipy.io import loadmat

        m = loadmat(path)
        a = np.column_stack([np.asarray(v, dtype=float).ravel() for k, v in m.items()
                             if not k.startswith("__") and isinstance(v, np.ndarray) and v.dtype.kind in "fiu"])
    assert a.shape[0] >= 1
    assert np.isfinite(a).all()
    return a.shape[0]


#: The notice a command prints when its kernels take over a second to compile or load from numba's
#: cache (orthoglide_cam._numba: a loaded machine is enough): not an error.
KERNEL_NOTICE = re.compile(r"compiling [^\n]+ \(once\) \.\.\.")


def check_stderr_lines(stderr: str, prog: str, code: int, nlines: int) -> None:
    """Every error line names the program and a line, or says it is the approach/return moves
    (the warnings, ``warning: ...`` lines, and the kernels' notice are not errors)."""
    lines = [ln for ln in stderr.splitlines()
             if ln.strip() and not ln.startswith("warning: ") and not KERNEL_NOTICE.fullmatch(ln)]
    if code == 2:  # FILE:LINE:COL: (reading) or FILE:LINE: (a motion too long to plan)
        assert len(lines) == 1, stderr
        if lines[0] == f"orthoglide-cam: {prog}: no motion in the program":
            return
        m = re.match(rf"orthoglide-cam: {re.escape(prog)}:(\d+):(?:\d+:)? \S", lines[0])
        assert m, stderr
        assert 1 <= int(m[1]) <= nlines, stderr
    elif code == 1:
        assert lines, "exit 1 without a violation on stderr"
        for ln in lines:
            m = re.match(rf"{re.escape(prog)}(?::(\d+)| \(approach/return\)): \S", ln)
            if m and m[1] is None:  # line 0: the approach from or the return to home
                continue
            if m:
                assert 0 <= int(m[1]) <= nlines, ln
            else:
                assert re.fullmatch(rf"{re.escape(prog)}: \d+ violating sample\(s\) in all; see the summary", ln), ln
    else:
        assert not lines, stderr


def run_cli(args: list[str]):
    res = RUNNER.invoke(cli, args)
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        import traceback

        raise AssertionError("".join(traceback.format_exception(res.exception))) from res.exception
    assert "Traceback" not in res.stdout + res.stderr, res.stderr
    assert res.exit_code in (0, 1, 2), (res.exit_code, res.stderr)
    return res


def convert_checked(data: bytes, workdir: Path, fmt: str = "csv", extra=()) -> int:
    """convert in-process with every invariant; returns the exit code."""
    workdir.mkdir(parents=True, exist_ok=True)
    prog = workdir / "prog.ngc"
    prog.write_bytes(data)
    out = workdir / "out"
    res = run_cli(["convert", str(prog), "-o", str(out), "--plots", "none", "--format", fmt, *extra])
    code = res.exit_code
    _event(f"convert exit {code}")
    files = sorted(os.listdir(out)) if out.exists() else []
    check_stderr_lines(res.stderr, str(prog), code, len(_lines(data)))
    if code == 0:
        assert files == sorted([f"prog.{fmt}", "prog.summary.json"]), files
        s = check_summary(out / "prog.summary.json")
        assert s["feasible"] is True
        rows = check_table(out / f"prog.{fmt}", fmt)
        assert rows == s["samples"]
    elif code == 1:
        assert files == ["prog.summary.json"], files  # the summary, no table, no temporary
        s = check_summary(out / "prog.summary.json")
        assert s["feasible"] is False and s["violations"]
    else:
        assert files == [], files
    return code


def cheap_to_run(data: bytes) -> bool:
    """Reads, and short enough to convert in a test (cycle well under a minute, small tables)."""
    try:
        p = read_program(data, name=NAME, start_pose=HOME)
    except GCodeError:
        return True  # exit 2, immediate
    s = program_stats(p)
    feeds = p.feed_m_s[~np.isnan(p.feed_m_s)]
    slowest = float(feeds.min()) if feeds.size else 1.0
    box = np.array(s["tip_max_m"]) - np.array(s["tip_min_m"])
    turn = max(np.abs(s["orientation_min_rad"]).max(), np.abs(s["orientation_max_rad"]).max())
    estimate = s["feed_length_m"] / slowest + s["rapid_length_m"] / 0.05 + s["dwell_s"]
    return estimate < 30 and box.max() < 2.0 and turn < 2 * math.pi and len(p) < 200


@pytest.fixture(scope="module")
def warm():
    """Compile the planner once (numba cache) before the timed hypothesis runs."""
    with tempfile.TemporaryDirectory() as d:
        convert_checked(b"G21 G90\nG01 X-20 Y-20 Z-120 F3000\nM30\n", Path(d))


# The longest fuzz tests run a third of their examples in the fast tier and a longer twin
# (``..._long``, other examples: hypothesis derives them from the test's name) in the slow tier.

@fuzz(8)
@given(programs())
def test_convert_valid_programs(warm, text):
    """Valid programs inside the workspace convert: exit 0, a complete table and summary."""
    converts(text)


@pytest.mark.slow  # long fuzzing: 25 more
@fuzz(25)
@given(programs())
def test_convert_valid_programs_long(warm, text):
    converts(text)


def converts(text: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        code = convert_checked(text.encode(), Path(d))
    assert code == 0


@fuzz(12)
@given(programs(max_moves=4, outside=True))
def test_convert_out_of_workspace(warm, text):
    """A move out of the workspace: exit 1, the violations on
    stderr with their lines, the summary written, no table."""
    with tempfile.TemporaryDirectory() as d:
        code = convert_checked(text.encode(), Path(d))
    assert code == 1


def convert_or_read(data: bytes) -> None:
    """Convert with every invariant checked; a program too long to plan in a test is only read."""
    if not cheap_to_run(data):
        _event("too long to convert: only read")
        read_checked(data)
        return
    with tempfile.TemporaryDirectory() as d:
        convert_checked(data, Path(d))


@fuzz(20)
@given(mutated(programs(max_moves=4)))
def test_convert_mutated_programs(warm, data):
    """Mutated programs: exit 0, 1 or 2 with every invariant (those too long to plan in a test
    are only read)."""
    convert_or_read(data)


@pytest.mark.slow  # long fuzzing: 60 more
@fuzz(60)
@given(mutated(programs(max_moves=4)))
def test_convert_mutated_programs_long(warm, data):
    convert_or_read(data)


@fuzz(8)
@given(renumbered())
def test_convert_renumbered_programs(warm, data):
    """Valid syntax, odd values: zero-length and tiny moves, huge feeds, arcs that no longer
    close, moves far out of the workspace."""
    convert_or_read(data)


@pytest.mark.slow  # long fuzzing: 50 more
@fuzz(50)
@given(renumbered())
def test_convert_renumbered_programs_long(warm, data):
    convert_or_read(data)


@fuzz(40)
@given(st.one_of(st.binary(max_size=300), gcodeish.map(lambda s: s.encode("utf-8", "surrogatepass"))))
def test_convert_random_input(warm, data):
    convert_or_read(data)


@pytest.mark.parametrize("fmt", ["npz", "mat"])
def test_convert_other_formats(warm, tmp_path, fmt):
    text = ("G21 G90 G64 P0.02\nG00 X-20 Y-20 Z-120 A5 B-5\nG01 X10 Y-10 Z-130 A10 B5 F3000\n"
            "G02 X20 Y0 I0 J10\nG03 X-10 Y20 Z-140 R30 A-10\nM30\n")
    assert convert_checked(text.encode(), tmp_path / "ok", fmt) == 0
    outside = text.replace("M30", "G01 X250\nM30")
    assert convert_checked(outside.encode(), tmp_path / "bad", fmt) == 1


def test_check_command_json_is_finite(warm, tmp_path):
    prog = tmp_path / "p.ngc"
    prog.write_text("G21 G90\nG00 X-20 Y-20 Z-120\nG01 X10 F3000\nG4 P0.1\nG01 A20 F7200\nM30\n")
    res = run_cli(["check", str(prog), "--json"])
    assert res.exit_code == 0
    _no_nonfinite(json.loads(res.stdout, parse_constant=_reject_constant))


def test_missing_file_is_a_file_level_error(tmp_path):
    res = run_cli(["convert", str(tmp_path / "none.ngc"), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2 and not (tmp_path / "out").exists()
    assert res.stderr.strip() == f"orthoglide-cam: {tmp_path / 'none.ngc'}: No such file or directory"
    res = run_cli(["check", str(tmp_path / "nope.ngc")])
    assert res.exit_code == 2
    assert res.stderr.strip() == f"orthoglide-cam: {tmp_path / 'nope.ngc'}: No such file or directory"


# Absurd but readable values: reported from the programmed poses, without planning (they once
# crashed the planner with a MemoryError or a ValueError).
ABSURD = [
    ("x-1e12-mm", "G21 G90\nG00 X-20 Y-20 Z-120\nG01 X1000000000000 F3000\nM30\n"),  # MemoryError
    ("x-1e99-mm", "G21 G90\nG00 X-20 Y-20 Z-120\nG01 X1" + "0" * 99 + " F3000\nM30\n"),  # ValueError
]


class _Ran:
    """What the tests of a conversion read of its run: the exit code and stderr."""

    def __init__(self, returncode: int, stderr: str):
        self.returncode, self.stderr = returncode, stderr


#: How the absurd values and the motions too long to plan are converted: in-process (click's
#: CliRunner, every invariant of run_cli: no exception, no traceback) in the fast tier; the
#: installed command in a real process (1.2 s each, its start mostly) in the slow tier. What they
#: test is the values' handling, the same code either way; a real process's exit codes and stderr
#: are test_subprocess_convert's.
HOW = ["in-process", pytest.param("process", marks=pytest.mark.slow)]


def _convert_process(tmp_path, name: str, text: str, how: str = "process"):
    """``convert`` of text, by the installed command in a real process (``how="process"``) or
    in-process: (program, output folder, its exit code and stderr)."""
    prog = tmp_path / name
    prog.write_text(text)
    out = tmp_path / "out"
    args = ["convert", str(prog), "-o", str(out), "--plots", "none", "-q"]
    if how == "in-process":
        res = run_cli(args)
        return prog, out, _Ran(res.exit_code, res.stderr)
    if not EXE.exists():
        pytest.skip(f"{EXE} not installed")
    proc = subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=60)
    assert "Traceback" not in proc.stderr, proc.stderr[-300:]
    return prog, out, proc


@pytest.mark.parametrize("how", HOW)
@pytest.mark.parametrize("label, text", ABSURD, ids=[a[0] for a in ABSURD])
def test_absurd_values_exit_1(tmp_path, label, text, how):
    prog, out, proc = _convert_process(tmp_path, "absurd.ngc", text, how)
    assert proc.returncode == 1
    assert sorted(os.listdir(out)) == ["absurd.summary.json"]


@pytest.mark.parametrize("how", HOW)
def test_absurd_angle_is_refused_as_a_rotary_table_angle(tmp_path, how):
    # A = 1e20 deg once crashed the planner (ValueError); it is now refused as it is read: an angle
    # beyond the wrist's range reads as a rotary table's (docs/gcode.md), exit 2, nothing written.
    text = "G21 G90\nG00 X-20 Y-20 Z-120 A100000000000000000000\nM30\n"
    prog, out, proc = _convert_process(tmp_path, "absurd.ngc", text, how)
    assert proc.returncode == 2
    check_stderr_lines(proc.stderr, str(prog), 2, 3)
    assert "beyond the wrist's range for A" in proc.stderr
    assert not out.exists() or os.listdir(out) == []


# Motions too long to plan (more than 1e6 s): exit 2 with one FILE:LINE: message. Found by these
# tests: the slow feed once made the planner allocate the samples of a 6e7 s motion
# (MemoryError), the long dwell was refused as "line 3: ..." without the file name.
TOO_LONG = [
    ("feed-1e-5", "G21 G90\nG00 X-20 Y-20 Z-120\nG01 X-30 F0.00001\nM30\n"),
    ("dwell-1e8-s", "G21 G90\nG00 X-20 Y-20 Z-120\nG04 P100000000\nM30\n"),
]


@pytest.mark.parametrize("how", HOW)
@pytest.mark.parametrize("label, text", TOO_LONG, ids=[a[0] for a in TOO_LONG])
def test_motion_too_long_to_plan(tmp_path, label, text, how):
    prog, out, proc = _convert_process(tmp_path, "long.ngc", text, how)
    assert proc.returncode == 2
    check_stderr_lines(proc.stderr, str(prog), 2, len(_lines(text.encode("utf-8", "surrogatepass"))))
    assert not out.exists() or os.listdir(out) == []


# --- real processes -----------------------------------------------------------------------------

def _subprocess_cases() -> list:
    rng = np.random.default_rng(8)
    return [
        ("valid", b"G21 G90 G64 P0.02\nG00 X-20 Y-20 Z-120\nG01 X10 Y-10 Z-130 A10 F3000\nM30\n", 0),
        ("out-of-workspace", b"G21 G90\nG00 X-20 Y-20 Z-120\nG01 X250 F3000\nM30\n", 1),
        ("random-bytes", rng.integers(0, 256, 2000, dtype=np.uint8).tobytes(), 2),
        ("non-utf8", b"G21\nG00 X-20 (\xe9t\xe9)\nG01 X\xff1 F100\n", 2),
        ("long-line", b"G21 M03" + b" " * 1_000_000 + b"\nG0 X1 " + b"(" * 1000 + b"\n", 2),
    ]


def _subprocess_params() -> list:
    """The cases as parameters: a real process for each exit code (0, 1, 2) and for the bytes
    that are not UTF-8 (echoed to a real stderr) in the fast tier; the long line's real process
    in the slow tier (test_subprocess_cases_in_process converts it in the fast tier)."""
    return [pytest.param(*case, marks=pytest.mark.slow) if case[0] == "long-line" else case
            for case in _subprocess_cases()]


@pytest.mark.parametrize("label, data, expected", _subprocess_cases(), ids=lambda v: v if isinstance(v, str) else "")
def test_subprocess_cases_in_process(warm, tmp_path, label, data, expected):
    """The real processes' cases converted in-process: their exit codes, with every invariant."""
    assert convert_checked(data, tmp_path) == expected


@pytest.mark.parametrize("label, data, expected", _subprocess_params(), ids=lambda v: v if isinstance(v, str) else "")
def test_subprocess_convert(tmp_path, label, data, expected):
    """The installed command, in a real process: exit code, stderr, outputs."""
    if not EXE.exists():
        pytest.skip(f"{EXE} not installed")
    prog = tmp_path / f"{label}.ngc"
    prog.write_bytes(data)
    out = tmp_path / "out"
    proc = subprocess.run([str(EXE), "convert", str(prog), "-o", str(out), "--plots", "none"],
                          capture_output=True, text=True, timeout=120)
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode == expected, proc.stderr
    check_stderr_lines(proc.stderr, str(prog), proc.returncode, len(_lines(data)))
    files = sorted(os.listdir(out)) if out.exists() else []
    want = {0: [f"{label}.csv", f"{label}.summary.json"], 1: [f"{label}.summary.json"], 2: []}[expected]
    assert files == sorted(want)
    for f in files:
        if f.endswith(".json"):
            check_summary(out / f)
        else:
            check_table(out / f, "csv")


@pytest.mark.slow  # a real process (test_missing_file_is_a_file_level_error: check and convert in-process)
def test_subprocess_missing_file(tmp_path):
    if not EXE.exists():
        pytest.skip(f"{EXE} not installed")
    proc = subprocess.run([str(EXE), "check", str(tmp_path / "nope.ngc")], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == f"orthoglide-cam: {tmp_path / 'nope.ngc'}: No such file or directory"
