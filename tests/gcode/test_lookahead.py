"""Fanuc's and Haas's look-ahead and smoothing switches (``gcode/lookahead.py``): passed over
with a warning alone on their block in their manuals' forms, refused in any other form (LinuxCNC's
codes of the same numbers keep their meaning)."""

from __future__ import annotations

import pytest

from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import read_program
from orthoglide_cam.gcode.ngc import read_ngc

ZERO = (0.0, 0.0, 0.0, 0.0, 0.0)
BODY = "G0 X1 Y2 Z-3\nG1 X5 F600\nG2 X7 Y4 I1 J1\n"
COLUMNS = ("kind", "line", "end", "feed_m_s", "exact_stop", "tolerance_m", "centre", "plane", "turns")

ACCEPTED = ["G05.1 Q1", "G5.1 Q0", "G05.1 Q1 R5", "G05.1 R10 Q1", "G05 P10000", "G5 P0", "G08 P1", "G8 P0",
            "G187", "G187 P1", "G187 P3 E0.01", "G187 E0.5", "N20 G05.1 Q1"]


def _read(text: str, **kw):
    return read_program(text, name="t.ngc", start_pose=ZERO, **kw)


def _same_moves(a, b, shift: int = 0) -> None:
    for k in COLUMNS:
        x, y = getattr(a, k), getattr(b, k)
        if k == "line":
            y = y + shift
        assert (x == y).all() if x.dtype.kind in "iub" else ((x == y) | ((x != x) & (y != y))).all(), k


@pytest.mark.parametrize("switch", ACCEPTED)
@pytest.mark.parametrize("fast", [True, False])
def test_a_switch_alone_on_its_block_is_passed_over_with_a_warning(switch, fast):
    plain = _read("G21 G90\n" + BODY, fast=fast)
    prog = _read(f"G21 G90\n{switch}\n" + BODY, fast=fast)
    _same_moves(prog, plain, shift=1)  # the same moves, one line later
    said = [w for w in prog.warnings if w.startswith("line 2:")]
    assert len(said) == 1 and "passed over" in said[0]
    code = switch.split()[1] if switch.startswith("N") else switch.split()[0]
    assert f"'{switch.split(' ', 1)[1] if switch.startswith('N') else switch}'" in said[0] and code in said[0]


def test_a_switch_in_a_program_of_the_language_too():
    """A program read by the language's interpreter (numbered parameters) passes them over too."""
    prog = read_ngc("#1 = 5\nG21 G90\nG05.1 Q1\nG0 X#1 Y2 Z-3\nG187 P2\nM30\n", name="t.ngc", start_pose=ZERO)
    assert [w.split(":")[0] for w in prog.warnings if "passed over" in w] == ["line 3", "line 5"]
    assert prog.end[-1, 0] == pytest.approx(0.005)


@pytest.mark.parametrize("text, column, phrase", [
    ("G05.1 Q2", 1, "G05.1 quadratic splines are not supported (G05.1 Q1 or Q0 alone"),
    ("G05.1 Q1 R11", 1, "G05.1 quadratic splines"),
    ("G05.1 Q1 X1", 1, "G05.1 quadratic splines"),
    ("G05.1 Q1 G90", 1, "G05.1 quadratic splines"),
    ("G90 G05.1 Q1", 5, "G05.1 quadratic splines"),
    ("G05.1 X1 Y1 I1 J1", 1, "G05.1 quadratic splines"),
    ("G05 P1", 1, "G05 cubic splines are not supported (G05 P10000 or G05 P0"),
    ("G05", 1, "G05 cubic splines"),
    ("G08 P2", 1, "lathe radius mode G08 is not supported (G08 P1 or P0"),
    ("G08 P1 X1", 1, "lathe radius mode G08"),
    ("G187 P0", 1, "G187 (Haas's smoothness setting) is passed over only alone on its block"),
    ("G187 P1 E-0.1", 1, "G187 (Haas's smoothness setting)"),
    ("G187 Q1", 1, "G187 (Haas's smoothness setting)"),
    ("G187 P1 X1", 1, "G187 (Haas's smoothness setting)"),
])
def test_any_other_form_is_refused_at_its_code(text, column, phrase):
    with pytest.raises(GCodeError) as info:
        _read(f"G21 G90\n{text}\n" + BODY)
    e = info.value
    assert (e.line, e.column) == (2, column) and phrase in e.message
