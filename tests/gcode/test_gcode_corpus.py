"""Real G-code by others (../shared/corpus, LinuxCNC's examples, GPL-2): every file either reads
or fails with a GCodeError that names its line. The files are read in place, never copied."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orthoglide_cam.errors import GCodeError
from orthoglide_cam.gcode import MoveKind, arc_sweep_rad, program_stats, read_program

CORPUS = Path(__file__).resolve().parents[3] / "shared" / "corpus"
FILES = sorted(CORPUS.glob("*.ngc")) if CORPUS.is_dir() else []
pytestmark = pytest.mark.skipif(not FILES, reason=f"corpus folder {CORPUS} absent")

#: what each file must do: ("reads", None) or ("fails", (line, words in the message))
EXPECTED = {
    "3dtest.ngc": ("reads", None),
    "arcspiral.ngc": ("reads", None),
    "cds.ngc": ("reads", None),
    "tort.ngc": ("reads", None),
    "boat-xyzac.ngc": ("fails", (2, "unsupported M code 'M428'")),
    "3D_Chips.ngc": ("fails", (8, "parameters")),
    "systems.ngc": ("fails", (1, "G92.1")),
    "daisy.ngc": ("fails", (3, "O-words")),
}


def _outcome(path: Path, **kw):
    try:
        return read_program(path, **kw)
    except GCodeError as e:
        return e


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_corpus_file_reads_or_names_its_line(path):
    got = _outcome(path)
    if isinstance(got, GCodeError):
        print(f"{path.name}: error: {got}")
        assert got.file == str(path) and got.line >= 1 and got.column >= 1
        assert str(got).startswith(f"{path}:{got.line}:{got.column}: ")
    else:
        st = program_stats(got)
        print(f"{path.name}: reads: {st['moves']['total']} rows {st['moves']}, "
              f"{st['path_length_m']:.3f} m, units {st['units']}")
        assert len(got) > 0 and np.isfinite(got.end).all()
    want, detail = EXPECTED.get(path.name, (None, None))
    if want == "reads":
        assert not isinstance(got, GCodeError), str(got)
    elif want == "fails":
        assert isinstance(got, GCodeError)
        line, words = detail
        assert got.line == line and words in got.message, str(got)


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_corpus_fast_path_matches_exact_interpreter(path):
    try:
        fast = read_program(path)
    except GCodeError as e:
        with pytest.raises(GCodeError) as info:
            read_program(path, fast=False)
        assert str(info.value) == str(e)
        return
    slow = read_program(path, fast=False)
    for k in ("kind", "line", "end", "feed_m_s", "centre", "plane", "turns", "tolerance_m"):
        np.testing.assert_array_equal(getattr(fast, k), getattr(slow, k), err_msg=k)


def _need(name: str) -> Path:
    path = CORPUS / name
    if not path.is_file():
        pytest.skip(f"{name} not in the corpus")
    return path


def test_boat_c_words_are_an_error_naming_the_line():
    """boat-xyzac.ngc first fails on M428 (a site-specific kinematics switch); with its M428 and
    M429 lines blanked (in memory, line numbers kept) the first C word is the error."""
    path = _need("boat-xyzac.ngc")
    lines = path.read_text().splitlines()
    blanked = "\n".join("" if ln.startswith(("M428", "M429")) else ln for ln in lines) + "\n"
    with pytest.raises(GCodeError) as info:
        read_program(blanked, name=path.name)
    e = info.value
    assert e.line == 13 and "no C axis" in e.message
    assert e.column == lines[12].index("C0.") + 1


def test_arcspiral_inch_r_arcs():
    p = read_program(_need("arcspiral.ngc"))
    assert p.units == "inch"
    assert int((p.kind == MoveKind.ARC_CW).sum()) == 999
    assert np.isnan(p.tolerance_m).all() and not p.exact_stop.any()  # plain G64
    r = np.hypot(*(p.starts[:, :2] - p.centre[:, :2]).T)[p.kind == 2]
    # the R words (1.997999, 1.996, ... 0.002 inch) give the centres' distances, in metres
    assert r[0] == pytest.approx(1.997999 * 0.0254) and r[-1] == pytest.approx(0.002 * 0.0254)


def test_tort_all_planes_helical():
    p = read_program(_need("tort.ngc"))
    arcs = (p.kind == 2) | (p.kind == 3)
    assert set(p.plane[arcs].tolist()) == {17, 18, 19}
    assert int(arcs.sum()) == 138
    assert (p.kind == MoveKind.DWELL).sum() == 1  # its M0


def test_3dtest_full_circles():
    p = read_program(_need("3dtest.ngc"))
    arcs = np.flatnonzero(p.kind == MoveKind.ARC_CW)
    assert len(arcs) == 3 and set(p.plane[arcs].tolist()) == {17, 18, 19}
    np.testing.assert_array_equal(p.end[arcs], p.starts[arcs])  # no end point: full circles
    np.testing.assert_allclose(arc_sweep_rad(p)[arcs], 2 * np.pi)
