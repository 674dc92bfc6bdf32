"""The command line, in-process with click's CliRunner, and once end to end as a subprocess."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from orthoglide_cam.cli import cli
from orthoglide_cam import check, sample
from orthoglide_cam.cli import render
from orthoglide_cam.machine import default_machine, load_machine
from orthoglide_cam.run import Violation
from orthoglide_cam.io import read_table
from programs import PAPER_LINEAR, zigzag
from test_docs_commands import STUB_PDF, unrasterized

SAMPLES = Path(str(resources.files("orthoglide_cam").joinpath("samples")))


def invoke(*args, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], input=input, catch_exceptions=False)


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_ik_gives_the_example_of_the_issue():
    r = invoke("ik", 140, 130, 60, 20, 0)
    assert r.exit_code == 0
    assert "rho     = (898.6075, 858.3614, 884.0849) mm" in r.output
    assert "theta   = (20.0000, 0.0000) deg" in r.output
    assert "within the workspace" in r.output


def test_ik_json_and_out_of_range():
    r = invoke("ik", 140, 130, 60, 60, 0, "--json")
    assert r.exit_code == 1
    d = json.loads(r.output)
    assert not d["within_limits"] and any("alpha" in p for p in d["problems"])
    assert d["rho_mm"][0] == pytest.approx(907.5244, abs=1e-4)


def test_ik_out_of_reach():
    r = invoke("ik", 900, 900, 0, 0, 0)
    assert r.exit_code == 1 and "out of reach" in r.output


def test_fk_inverts_ik():
    r = invoke("fk", 20, 0, 898.6075, 858.3614, 884.0849, "--json")
    assert r.exit_code == 0
    d = json.loads(r.output)
    np.testing.assert_allclose(d["tip_mm"], [140, 130, 60], atol=1e-3)
    assert d["alpha_deg"] == pytest.approx(20) and d["beta_deg"] == pytest.approx(0, abs=1e-9)


def test_fk_no_assembly():
    r = invoke("fk", 0, 0, 100, 100, 100)
    assert r.exit_code == 1 and "OUT OF LIMITS" in r.output


def test_machine_prints_toml_that_reads_back(tmp_path):
    r = invoke("machine")
    assert r.exit_code == 0
    f = write(tmp_path, "m.toml", r.output)
    assert load_machine(f) == default_machine()


def test_bad_machine_file_is_one_line_exit_2(tmp_path):
    f = write(tmp_path, "m.toml", "[geometry]\nleg_length_mm = -1\n")
    r = invoke("ik", 0, 0, -72, 0, 0, "--machine", f)
    assert r.exit_code == 2
    assert r.output.strip().count("\n") == 0 and "leg_length_mm" in r.output and "m.toml" in r.output


@pytest.mark.xdist_group("converted_with_figures")
def test_convert_writes_table_summary_and_plots(converted_with_figures):
    r, out = converted_with_figures
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["lin.csv", "lin.joints.png", "lin.limits.png", "lin.path.png", "lin.summary.json", "lin.tip.png"]
    cols = read_table(out / "lin.csv")
    s = json.loads((out / "lin.summary.json").read_text())
    assert len(cols) == s["samples"] and s["feasible"] and s["planner"] == "optimal"
    for key in ("cycle_time_s", "samples", "rate_hz", "planner", "path_length_m", "blends", "slowed_corners",
                "peak_ratio", "violations", "warnings", "machine", "feed_adherence"):
        assert key in s


@pytest.mark.parametrize("fmt", ["npz", "mat"])
def test_convert_other_formats_carry_the_same_table(tmp_path, fmt):
    prog = write(tmp_path, "z.ngc", zigzag(15))
    r1 = invoke("convert", prog, "-o", tmp_path / "a", "--plots", "none")
    r2 = invoke("convert", prog, "-o", tmp_path / "b", "--plots", "none", "--format", fmt)
    assert r1.exit_code == r2.exit_code == 0
    a, b = read_table(tmp_path / "a" / "z.csv"), read_table(tmp_path / "b" / f"z.{fmt}")
    np.testing.assert_array_equal(a.data, b.data)


def test_convert_is_deterministic(tmp_path):
    prog = write(tmp_path, "z.ngc", zigzag(20))
    for d in ("a", "b"):
        assert invoke("convert", prog, "-o", tmp_path / d, "--plots", "none").exit_code == 0
    assert (tmp_path / "a" / "z.csv").read_bytes() == (tmp_path / "b" / "z.csv").read_bytes()


def test_unreadable_program_exit_2_one_line_no_output(tmp_path):
    prog = write(tmp_path, "bad.ngc", "G21\nG01 X1 Y2 F100\nG01 X1.2.3\n")
    out = tmp_path / "out"
    r = invoke("convert", prog, "-o", out)
    assert r.exit_code == 2
    assert r.output.strip().endswith("bad.ngc:3:5: malformed number 'X1.2.3'")
    assert not out.exists() or list(out.iterdir()) == []


def test_infeasible_program_exit_1_names_the_line_and_writes_no_table(tmp_path):
    """A programmed pose out of range: reported from the poses, nothing planned or drawn."""
    prog = write(tmp_path, "far.ngc", "G21 G90 G61\nG01 X0 Y0 Z-100 F3000\nG01 X300\nG01 X0\nM30\n")
    out = tmp_path / "out"
    r = invoke("convert", prog, "-o", out, "--plots", "pdf")
    assert r.exit_code == 1
    assert "far.ngc:3: wrist centre x 300 mm beyond its limit" in r.output
    assert sorted(p.name for p in out.iterdir()) == ["far.summary.json"]
    s = json.loads((out / "far.summary.json").read_text())
    assert not s["feasible"] and s["violations"][0]["line"] == 3


def test_check_prints_contents_verdict_and_peaks():
    r = invoke("check", SAMPLES / "pocket.ngc")
    assert r.exit_code == 0
    assert "moves" in r.output and "tip box" in r.output and "mm/min" in r.output
    assert "FEASIBLE" in r.output and "peak share of limit" in r.output


def test_check_json():
    r = invoke("check", SAMPLES / "paper_circle.ngc", "--json", "--planner", "paper")
    d = json.loads(r.output)
    assert r.exit_code == 0 and d["summary"]["planner"] == "paper" and d["program"]["moves"]["total"] > 0


def test_options_are_validated():
    assert invoke("convert", SAMPLES / "paper_linear.ngc", "--speed-scale", "0").exit_code == 2
    assert invoke("convert", SAMPLES / "paper_linear.ngc", "--origin", "1,2").exit_code == 2
    assert invoke("convert", SAMPLES / "paper_linear.ngc", "--planner", "fast").exit_code == 2


def test_origin_places_program_zero(tmp_path):
    prog = write(tmp_path, "o.ngc", "G21 G90 G61\nG01 X0 Y0 Z0 F3000\nG01 X10\nM30\n")
    r = invoke("convert", prog, "-o", tmp_path / "out", "--origin", "0,0,-100", "--plots", "none", "--no-approach")
    assert r.exit_code == 0, r.output
    cols = read_table(tmp_path / "out" / "o.csv")
    assert cols["z_m"][0] == pytest.approx(-0.1) and cols["x_m"][-1] == pytest.approx(0.01)


def test_plot_redraws_an_existing_table(tmp_path):
    prog = write(tmp_path, "lin.ngc", PAPER_LINEAR)
    assert invoke("convert", prog, "-o", tmp_path, "--plots", "none").exit_code == 0
    r = invoke("plot", tmp_path / "lin.csv", "--plots", "pdf")
    assert r.exit_code == 0 and (tmp_path / "lin.report.pdf").stat().st_size > 10_000


def test_help_has_examples_and_exit_codes():
    for cmd in ("convert", "check", "demo", "ik", "fk", "batch", "plot"):
        r = invoke(cmd, "--help")
        assert r.exit_code == 0 and "Example" in r.output, cmd
    assert "Exit codes" in invoke("--help").output


def test_demo_end_to_end_as_a_subprocess(tmp_path):
    r = subprocess.run([sys.executable, "-m", "orthoglide_cam", "demo", "-o", str(tmp_path), "--plots", "none"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "FEASIBLE" in r.stdout and "Traceback" not in r.stderr
    cols = read_table(tmp_path / "paper_linear.csv")
    assert math.isclose(cols["t_s"][1] - cols["t_s"][0], 1 / 1500)
    # (a missing file in a real process, exit 2 on one line: tests/test_fuzz.py::test_subprocess_missing_file)


def test_negative_coordinates_are_values_not_options():
    r = invoke("ik", -240, -230, -180, 0, 20)
    assert r.exit_code == 0, r.output
    assert "rho     = (517.6772, 507.4813, 597.3053) mm" in r.output
    # every slider at the leg length puts the wrist centre at the origin; the tool (72 mm) tilted
    # by beta = -20 deg puts the tip at 72 (sin 20, 0, -cos 20) mm
    r = invoke("fk", 0, -20, 776.4571, 776.4571, 776.4571, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    np.testing.assert_allclose(d["wrist_centre_mm"], [0, 0, 0], atol=1e-3)
    np.testing.assert_allclose(d["tip_mm"], [72 * math.sin(math.radians(20)), 0, -72 * math.cos(math.radians(20))],
                               atol=1e-3)
    assert d["beta_deg"] == pytest.approx(-20)


def _excursion(tmp_path):
    prog = write(tmp_path, "arc.ngc", "G21 G90 G17 G61\nG01 X100 Y0 Z-150 F3000\nG03 X100 Y0 I-260 J0\nM30\n")
    out = tmp_path / "out"
    r = invoke("convert", prog, "-o", out, "--plots", "pdf")
    assert r.exit_code == 1 and "arc.ngc:3: wrist centre" in r.output
    assert sorted(p.name for p in out.iterdir()) == ["arc.report.pdf", "arc.summary.json"]
    return out / "arc.report.pdf"


def test_excursion_between_valid_poses_is_found_in_the_samples_and_drawn(tmp_path, monkeypatch):
    """Both end points in range, the arc between them bulges out of the wrist-centre cube. The
    report's figures are built from the infeasible table (its violations marked) but not
    rasterized (test_docs_commands.unrasterized; the slow twin draws it; this file's plot test
    draws a report)."""
    with unrasterized(monkeypatch):
        assert _excursion(tmp_path).read_bytes() == STUB_PDF


@pytest.mark.slow  # the report drawn: about 4 s
def test_excursion_between_valid_poses_is_found_in_the_samples_and_drawn_in_the_report(tmp_path):
    assert _excursion(tmp_path).stat().st_size > 10_000


def test_a_violation_on_no_program_line_says_where_it_is(capsys):
    rec = Violation(line=0, quantity="rho1 speed", value=1.3, limit=1.2, unit="m/s", time_s=0.25)
    summary = dataclasses.replace(check(sample("paper_linear.ngc")).summary, violations=(rec,), violating_samples=1)
    render.print_violations(summary, "p.ngc")
    err = capsys.readouterr().err
    assert err.startswith("p.ngc (approach/return): rho1 speed 1.3 m/s beyond its limit 1.2 m/s (start pose or the move to or from "
                          "home, t = 0.2500 s)")


def test_peaks_name_their_lines_and_a_joint_that_does_not_move(capsys):
    s = check(sample("paper_linear.ngc")).summary
    peaks = dict(s.peak_ratio, theta1=dataclasses.replace(s.peak_ratio["theta1"], speed=0.0, acceleration=0.0),
                 rho1=dataclasses.replace(s.peak_ratio["rho1"], speed_line=0, acceleration_line=3))
    render.print_result(dataclasses.replace(s, peak_ratio=peaks))
    out = capsys.readouterr().out.splitlines()
    assert next(x for x in out if "theta1" in x).split() == ["theta1", "does", "not", "move"]
    assert next(x for x in out if "rho1" in x).endswith("(approach/return; line 3)")
    assert any(x.startswith("  planned path ") and "with the blends and the approach" in x for x in out)


def test_check_prints_the_jerk_shares_and_the_sampling_consistency():
    """`check` says the jerk shares (within 100 % with the jerk limited) and how consistent the
    samples are; with --no-jerk-limit the bang-bang law's jumps show in both."""
    prog = str(SAMPLES / "paper_linear.ngc")
    smooth = CliRunner().invoke(cli, ["check", prog])
    assert smooth.exit_code == 0, smooth.output
    assert "  peak share of the jerk limit\n" in smooth.output and "no interval above 2 %" in smooth.output
    free = CliRunner().invoke(cli, ["check", prog, "--no-jerk-limit"])
    assert free.exit_code == 0, free.output
    assert "peak share of the jerk limit (not planned within: --no-jerk-limit)" in free.output
    assert "% of the intervals above 2 % (" in free.output and "tip 2994 %" in free.output
