"""--posted-for and --tcp/--no-tcp on convert, check and batch: what reaches the reader's Dialect
(posted_for, posted_tcp, the machine file's [posted_for] geometry), the usage errors, and
api.dialect_of. The re-posting itself is the reader's (tests/gcode/); here the reader is watched
(``api.read_program`` and ``api.ProgramStream`` wrapped) to see the dialect each command gives it."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

import orthoglide_cam as oc
from orthoglide_cam import api
from orthoglide_cam.cli import cli
from orthoglide_cam.machine import load_machine

PLAIN = "G21 G90\nG1 X1 Y0 Z0 F600\nM30\n"
KINDS = ("xyzac", "xyzbc", "xyzab", "bc-head", "ab-head")
# z_offset_mm = 20 and pivot_length_mm = 150.5: 0.02 m and 0.1505 m inside (the file is in mm)
MACHINE = "[posted_for.xyzac]\nz_offset_mm = 20.0\n\n[posted_for.bc-head]\npivot_length_mm = 150.5\n"
GEOMETRY_M = {"xyzac.z_offset_m": 0.02, "bc-head.pivot_length_m": 0.1505}


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def usage_errors(r) -> list[str]:
    return [ln for ln in r.stderr.splitlines() if ln.startswith(("Error:", "orthoglide-cam:"))]


@pytest.fixture
def seen(monkeypatch):
    """The dialects api.read gives the G-code reader, in order: to read_program (a program read
    whole) or to the ProgramStream of a file read as it is planned."""
    dialects = []
    real = api.read_program

    def watch(*args, **kw):
        dialects.append(kw["dialect"])
        return real(*args, **kw)

    class Watched(api.ProgramStream):
        def __init__(self, *args, **kw):
            dialects.append(kw["dialect"])
            super().__init__(*args, **kw)

    monkeypatch.setattr(api, "read_program", watch)
    monkeypatch.setattr(api, "ProgramStream", Watched)
    return dialects


@pytest.fixture
def files(tmp_path):
    (tmp_path / "p.ngc").write_text(PLAIN)
    (tmp_path / "m.toml").write_text(MACHINE)
    return tmp_path


def _commands(files):
    out = files / "out"
    return (["check", files / "p.ngc", "-q"], ["convert", files / "p.ngc", "-o", out, "--plots", "none", "-q"],
            ["batch", files / "p.ngc", "-o", out, "-j", "1", "-q"])


def test_without_the_option_the_program_is_for_this_machine(files, seen):
    for cmd in _commands(files):
        assert invoke(*cmd).exit_code == 0
    assert len(seen) == 3
    assert all(d.posted_for is None and d.posted_tcp and dict(d.posted_geometry_m) == {} for d in seen)


@pytest.mark.parametrize("kind", KINDS)
def test_every_command_gives_the_kind_to_the_reader(files, seen, kind):
    for cmd in _commands(files):
        r = invoke(*cmd, "--posted-for", kind, "--machine", files / "m.toml")
        assert r.exit_code == 0, (cmd, r.output)
    assert [d.posted_for for d in seen] == [kind] * 3
    assert all(d.posted_tcp for d in seen)  # --tcp is the default
    assert all(dict(d.posted_geometry_m) == pytest.approx(GEOMETRY_M) for d in seen)


def test_no_tcp_reaches_the_reader(files, seen):
    for cmd in _commands(files):
        assert invoke(*cmd, "--posted-for", "xyzbc", "--no-tcp").exit_code == 0
    assert [(d.posted_for, d.posted_tcp) for d in seen] == [("xyzbc", False)] * 3
    seen.clear()
    assert invoke(*_commands(files)[0], "--posted-for", "xyzbc", "--tcp").exit_code == 0
    assert seen[0].posted_tcp is True


def test_the_kind_is_case_blind(files, seen):
    assert invoke("check", files / "p.ngc", "-q", "--posted-for", "BC-Head").exit_code == 0
    assert seen[0].posted_for == "bc-head"


def test_no_tcp_without_posted_for_is_a_usage_error(files, seen):
    for cmd in _commands(files):
        r = invoke(*cmd, "--no-tcp")
        assert r.exit_code == 2, (cmd, r.output)
        errors = usage_errors(r)
        assert len(errors) == 1 and "'--no-tcp'" in errors[0] and "--posted-for" in errors[0], r.stderr
    assert seen == [] and not (files / "out").exists()  # refused before reading or writing anything


@pytest.mark.parametrize("value", ["xyz", "ac", "nan", "0", "", "xyzac,xyzbc"])
def test_an_unknown_kind_is_a_usage_error(files, value):
    for cmd in _commands(files):
        r = invoke(*cmd, f"--posted-for={value}")
        assert r.exit_code == 2, (cmd, value, r.output)
        errors = usage_errors(r)
        assert len(errors) == 1 and "'--posted-for'" in errors[0], r.stderr
        assert "xyzac" in errors[0]  # the choices are named
    assert not (files / "out").exists()


def test_the_cli_usage_error_is_one_line(files, capsys):
    # through the entry point (not CliRunner's click default): one line naming the option
    from orthoglide_cam.cli.app import main

    for args in (["--posted-for", "xyz"], ["--no-tcp"]):
        with pytest.raises(SystemExit) as e:
            main(["check", str(files / "p.ngc"), *args])
        err = capsys.readouterr().err
        assert e.value.code == 2 and len(err.strip().splitlines()) == 1, err
        assert err.startswith("orthoglide-cam: check: Invalid value for ") and f"'{args[0]}'" in err


def test_the_rotary_refusal_names_the_option(files):
    # C is no axis of the Orthoglide: read as a rotary table's angle, the message says how to re-post;
    # "G1 X0 Y0 Z0 C30": C30 at column 13
    (files / "t.nc").write_text("G21 G90\nG1 X0 Y0 Z0 C30 F600\nM30\n")
    r = invoke("check", files / "t.nc")
    assert r.exit_code == 2
    assert f"{files / 't.nc'}:2:13:" in r.stderr and "--posted-for" in r.stderr


def test_dialect_of():
    m = load_machine(None)
    d = oc.api.dialect_of(m)
    assert d.posted_for is None and d.posted_tcp is True and "--posted-for" in d.rotary_hint
    d = oc.api.dialect_of(m, posted_for="xyzab", tcp=False)
    assert (d.posted_for, d.posted_tcp, dict(d.posted_geometry_m)) == ("xyzab", False, m.posted_for_geometry_m)
    with pytest.raises(ValueError, match="posted_for must be one of"):
        oc.api.dialect_of(m, posted_for="xyzabc")
    with pytest.raises(ValueError, match="tcp=False"):
        oc.api.dialect_of(m, tcp=False)
    assert oc.api.POSTED_FOR == KINDS


def test_the_api_functions_take_them(files, seen):
    oc.check(files / "p.ngc", posted_for="ab-head", tcp=False)
    oc.convert(files / "p.ngc", posted_for="xyzac")
    oc.convert_files(files / "p.ngc", files / "o2", plots="none", posted_for="xyzbc")
    oc.read(files / "p.ngc", posted_for="bc-head")
    assert [(d.posted_for, d.posted_tcp) for d in seen] == [("ab-head", False), ("xyzac", True), ("xyzbc", True),
                                                          ("bc-head", True)]


def test_batch_json_of_a_run_with_the_options(files):
    out = files / "out"
    r = invoke("batch", files / "p.ngc", "-o", out, "-j", "1", "-q", "--posted-for", "xyzac", "--no-tcp")
    assert r.exit_code == 0, r.output
    row = json.loads((out / "batch_summary.json").read_text())["programs"][0]
    assert row["status"] == "ok" and (row["blocks"], row["lines"]) == (3, 3)


def test_a_table_program_reads_when_posted_for_its_machine(files):
    # An A/C table: C turns the part about the tool's own (vertical) axis, so A0 C30 leaves the
    # tool vertical (alpha = beta = 0); A10 tilts the part +10 deg about X, i.e. the tool -10 deg
    # about X relative to the part: alpha -10 deg. With TCP, X Y Z are the tip in the part frame:
    # X10 is the tip at x = 10 mm. Read as this machine's own, C30 is refused at its column (17).
    (files / "t.nc").write_text("G21 G90\nG1 X10 Y0 Z0 A0 C30 F600\nG1 A10 C0\nM30\n")
    r = invoke("check", files / "t.nc")
    assert r.exit_code == 2 and ":2:17: 'C30'" in r.stderr and "--posted-for" in r.stderr
    r = invoke("check", files / "t.nc", "--posted-for", "xyzac", "--json")
    assert r.exit_code == 0, r.output
    st = json.loads(r.stdout)["program"]
    assert st["tip_max_m"][0] == pytest.approx(0.010, abs=1e-12)
    assert [math.degrees(v) for v in st["orientation_min_rad"]] == pytest.approx([-10.0, 0.0], abs=1e-9)
    assert st["orientation_max_rad"] == pytest.approx([0.0, 0.0], abs=1e-12)
