"""What a run leaves in its output folder (issue 18): nothing stale, never an input overwritten,
no runaway table, names and messages (long stems, standard input, programs without motion)."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from orthoglide_cam import api, check, convert, read_program
from orthoglide_cam.cli import cli
from orthoglide_cam.errors import InputError
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Pipeline, Settings
from orthoglide_cam.run.pipeline import min_duration_s
from programs import PAPER_LINEAR, zigzag

#: Feasible, and read fine; its programmed pose at line 3 is out of range (infeasible, exit 1).
INFEASIBLE = "G21 G90 G61\nG01 X0 Y0 Z-100 F3000\nG01 X300\nG01 X0\nM30\n"  # X300: out of the workspace
UNREADABLE = "G21 G90\nG01 X0 F3000\nG01 X1.2.3\n"


def invoke(*args, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], input=input, catch_exceptions=False)


def names(folder):
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def summary(folder, stem):
    return json.loads((folder / f"{stem}.summary.json").read_text())


def sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def part(tmp_path):
    """part.ngc (the paper's linear trajectory) converted once into out/ as csv, no plots."""
    prog = tmp_path / "part.ngc"
    prog.write_text(PAPER_LINEAR)
    out = tmp_path / "out"
    r = invoke("convert", prog, "-o", out, "--plots", "none")
    assert r.exit_code == 0, r.output
    assert names(out) == ["part.csv", "part.summary.json"]
    return prog, out


# --- 1. stale tables ---------------------------------------------------------------------------


def test_infeasible_rerun_removes_the_previous_table(part):
    prog, out = part
    prog.write_text(INFEASIBLE)
    r = invoke("convert", prog, "-o", out, "--plots", "none")
    assert r.exit_code == 1
    assert names(out) == ["part.summary.json"]  # no old table beside a summary saying infeasible
    s = summary(out, "part")
    assert s["feasible"] is False and s["outputs"] == []


def test_unreadable_rerun_removes_every_output_of_the_stem(part):
    prog, out = part
    (out / "other.csv").write_text("not ours\n")
    prog.write_text(UNREADABLE)
    r = invoke("convert", prog, "-o", out, "--plots", "none")
    assert r.exit_code == 2 and "part.ngc:3:" in r.output
    assert names(out) == ["other.csv"]  # nothing describes a program that was not converted


@pytest.mark.xdist_group("converted_with_figures")
def test_rerun_in_another_format_or_plots_removes_the_others(converted_with_figures, tmp_path):
    """From a run's csv and PNG figures (conftest's, copied: not drawn again), a run in npz with
    the pdf report removes the csv and the four PNGs; one in csv without figures, the npz and
    the report (the slow twin draws the PNGs of its own npz run too)."""
    _, done = converted_with_figures
    out = tmp_path / "out"
    shutil.copytree(done, out)
    prog = tmp_path / "lin.ngc"
    prog.write_text(PAPER_LINEAR)
    assert names(out) == ["lin.csv", "lin.joints.png", "lin.limits.png", "lin.path.png", "lin.summary.json",
                          "lin.tip.png"]
    assert invoke("convert", prog, "-o", out, "--format", "npz", "--plots", "pdf").exit_code == 0
    assert names(out) == ["lin.npz", "lin.report.pdf", "lin.summary.json"]
    # every file a run writes is one of the stem's outputs (the list the removal uses)
    assert set(names(out)) <= set(api.output_names("lin"))
    assert invoke("convert", prog, "-o", out, "--plots", "none").exit_code == 0
    assert names(out) == ["lin.csv", "lin.summary.json"]
    assert [o["file"] for o in summary(out, "lin")["outputs"]] == ["lin.csv"]


@pytest.mark.slow  # the PNG figures and the report drawn: about 8 s
def test_rerun_in_another_format_then_other_plots_removes_the_others(part):
    prog, out = part
    assert invoke("convert", prog, "-o", out, "--format", "npz").exit_code == 0
    assert names(out) == ["part.joints.png", "part.limits.png", "part.npz", "part.path.png", "part.summary.json",
                          "part.tip.png"]
    assert invoke("convert", prog, "-o", out, "--format", "npz", "--plots", "pdf").exit_code == 0
    assert names(out) == ["part.npz", "part.report.pdf", "part.summary.json"]
    # every file a run writes is one of the stem's outputs (the list the removal uses)
    assert set(names(out)) <= set(api.output_names("part"))


@pytest.mark.xdist_group("converted_with_figures")
def test_summary_names_its_files_with_their_sha256_and_is_written_last(converted_with_figures):
    r, out = converted_with_figures  # (conftest: lin.ngc converted with the default csv and PNG figures)
    assert r.exit_code == 0, r.output
    s = summary(out, "lin")
    files = [o["file"] for o in s["outputs"]]
    assert files == ["lin.csv", "lin.tip.png", "lin.joints.png", "lin.limits.png", "lin.path.png"]
    for o in s["outputs"]:
        assert o["sha256"] == sha(out / o["file"])
    last = (out / "lin.summary.json").stat().st_mtime_ns
    assert all((out / f).stat().st_mtime_ns <= last for f in files)
    assert list(s)[-1] == "outputs"


def test_the_api_summary_is_typed_and_the_embedded_one_names_no_file(tmp_path):
    w = api.convert_files(api.sample("paper_linear.ngc"), tmp_path, format="npz", plots="none")
    assert [(o.file, o.sha256) for o in w.summary.outputs] == [("paper_linear.npz", sha(tmp_path / "paper_linear.npz"))]
    from orthoglide_cam.io import read_summary
    assert read_summary(tmp_path / "paper_linear.npz")["outputs"] == []  # (a file cannot hold its own hash)


def test_old_files_stay_until_the_new_ones_are_in_place(part, monkeypatch):
    """Interrupted while drawing: nothing of the earlier run is removed yet, no summary is new, and
    this run's table (which no summary names) is gone."""
    prog, out = part
    before = (out / "part.summary.json").read_bytes()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "write_plots", interrupted)
    with pytest.raises(KeyboardInterrupt):
        api.convert_files(prog, out, format="npz", plots="png")
    assert names(out) == ["part.csv", "part.summary.json"]
    assert (out / "part.summary.json").read_bytes() == before  # it names part.csv


