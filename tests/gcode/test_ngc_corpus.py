"""The LinuxCNC examples of ../shared/corpus that use the language (3D_Chips.ngc, daisy.ngc,
systems.ngc), read in place with read_ngc; their first moves against values worked out by hand
from the program text and LinuxCNC's rules. Also uses_language on the whole corpus."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import MoveKind
from orthoglide_cam.gcode.ngc import read_ngc, uses_language

CORPUS = Path(__file__).resolve().parents[3] / "shared" / "corpus"
ZERO = (0.0, 0.0, 0.0, 0.0, 0.0)
INCH = 0.0254


def corpus(name: str) -> Path:
    path = CORPUS / name
    if not path.is_file():
        pytest.skip(f"{name} not in the corpus")
    return path


def test_3d_chips():
    prog = read_ngc(corpus("3D_Chips.ngc"), start_pose=ZERO)
    # scales 1.0 and fscale 10000: line 21 N90G0Z[#<zscale>*10.] -> Z10; line 22 X53 Y-56.128;
    # line 23 G1 Z-25.372 F[#<fscale>*100] = F1e6 mm/min; G64 P.1 -> tolerance 0.1 mm
    assert prog.line[:3].tolist() == [21, 22, 23]
    assert prog.end[0, 2] == pytest.approx(0.010)
    assert prog.end[1, :2].tolist() == pytest.approx([0.053, -0.056128])
    assert prog.end[2, 2] == pytest.approx(-0.025372)
    assert prog.feed_m_s[2] == pytest.approx(1e6 * 1e-3 / 60)
    assert prog.tolerance_m[2] == pytest.approx(1e-4)
    assert prog.units == "mm"
    assert prog.blocks > len(prog) > 4000


def test_daisy():
    prog = read_ngc(corpus("daisy.ngc"), start_pose=ZERO)
    # o100 call: G0 X0Y0Z0A0 (line 25, inside o100), G4P2 (line 85), then 51 calls of o200, each
    # one G1 (line 63), G4P2 (line 156), G0 (line 157): 55 rows, inch
    assert len(prog) == 55 and prog.units == "inch"
    assert prog.line[:3].tolist() == [25, 85, 63]
    assert prog.kind[1] == MoveKind.DWELL and prog.dwell_s[1] == 2.0
    g = 440 * 1.781797
    f107, f104, f100 = g * 1.498307, g * 1.259921, g
    # call 1 [1] [#107] [#100/2] [#104/2] [0]: #61..#64 = 6400 6400 8000 80 (o100 call)
    # X: #2 = #107 * 1 / 6400, #41 = 0 -> not > 0 -> #41 = 0 + #2
    x1, y1, z1 = f107 / 6400, (f100 / 2) / 6400, (f104 / 2) / 8000
    assert prog.end[2, :3] / INCH == pytest.approx([x1, y1, z1], rel=1e-12)
    # call 2 [1] [#104] [#100/2] [#104/2] [0]: #41 > 0 -> #41 = x1 - #104/6400, same for Y, Z
    x2, y2, z2 = x1 - f104 / 6400, y1 - (f100 / 2) / 6400, z1 - (f104 / 2) / 8000
    assert prog.end[3, :3] / INCH == pytest.approx([x2, y2, z2], rel=1e-12, abs=1e-15)
    # G93: F[60/#1] = 60 with #1 = 1 -> the move takes 60 / F = 1 s
    if not np.isnan(prog.inverse_time_s[2]):
        assert prog.inverse_time_s[2] == pytest.approx(1.0)


def test_systems_up_to_its_spline():
    with pytest.raises(GCodeError) as e:
        read_ngc(corpus("systems.ngc"), start_pose=ZERO)
    assert "systems.ngc:15:1: G05.1 quadratic splines are not supported" in str(e.value)
    # the lines before the spline, read alone: G00 Z#1 = 0.1; X[2019*#3+#5] Y[1098*#3+#6]
    # with #3 = 0.00012: X 0.24228, Y 0.13176; G01 Z[0-#2] = -0.01 at F#4 = 100 per minute. The
    # file states no unit: the machine's default, mm here (LinuxCNC: its configuration's)
    head = corpus("systems.ngc").read_text().splitlines()[:14]
    prog = read_ngc("\n".join(head + ["M2"]) + "\n", name="systems-head.ngc", start_pose=ZERO)
    assert prog.line.tolist() == [12, 13, 14]
    assert prog.end[:, :3] * 1000 == pytest.approx(np.array([[0, 0, 0.1], [0.24228, 0.13176, 0.1],
                                                             [0.24228, 0.13176, -0.01]]))
    assert prog.feed_m_s[2] == pytest.approx(100 * 1e-3 / 60)


@pytest.mark.parametrize("name, expected", [
    ("3D_Chips.ngc", True), ("daisy.ngc", True), ("systems.ngc", True), ("3dtest.ngc", False),
    ("arcspiral.ngc", False), ("cds.ngc", False), ("tort.ngc", False),
])
def test_uses_language_on_the_corpus(name, expected):
    assert uses_language(corpus(name).read_bytes()) is expected


@pytest.mark.parametrize("text, expected", [
    (b"G1 X1 F100\n", False),
    (b"O1234\nG1 X1 F100\nM30\n", False),  # a program number
    (b"O0000(NAME)\nG0 X1\n", False),
    (b"o1234 (part [rev #2])\nG0 X1 ; #3 [4]\n", False),  # '#' and '[' in comments
    (b"G0 X1\nM9\nM09\nM30\n", False),  # M9, not M99
    (b"G1 X#1\n", True), (b"G1 X[1+2]\n", True), (b"#<a>=1\n", True),
    (b"o100 sub\n", True), (b"O100SUB\n", True), (b"o<x> call\n", True), (b"N10 o5 if [1]\n", True),
    (b"M98 P1000\n", True), (b"m 9 9\n", True), (b"M099\n", True), (b"M99.0\n", True), (b"M990\n", False),
    (b"(MSG, hello)\n", False), (b"( debug , x)\n", False),  # messages alone: comments
])
def test_uses_language_cases(text, expected):
    assert uses_language(text) is expected


def test_uses_language_is_exact_on_every_line():
    # no false negative: every line of the three language files that the plain lexer refuses for
    # a language reason is seen by uses_language on its own
    for name in ("3D_Chips.ngc", "daisy.ngc", "systems.ngc"):
        for line in corpus(name).read_bytes().splitlines():
            plain = line.split(b"(")[0].split(b";")[0]
            if b"#" in plain or b"[" in plain or plain.strip().lower().startswith(b"o"):
                assert uses_language(line + b"\n"), line


def test_plain_program_reads_the_same_through_the_language():
    # a plain program read by read_ngc gives the rows of read_program (same interpreter)
    from orthoglide_cam.gcode import read_program
    path = corpus("tort.ngc")
    a, b = read_program(path, start_pose=ZERO), read_ngc(path, start_pose=ZERO)
    assert np.array_equal(a.end, b.end) and np.array_equal(a.line, b.line)
    assert np.array_equal(a.centre, b.centre, equal_nan=True)
    assert math.isclose(float(np.nansum(a.feed_m_s)), float(np.nansum(b.feed_m_s)))
