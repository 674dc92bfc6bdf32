"""What `orthoglide-cam check --origin auto` makes of each real program of ../shared/corpus (written
by CAM systems and people elsewhere; read in place, never copied): it converts (feasible), is
judged infeasible naming its line, or is refused naming its line and why. Issue 12's measure:
every program LinuxCNC would run converts or is judged infeasible; those it refuses, it refuses
for a reason LinuxCNC would share (or, for a rotary-table program, with the machine it was
posted for)."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

import orthoglide_cam as oc
from orthoglide_cam.errors import InfeasibleError, InputError
from orthoglide_cam.run.pipeline import min_duration_s

CORPUS = Path(__file__).resolve().parents[3] / "shared" / "corpus"
FILES = sorted(f.name for f in CORPUS.iterdir() if f.suffix in (".ngc", ".nc", ".gcode")) if CORPUS.is_dir() else []
pytestmark = pytest.mark.skipif(not FILES, reason=f"corpus folder {CORPUS} absent")
#: the longest to plan (big programs: their outcome is checked in the slow tier)
SLOW = {"mastercam_norn93_outside_profile.gcode", "fusion_haas_stcline_Rebels5.nc", "cds.ngc", "lcnc_tp_LHchips4.ngc",
        "3D_Chips.ngc"}

#: each file's outcome with the built-in machine: "feasible", ("infeasible", line) or
#: ("refused", line, words of the message)
EXPECTED = {
    "3D_Chips.ngc": "feasible",  # named parameters and expressions on every line
    "3dtest.ngc": "feasible",
    "arcspiral.ngc": "feasible",
    "cds.ngc": "feasible",
    "daisy.ngc": "feasible",  # O-word subroutine and loop, G93
    "freecad_grbl_SergeyPopov_External_gear_pin.nc": "feasible",  # K0 on G17 arcs
    "fusion_haas_stcline_Rebels5.nc": "feasible",  # O-number, G53, four-decimal inch arcs
    "lcnc_tp_LHchips4.ngc": "feasible",
    "mastercam_norn93_outside_profile.gcode": "feasible",  # O0000(NAME), G0 G80
    "tort.ngc": "feasible",
    # posted for rotary-table machines (LinuxCNC's TCP switch M428 in their first lines)
    "boat-xyzac.ngc": ("refused", 2, "M428 is LinuxCNC's TCP switch"),
    "lcnc_impeller-7bl-xyzac.ngc": ("refused", 4, "M428 is LinuxCNC's TCP switch"),
    # G42 D8 needs tool 8's radius from a machine file (see the test below)
    "cncjs_helical-thread-milling.gcode": ("refused", 5, "tool 8 (D8) has no radius"),
    # Centroid's M25 moves Z home; --ignore-m 25 where it moves nothing (below)
    "freecad_test_centroid_metric_ref.ngc": ("refused", 36, "M25 moves Z to its home"),
    # a G01 before any F: LinuxCNC refuses it too
    "freecad_test_linuxcnc_00.ngc": ("refused", 17, "G01 move with no feed rate"),
    # G05.1 splines (the language before them reads)
    "systems.ngc": ("refused", 15, "G05.1 quadratic splines are not supported"),
}


def outcome(path: Path, **kw):
    """("feasible", summary, program) | ("infeasible", line, summary) | ("refused", line, message)."""
    try:
        prog = oc.read(path, origin_m="auto", **kw.pop("read", {}))
        r = oc.check(prog, **kw)
    except InfeasibleError as e:
        return ("infeasible", e.line, str(e))
    except InputError as e:
        assert str(e).startswith(f"{path}:{e.line}:{e.column}: "), str(e)
        return ("refused", e.line, e.message)
    s = r.summary
    if s.feasible:
        return ("feasible", s, prog)
    return ("infeasible", s.violations[0].line, s)


def test_every_corpus_file_has_its_outcome_recorded():
    assert set(FILES) == set(EXPECTED)


@pytest.mark.parametrize("name", [pytest.param(f, marks=pytest.mark.slow) if f in SLOW else f for f in FILES])
def test_corpus_outcome(name):
    got = outcome(CORPUS / name)
    want = EXPECTED[name]
    if want == "feasible":
        assert got[0] == "feasible", got
        s, prog = got[1], got[2]
        # placed: the origin it chose is recorded and said; the plan is no faster than physics allows
        assert any(w.startswith("--origin auto: program zero at") for w in s.warnings)
        assert s.cycle_time_s >= min_duration_s(prog, oc.default_machine()) > 0
    else:
        kind, line, words = want
        assert got[0] == kind and got[1] == line and words in got[2], got


@pytest.mark.slow  # (each feasible program planned again, by the paper's planner: 10 s in all)
@pytest.mark.parametrize("name", [f for f in FILES if EXPECTED.get(f) == "feasible"])
def test_the_paper_planner_plans_every_feasible_corpus_program(name):
    # its time scaling must end within its rounds (paper.GAMMA_ROUNDS: LHchips4 once took 9)
    got = outcome(CORPUS / name, settings=oc.Settings(planner="paper"))
    assert got[0] == "feasible", got


#: the rotary-table programs read with --posted-for xyzac (M428: TCP on): judged infeasible before
#: any planning, their first tool axis beyond the wrist's reach warned of with its line and tilt
#: (the impeller's first move, A-71.841: acos(cos 71.841) = 71.8 deg; the boat's finishing, A-46.614
#: C17.681: 46.6 deg, alpha 45.2 deg)
POSTED = {"lcnc_impeller-7bl-xyzac.ngc": (8, "tilts 71.8 deg"), "boat-xyzac.ngc": (691, "tilts 46.6 deg")}
#: the impeller's 4,500 lines take seconds to read: checked in the slow tier (the boat, a quarter of
#: its size, in the fast one)
POSTED_NAMES = [pytest.param(n, marks=pytest.mark.slow) if n.startswith("lcnc_impeller") else n for n in sorted(POSTED)]


@functools.cache
def _posted_outcome(name):
    """Read and checked once for the two tests below (the impeller's 4,500 lines take seconds)."""
    return outcome(CORPUS / name, read={"posted_for": "xyzac"})


def _posted(name):
    if name not in FILES:
        pytest.skip(f"{name} not in the corpus")
    return _posted_outcome(name)


@pytest.mark.xdist_group("corpus_posted")  # one worker reads each program once (_posted_outcome)
@pytest.mark.parametrize("name", POSTED_NAMES)
def test_posted_for_xyzac_is_judged_infeasible_naming_the_line_and_the_tilt(name):
    line, tilt = POSTED[name]
    got = _posted(name)
    assert got[0] == "infeasible", got
    s = got[2]
    assert s.samples == 0 and s.cycle_time_s is None and all(v.time_s is None for v in s.violations)
    warned = [w for w in s.warnings if "beyond the wrist's reach" in w]
    assert len(warned) == 1 and warned[0].startswith(f"line {line}: the tool axis (") and tilt in warned[0]
    assert "programmed poses out of the machine's range: nothing was planned" in s.warnings


@pytest.mark.xdist_group("corpus_posted")  # one worker reads each program once (_posted_outcome)
@pytest.mark.parametrize("name", POSTED_NAMES)
def test_posted_for_xyzac_first_violation_is_the_first_line_beyond(name):
    # more than MAX_VIOLATIONS (200) (line, quantity) records: the earliest are the ones kept
    got = _posted(name)
    assert got[0] == "infeasible" and got[1] == POSTED[name][0], got[:2]


def test_centroid_converts_with_m25_ignored():
    # its M25 (Z home on Centroid controls) moves nothing here once ignored; its M99 ends it
    got = outcome(CORPUS / "freecad_test_centroid_metric_ref.ngc", read={"ignore_m": [25]})
    assert got[0] == "feasible", got


def test_thread_milling_is_judged_with_its_tool_radius(tmp_path):
    # G42 D8 with a 1 mm tool: compensated helical thread milling (cutter_comp), judged feasible
    m = tmp_path / "m.toml"
    m.write_text("[tools]\nT8 = {length_mm = 72, radius_mm = 1.0}\n")
    machine = oc.load_machine(m)
    got = outcome(CORPUS / "cncjs_helical-thread-milling.gcode", machine=machine, read={"machine": machine})
    assert got[0] in ("feasible", "infeasible"), got
