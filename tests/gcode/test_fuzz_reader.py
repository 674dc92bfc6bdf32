"""Fuzzing the reader (issue 8, robustness): random bytes (not UTF-8 too), G-code-like text,
very long lines, NUL bytes, CR/CRLF, huge and tiny numbers, deep parentheses, and valid programs
with random mutations go through ``read_program`` on bytes and str with ``name=``, on a file,
with small chunks, and with every line through the exact interpreter (``fast=False``) -- all
must agree; and reading time is linear in the input size.

Invariants: never an exception but GCodeError; no NaN or infinity in the Program's columns or
program_stats; every error ``FILE:LINE:COL:`` at a real place, on one short line.

The generators of programs and the checks are those of ``tests/test_fuzz.py`` (which fuzzes
``convert``), imported from it; same settings (``FUZZ_SCALE``, ``FUZZ_RANDOM``).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, strategies as st

from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import Dialect, read_program
from test_fuzz import HOME, NAME, check_program, fuzz, gcodeish, mutated, programs, read_checked

COLUMNS = ("kind", "line", "end", "feed_m_s", "exact_stop", "tolerance_m", "centre", "plane",
           "turns", "dwell_s", "tool_length_m")


def same_program(a, b) -> None:
    for k in COLUMNS:
        x, y = getattr(a, k), getattr(b, k)
        assert x.dtype == y.dtype and x.shape == y.shape, k
        np.testing.assert_array_equal(x, y, err_msg=k)
    assert a.units == b.units


def outcome(fn):
    """('ok', Program) or ('error', message) of a reading."""
    try:
        return "ok", fn()
    except GCodeError as e:
        return "error", str(e)


def same_outcome(a, b) -> None:
    assert a[0] == b[0], (a, b)
    if a[0] == "ok":
        same_program(a[1], b[1])
    else:
        assert a[1] == b[1]


def read_all_ways(data: bytes) -> tuple:
    """The same bytes read from memory, from a file, with tiny chunks and through the exact
    interpreter only: the same program or the same error every time."""
    first = read_checked(data)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / NAME
        path.write_bytes(data)
        same_outcome(first, outcome(lambda: read_program(path, name=NAME, start_pose=HOME)))
        for size in (1, 7, 64):
            same_outcome(first, outcome(lambda: read_program(data, name=NAME, start_pose=HOME, chunk_bytes=size)))
            same_outcome(first, outcome(lambda: read_program(path, name=NAME, start_pose=HOME, chunk_bytes=size)))
    same_outcome(first, outcome(lambda: read_program(data, name=NAME, start_pose=HOME, fast=False)))
    return first


# --- the reader -----------------------------------------------------------------------------------
# Each fuzz test runs a few of its examples in the fast tier (40 of random bytes and of G-code-like
# text, their @examples always; 10 generated programs) and a longer twin (``..._long``, other
# examples: hypothesis derives them from the test's name) in the slow tier.

@fuzz(40)
@given(st.binary(max_size=400))
@example(b"\xff\xfe\x00G\x00 \x00X\x001")  # UTF-16
@example(b"G0 X1\x00\nG0 X2")
@example(b"\xef\xbb\xbfG0 X1\rG0 X2\r")
@example(b"G0 X1 (\xe9t\xe9 \xff)\nG0 Y\xc3")
def test_reader_random_bytes(data):
    read_all_ways(data)


@pytest.mark.slow  # long fuzzing: 300 more
@fuzz(300)
@given(st.binary(max_size=400))
def test_reader_random_bytes_long(data):
    read_all_ways(data)


@fuzz(40)
@given(gcodeish)
@example("G1 X1 F" + "9" * 400)
@example("G91 G0 X" + "9" * 99 + "\n" * 3 + "G0 X" + "9" * 99)
@example("G0 X1 (\udcff)\nG0 X\udc80")  # lone surrogates (text decoded with surrogateescape)
@example("G1 X1 F1e308\n")
@example("G1 Xnan Finf\n")
@example("G1 X0." + "0" * 330 + "1 F100\n")
@example("G0 X1\nG2 X1 Y0 R" + "9" * 99 + " F100")
@example("G2 X10 Y0 P" + "9" * 400 + " I5 F100")
@example("T" + "9" * 400 + " M6")
@example("G" + "9" * 400)
@example("M3" + " " * 5000)
@example("(" * 1000 + "a" + ")" * 1000)
def test_reader_gcode_like_text(text):
    read_text_all_ways(text)


@pytest.mark.slow  # long fuzzing: 300 more
@fuzz(300)
@given(gcodeish)
def test_reader_gcode_like_text_long(text):
    read_text_all_ways(text)


def read_text_all_ways(text: str) -> None:
    raw = text.encode("utf-8", "surrogatepass")
    read_checked(text)  # the str itself
    read_all_ways(raw)


@pytest.mark.slow  # long fuzzing: 250 mutated programs (about 5 s)
@fuzz(250)
@given(mutated())
def test_reader_mutated_programs(data):
    read_all_ways(data)


@fuzz(10)
@given(programs())
def test_reader_reads_generated_programs(text):
    """The generator's programs are valid: they read (so the mutations start from good ones)."""
    reads_and_is_valid(text)