def test_interrupted_while_drawing_in_an_empty_folder_leaves_nothing(tmp_path, monkeypatch):
    """The table is in place when the figures start: a signal then takes it away again (no table
    without the summary that names it)."""
    prog = tmp_path / "part.ngc"
    prog.write_text(PAPER_LINEAR)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "write_plots", interrupted)
    with pytest.raises(KeyboardInterrupt):
        api.convert_files(prog, tmp_path / "out", format="csv", plots="png")
    assert names(tmp_path / "out") == []


# --- 2. never write over an input ---------------------------------------------------------------


def test_a_program_named_like_its_table_is_refused(tmp_path):
    job = tmp_path / "job.csv"
    job.write_text(PAPER_LINEAR)
    r = invoke("convert", job, "-o", tmp_path, "--plots", "none")
    assert r.exit_code == 2
    assert r.output.count("\n") == 1 and "job.csv: the program is also an output of this run" in r.output
    assert job.read_text() == PAPER_LINEAR and names(tmp_path) == ["job.csv"]


def test_a_program_that_a_run_would_remove_as_stale_is_refused(tmp_path):
    job = tmp_path / "job.npz"
    job.write_text(PAPER_LINEAR)
    assert invoke("convert", job, "-o", tmp_path, "--plots", "none").exit_code == 2
    assert job.read_text() == PAPER_LINEAR and names(tmp_path) == ["job.npz"]


@pytest.mark.parametrize("link", ["symlink", "hardlink"])
def test_an_output_linked_to_the_program_is_refused(tmp_path, link):
    prog = tmp_path / "part.ngc"
    prog.write_text(PAPER_LINEAR)
    out = tmp_path / "out"
    out.mkdir()
    (os.symlink if link == "symlink" else os.link)(prog, out / "part.csv")
    r = invoke("convert", prog, "-o", out, "--plots", "none")
    assert r.exit_code == 2 and "the program is also an output" in r.output
    assert prog.read_text() == PAPER_LINEAR and names(out) == ["part.csv"]


def test_the_machine_file_is_never_overwritten(tmp_path):
    prog = tmp_path / "part.ngc"
    prog.write_text(PAPER_LINEAR)
    machine = tmp_path / "part.summary.json"
    machine.write_text("# the built-in machine\n")
    r = invoke("convert", prog, "-o", tmp_path, "--machine", machine, "--plots", "none")
    assert r.exit_code == 2 and "part.summary.json: the machine file is also an output" in r.output
    assert machine.read_text() == "# the built-in machine\n" and names(tmp_path) == ["part.ngc", "part.summary.json"]


def test_standard_input_redirected_from_an_output_is_refused(part):
    prog, out = part
    table = (out / "part.csv").read_bytes()
    with open(out / "part.csv", "rb") as f:
        r = subprocess.run([sys.executable, "-m", "orthoglide_cam", "convert", "-", "--name", "part.ngc", "-o",
                            str(out)], stdin=f, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "standard input is also an output" in r.stderr
    assert (out / "part.csv").read_bytes() == table


# --- 3. runaway outputs ----------------------------------------------------------------------------


@pytest.mark.parametrize("text, message", [
    ("G4 P100000\n", "1: the table would have at least 150,000,000 rows (100,000 s at 1500 Hz); --max-rows is 50,000,000"),
    ("G21 G90\nG01 X1 F0.001\n", "2: the table would have at least "),
])
def test_a_runaway_table_is_refused_at_once(tmp_path, text, message):
    prog = tmp_path / "long.ngc"
    prog.write_text(text)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    r = invoke("convert", prog, "-o", out)
    assert time.perf_counter() - t0 < 20  # (today: 94 GB of csv or 450 s; the bound refuses at once)
    assert r.exit_code == 2 and r.output.count("\n") == 1
    assert r.output.startswith(f"orthoglide-cam: {prog}:{message}") and "--max-rows is 50,000,000" in r.output
    assert names(out) == []


def test_max_rows_stops_the_stream_at_the_bound(part):
    """paper_linear: at least 1,431 rows by the program's lower bound, 1,909 planned."""
    prog, out = part
    r = invoke("convert", prog, "-o", out, "--plots", "none", "--max-rows", 1500)
    assert r.exit_code == 2 and f"{prog}:4: the table would have more than 1,500 rows (1 s at 1500 Hz reached here)" in r.output
    assert names(out) == []  # and the earlier run's table is gone: this one was not converted
    rows = []
    with pytest.raises(InputError, match="more than 1,500 rows"):
        Pipeline(api.read(prog), default_machine(), sink=lambda chunk: rows.append(len(chunk)), max_rows=1500).run()
    assert sum(rows) <= 1500


@pytest.mark.slow  # every sample program, twice each planner (about 14 s)
@pytest.mark.parametrize("planner", ["optimal", "paper"])
def test_the_lower_bound_is_never_above_the_table(planner):
    m = default_machine()
    programs = [api.read(api.sample(s)) for s in api.SAMPLES]
    programs += [read_program(zigzag(40, seed=s, feed_mm_min=f), name="z.ngc", start_pose=m.home_pose)
                 for s, f in ((1, 3000), (2, 20000), (3, 600))]
    for p in programs:
        for settings in (Settings(planner=planner), Settings(planner=planner, speed_scale=0.3, tolerance_m=1e-3)):
            r = check(p, m, settings)
            bound = min_duration_s(p, m, settings)
            assert 0 < bound <= r.summary.cycle_time_s, p.source


def test_max_rows_is_no_setting():
    """Settings is recorded in the summary: a bound on the output does not change it."""
    r = convert(api.sample("paper_linear.ngc"), max_rows=10_000)
    assert r.summary.settings == Settings(rate_hz=1500.0) and "max_rows" not in r.summary.to_dict()["settings"]


# --- 4. names and messages ------------------------------------------------------------------------


def test_a_stem_too_long_for_the_temporary_names_is_refused_before_writing(tmp_path):
    stem = "p" * 235  # part.ngc fits; .STEM.summary.json.XXXXXXXX.tmp (262 bytes) would not
    prog = tmp_path / f"{stem}.ngc"
    prog.write_text(PAPER_LINEAR)
    out = tmp_path / "out"
    r = invoke("convert", prog, "-o", out)
    assert r.exit_code == 2 and r.output.count("\n") == 1
    assert f"the output name stem '{stem}' is too long" in r.output and not re.search(r"\.[0-9a-f]{8}\.tmp", r.output)
    assert not out.exists()


def test_program_from_standard_input(tmp_path):
    out = tmp_path / "out"
    r = invoke("convert", "-", "-o", out, "--plots", "none", input=PAPER_LINEAR)
    assert r.exit_code == 0, r.output
    assert names(out) == ["stdin.csv", "stdin.summary.json"] and summary(out, "stdin")["program"] == "stdin"
    r = invoke("convert", "-", "--name", "part.ngc", "-o", out, "--plots", "none", input=UNREADABLE)
    assert r.exit_code == 2 and r.output.startswith("orthoglide-cam: part.ngc:3:") and r.output.count("\n") == 1
    r = invoke("check", "-", "--name", "cut.ngc", input=PAPER_LINEAR)
    assert r.exit_code == 0 and "cut.ngc" in r.output


def test_dev_stdin_in_a_real_process(tmp_path):
    r = subprocess.run([sys.executable, "-m", "orthoglide_cam", "convert", "/dev/stdin", "--name", "piped", "-o",
                        str(tmp_path), "--plots", "none", "-q"], input=PAPER_LINEAR, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    assert names(tmp_path) == ["piped.csv", "piped.summary.json"]


@pytest.mark.parametrize("args, message", [
    (("--name", "x.ngc"), "only for a program read from standard input"),
    (("-", "--name", "../x"), "expected a file name without '/'"),
])
def test_name_is_for_standard_input_and_a_plain_name(tmp_path, args, message):
    prog = tmp_path / "p.ngc"
    prog.write_text(PAPER_LINEAR)
    args = args if args[0] == "-" else (prog, *args)
    r = invoke("convert", *args, "-o", tmp_path / "out", input=PAPER_LINEAR)
    assert r.exit_code == 2 and message in r.output and not (tmp_path / "out").exists()


@pytest.mark.parametrize("text", ["", "; only a comment\n", "G21 G90 G64\nM30\n"])
def test_a_program_without_motion_is_exit_2(tmp_path, text):
    prog = tmp_path / "empty.ngc"
    prog.write_text(text)
    for args in (("convert", prog, "-o", tmp_path / "out"), ("check", prog)):
        r = invoke(*args)
        assert r.exit_code == 2 and r.output == f"orthoglide-cam: {prog}: no motion in the program\n"
    assert not (tmp_path / "out").exists()
    with pytest.raises(InputError, match="no motion in the program"):
        check(prog)