@pytest.mark.slow  # long fuzzing: 60 more
@fuzz(60)
@given(programs())
def test_reader_reads_generated_programs_long(text):
    reads_and_is_valid(text)


def reads_and_is_valid(text: str) -> None:
    kind, p = read_all_ways(text.encode())
    assert kind == "ok", p
    assert len(p) >= 1


@fuzz(40)
@given(st.sampled_from(["G0 X1 ", "M3 ", "G1 X1 F1 (", ";", "G0 X", "%", "X1 "]), st.sampled_from(
    [" ", "\t", "\r", "1", "(", ")", "X", "(a)", "\x00", "\xff", ".", "-"]), st.integers(1000, 100_000))
def test_reader_long_lines(prefix, unit, n):
    """A single line of up to 100,000 characters of one kind (blanks, digits, comments...)."""
    data = (prefix + unit * (n // len(unit))).encode("utf-8", "surrogatepass")
    read_checked(data)


def test_error_messages_stay_short():
    """A word quoted in a message is cut: a 100,000-digit number does not make a 100 kB line."""
    for text in ("G1 X1.1" + "1" * 100_000 + ".2 F1", "G0 X" + "9" * 100_000, "M" + "0" * 100_000 + "428",
                 "G" + "0" * 100_000 + "1.5 X1"):
        with pytest.raises(GCodeError) as info:
            read_program(text, name=NAME)
        assert len(str(info.value)) < 200, str(info.value)[:300]


@pytest.mark.parametrize("text, where, phrase", [
    ("G0 X" + "9" * 309, (1, 4), "number out of range 'X99999"),  # would be infinity
    ("G0 X1" + "0" * 100, (1, 4), "number out of range"),  # 1e100: finite, refused
    ("G0 X1" + "0" * 99, None, None),  # 1e99 mm reads (the machine check refuses it)
    ("G1 X1 F" + "9" * 400, (1, 7), "number out of range 'F"),
    ("G4 P" + "9" * 400, (1, 4), "number out of range 'P"),
    ("G2 X10 Y0 P" + "9" * 400 + " I5 F100", (1, 11), "number out of range 'P"),  # was OverflowError
    ("T" + "9" * 400 + " M6", (1, 1), "number out of range 'T"),  # was OverflowError
    ("G" + "9" * 400, (1, 1), "number out of range 'G"),  # was OverflowError
    ("M" + "9" * 400, (1, 1), "number out of range 'M"),  # was OverflowError
    ("G43 H" + "9" * 400, (1, 5), "number out of range 'H"),  # was OverflowError
    ("G0 X1\nG2 X1 Y0 R" + "9" * 400 + " F100", (2, 10), "number out of range 'R"),
    ("G0 X0." + "0" * 330 + "1", None, None),  # 1e-331: rounds to 0, as float() does
    ("G1 X1 F0." + "0" * 400 + "1", (1, 1), "feed rate F0"),  # rounds to 0
])
def test_huge_and_tiny_numbers(text, where, phrase):
    if where is None:
        p = read_program(text, name=NAME, start_pose=(0, 0, 0, 0, 0))
        check_program(p, text.encode())
        return
    with pytest.raises(GCodeError) as info:
        read_program(text, name=NAME)
    assert (info.value.line, info.value.column) == where and phrase in str(info.value), str(info.value)[:200]


def test_incremental_sums_stay_finite():
    """The largest numbers summed over many incremental lines cannot overflow."""
    big = "9" * 99 + ".9"
    text = "G91 G0 X" + big + " Y-" + big + " A" + big + "\n"
    wide = Dialect(alpha_range_rad=(-math.inf, math.inf), beta_range_rad=(-math.inf, math.inf))
    p = read_program(text * 2000, name=NAME, dialect=wide)
    check_program(p, (text * 2000).encode())


def test_surrogates_in_str_source():
    """A str with lone surrogates reads like the same bytes that are not UTF-8 (was
    UnicodeEncodeError)."""
    p = read_program("G0 X1 (\udcff)\n", name=NAME)
    assert len(p) == 1
    with pytest.raises(GCodeError) as info:
        read_program("G0 X1 \udcff\n", name=NAME)
    assert str(info.value).startswith(f"{NAME}:1:7: unexpected character")



# --- the reader's bounds (issue 18): long lines, carriage returns -------------------------------


@fuzz(25)
@given(programs(), st.data())
def test_a_cr_anywhere_is_a_line_end_or_an_error_never_a_merge(text, data):
    """A CR put anywhere in an LF program: the same program (a CR before a line end), or an
    error; never another program read silently (two blocks joined, digits joined). 25 examples
    here, 60 in the slow tier's twin."""
    a_cr_is_a_line_end_or_an_error(text, data)


@pytest.mark.slow  # long fuzzing: 60 more
@fuzz(60)
@given(programs(), st.data())
def test_a_cr_anywhere_is_a_line_end_or_an_error_never_a_merge_long(text, data):
    a_cr_is_a_line_end_or_an_error(text, data)


def a_cr_is_a_line_end_or_an_error(text, data) -> None:
    raw = text.encode()
    if b"\r" in raw or b"\n" not in raw:
        return
    i = data.draw(st.integers(0, len(raw)), label="cr at")
    mutated = raw[:i] + b"\r" + raw[i:]
    before, after = read_checked(raw), read_all_ways(mutated)
    if after[0] == "ok":
        assert before[0] == "ok", (before, mutated)
        same_program(before[1], after[1])
    elif raw[i:i + 1] in (b"\n", b""):
        same_outcome(before, after)  # a CR of a line end changes nothing, not even an error


@pytest.mark.slow  # stress: lines of 1 MiB read eight ways (the limit's own cases: test_reader_limits.py)
@fuzz(6)
@given(st.sampled_from([b"", b"G21\n", b"G1 X1 F100\n", b"G1 Q1\n"]),
       st.sampled_from([b"\0", b"X1", b" ", b"(a)", b"\r", b"9"]), st.integers(-3, 3))
def test_lines_about_the_length_limit(head, unit, k):
    """Lines of about MAX_LINE_BYTES: read or refused alike every way, a line beyond the limit at its
    first column (unless an earlier line fails first)."""
    from orthoglide_cam.gcode.reader import MAX_LINE_BYTES
    n = MAX_LINE_BYTES + k
    line = (unit * (n // len(unit) + 1))[:n]
    out = read_all_ways(head + line + b"\nM30\n")
    if k > 0 and head != b"G1 Q1\n":
        where = head.count(b"\n") + 1
        assert out == ("error", f"{NAME}:{where}:1: line longer than {MAX_LINE_BYTES} bytes "
                                "(the longest line read; is this a G-code program?)")
    elif out[0] == "error":
        assert "line longer than" not in out[1]

# --- reading time is linear in the input size -------------------------------------------------

_TIMING = textwrap.dedent("""
    import json, sys, time
    from orthoglide_cam.errors import GCodeError
    from orthoglide_cam.gcode import read_program
    shapes = {SHAPES}
    out = {}
    for name, (expr, sizes) in shapes.items():
        make = eval("lambda n: " + expr)
        times = []
        for n in sizes:
            data = make(n).encode("utf-8", "surrogatepass")
            best = float("inf")
            for _ in range(3 if n < sizes[-1] else 2):
                t0 = time.perf_counter()
                try:
                    read_program(data, name="t.ngc")
                except GCodeError:
                    pass
                best = min(best, time.perf_counter() - t0)
            times.append(best)
            if len(times) > 1 and not best <= {SLACK} * n / sizes[len(times) - 2] * max(times[-2], {FLOOR}):
                break  # beyond linear already: the next size could take very long
        out[name] = times
    print(json.dumps(out))
""")

# 1,000 first: a quadratic case fails there, before a size that would take minutes
LINE_SIZES = (1_000, 10_000, 100_000, 1_000_000)  # characters on one line
MANY_SIZES = (1_000, 10_000, 100_000)  # lines
#: Programs that grow with n: one long line (characters) or many lines.
SHAPES = {
    "trailing blanks after an M code": ("'M3' + ' ' * n", LINE_SIZES),
    "trailing blanks after a move": ("'G0 X1' + ' ' * n", LINE_SIZES),
    "leading blanks": ("' ' * n + 'M3 S1'", LINE_SIZES),
    "blanks inside a number": ("'M3 S' + '1 ' * (n // 2)", LINE_SIZES),
    "blanks then a letter": ("'M3 S1' + ' 1' * (n // 2) + ' X'", LINE_SIZES),
    "one long comment": ("'G0 X1 (' + 'a' * n + ')'", LINE_SIZES),
    "unclosed comment": ("'M3 (' + 'a' * n", LINE_SIZES),
    "many comments": ("'G0 X1 ' + '(a)' * (n // 3)", LINE_SIZES),
    "many open parentheses": ("'G0 X1 ' + '(a' * (n // 2)", LINE_SIZES),
    "deep parentheses": ("'G0 X1 ' + '(' * (n // 2) + ')' * (n // 2)", LINE_SIZES),
    "a long number": ("'G0 X' + '1' * n", LINE_SIZES),
    "a long decimal": ("'G0 X0.' + '1' * n", LINE_SIZES),
    "a semicolon comment": ("'G0 X1 ;' + '(' * n", LINE_SIZES),
    "letters only": ("'X' * n", LINE_SIZES),
    "repeated M words": ("'M3 ' * (n // 3)", LINE_SIZES),
    "non-UTF-8 bytes": ("'G0 X1 ' + '\\udcff' * n", LINE_SIZES),
    "NUL bytes": ("'G0 X1' + '\\x00' * n", LINE_SIZES),
    "percent line": ("'%' + 'a' * n + '\\nG0 X1\\n%'", LINE_SIZES),
    "fast lines": ("'G01 X1.5 Y-2.25 Z-100 A5 B-5 F3000\\n' * n", MANY_SIZES),
    "exact lines (M code)": ("'M03 S1000\\n' * n", MANY_SIZES),
    "comment lines": ("'(comment)\\n' * n", MANY_SIZES),
    "incremental arcs": ("'G91 G17 G02 X0 Y0 I1 J0 F100\\n' * n", MANY_SIZES),
    "CRLF lines": ("'G0 X1\\r\\n' * n", MANY_SIZES),
    "blank lines": ("'\\n' * n", MANY_SIZES),
}
FLOOR_S = 0.002  # times below this are mostly overhead and noise
SLACK = 4.0  # allowed excess over a linear growth


@pytest.mark.slow
def test_reading_time_is_linear():
    """A stress test of the slow tier (it measures wall-clock time, which the fast suite never does).
    Reading time grows at most linearly with the input (x SLACK), for a line of 1k, 10k, 100k
    and 1M characters and for 1k, 10k and 100k lines. Measured in a subprocess with a timeout,
    and a shape stops at its first step beyond linear, so that a quadratic regression fails
    instead of hanging the suite."""
    code = _TIMING.replace("{SHAPES}", repr(SHAPES)).replace("{SLACK}", repr(SLACK)).replace("{FLOOR}", repr(FLOOR_S))
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        raise AssertionError("reading time is far from linear: the measurements took over 120 s") from None
    assert proc.returncode == 0, proc.stderr
    times = json.loads(proc.stdout)
    bad = []
    for name, (_, sizes) in SHAPES.items():
        t = times[name]
        for (n1, t1), (n2, t2) in zip(zip(sizes, t), zip(sizes[1:], t[1:])):
            if not t2 <= SLACK * (n2 / n1) * max(t1, FLOOR_S):
                bad.append(f"{name}: {n1} -> {n2}: {t1:.4f} s -> {t2:.4f} s")
    assert not bad, "\n".join(bad)
