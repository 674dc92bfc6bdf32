"""The README's promise, walked (issue 18): every option of every command and every key of the
machine file, given NaN, +-inf, 0, a negative and a huge value, ends with a documented exit code
(0, 1 or 2), one error line for 2, never a traceback, a warning or an "internal error".

The options are found by introspecting the click commands, so that a new option is walked too;
the machine keys come from the schema (``machine._SCHEMA``). Everything runs in this process
(CliRunner) on a one-move program, with ``-j 1`` for batch.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import click
import pytest
from click.testing import CliRunner
from hypothesis import given, settings as hyp_settings, strategies as st

from orthoglide_cam.cli import cli
from orthoglide_cam.cli.options import BoundedFloat
from orthoglide_cam.machine import _SCHEMA, RATE_HZ, Bound, default_machine, load_machine, machine_to_dict
from orthoglide_cam.errors import MachineError
from orthoglide_cam.run import Settings
from orthoglide_cam.run.settings import SettingsError

VALUES = ("nan", "inf", "-inf", "0", "-1", "1e300")
PROGRAM = "G21 G90\nG1 X1 F600\nM30\n"
#: Options whose value is a name, not a number (a folder, a file, a Dask address): nothing to
#: bound (a --name is a program's name); the machine file is walked key by key below, the Dask
#: address by its own tests.
NAMES = {"outdir", "machine_file", "dask_address", "name"}


def invoke(args, cwd: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning reaching the user is a failure too
        return CliRunner().invoke(cli, args, catch_exceptions=True)


def assert_documented(r, args) -> None:
    """Exit 0, 1 or 2; for 2 one error line; never a traceback nor an internal error."""
    where = f"{args}: exit {r.exit_code}\n{r.output}"
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        raise AssertionError(f"{where}\nuncaught {type(r.exception).__name__}: {r.exception}")
    assert r.exit_code in (0, 1, 2), where
    text = r.output
    assert "Traceback" not in text and "internal error" not in text and "Warning" not in text, where
    if r.exit_code == 2:
        errors = [ln for ln in text.splitlines() if ln.startswith(("Error:", "orthoglide-cam:"))]
        assert len(errors) == 1, where


def _base(name: str, prog: Path, out: Path) -> dict:
    """The arguments of each command around the one walked: small and fast."""
    quiet = {"quiet": []}
    return {
        "check": dict(quiet),
        "convert": {"outdir": ["-o", str(out)], "plots": ["--plots", "none"], **quiet},
        "batch": {"outdir": ["-o", str(out)], "plots": ["--plots", "none"], "jobs": ["-j", "1"], **quiet},
        "demo": {"outdir": ["-o", str(out)], "plots": ["--plots", "none"], **quiet},
    }.get(name, {})


def _arguments(name: str, prog: Path) -> list[str]:
    return {"check": [str(prog)], "convert": [str(prog)], "batch": [str(prog)], "plot": [str(prog) + ".csv"],
            "ik": ["0", "0", "-72", "0", "0"], "fk": ["0", "0", "776.4571", "776.4571", "776.4571"]}.get(name, [])


def _walked_options():
    """(command, option) for every option that takes a value, of every command."""
    for name, cmd in sorted(cli.commands.items()):
        for p in cmd.params:
            if isinstance(p, click.Option) and not p.is_flag and p.name not in NAMES and p.name != "help":
                yield name, p.name


def test_every_value_option_is_walked_or_is_a_name():
    """A new option is either walked or named in NAMES with a reason."""
    walked = set(_walked_options())
    assert {("check", "rate_hz"), ("check", "origin"), ("convert", "tolerance_mm"), ("batch", "jobs")} <= walked
    for name, cmd in cli.commands.items():
        for p in cmd.params:
            if isinstance(p, click.Option) and p.name in NAMES:
                assert isinstance(p.type, (click.Path, click.types.StringParamType)), (name, p.name)


def test_numeric_options_use_the_cores_bounds():
    rate = next(p for p in cli.commands["check"].params if p.name == "rate_hz")
    assert isinstance(rate.type, BoundedFloat) and rate.type.bound == RATE_HZ


@pytest.mark.parametrize("command, option", list(_walked_options()))
def test_option_values(tmp_path, monkeypatch, command, option):
    monkeypatch.chdir(tmp_path)
    prog = tmp_path / "p.ngc"
    prog.write_text(PROGRAM)
    cmd = cli.commands[command]
    param = next(p for p in cmd.params if p.name == option)
    flag = max(param.opts, key=len)
    for v in VALUES:
        value = ",".join([v, "0", "0"]) if option == "origin" else v
        base = _base(command, prog, tmp_path / "out")
        base.pop(option, None)
        quiet = ["-q"] if "quiet" in base else []
        base.pop("quiet", None)
        args = [command, *_arguments(command, prog), *sum(base.values(), []), *quiet, f"{flag}={value}"]
        r = invoke(args, tmp_path)
        assert_documented(r, args)
        if r.exit_code == 2:  # the message names the option
            assert f"'{flag}'" in r.output, (args, r.output)


@pytest.mark.parametrize("command", ["ik", "fk"])
def test_argument_values(tmp_path, command):
    good = _arguments(command, tmp_path / "p.ngc")
    for i in range(5):
        for v in VALUES:
            args = [command, *good[:i], v, *good[i + 1:]]
            r = invoke(args, tmp_path)
            assert_documented(r, args)
            if v in ("nan", "inf", "-inf", "1e300"):
                assert r.exit_code == 2, (args, r.output)


# --- the machine file, key by key -------------------------------------------------------------


def _machine_cases():
    """(label, TOML text) of every key with every value (each element of a list in turn)."""
    defaults = {}
    d = machine_to_dict(default_machine())
    for section, key, _f, kind, _scale, _bound in _SCHEMA:
        if kind == "str":
            continue
        default = d[section][key]
        defaults[(section, key)] = default
        for v in VALUES:
            if isinstance(default, list):
                for i in range(len(default)):
                    items = [repr(x) for x in default]
                    items[i] = v
                    yield f"{section}.{key}[{i}]={v}", f"[{section}]\n{key} = [{', '.join(items)}]\n"
            else:
                yield f"{section}.{key}={v}", f"[{section}]\n{key} = {v}\n"
    for v in VALUES:
        yield f"tools.1={v}", f"[tools]\n1 = {v}\n"


MACHINE_CASES = dict(_machine_cases())


def test_every_key_of_the_schema_is_walked():
    keys = {label.split("=")[0].split("[")[0] for label in MACHINE_CASES}
    assert len(keys) == len(_SCHEMA) - 1 + 1  # every number key (not the name), and a tool


def test_machine_key_values(tmp_path):
    prog = tmp_path / "p.ngc"
    prog.write_text(PROGRAM)
    loaded = 0
    for label, text in MACHINE_CASES.items():
        f = tmp_path / "m.toml"
        f.write_text(text)
        args = ["machine", "--machine", str(f)]
        r = invoke(args, tmp_path)
        assert_documented(r, (label, args))
        if r.exit_code == 2:
            assert f"{f}: " in r.output, (label, r.output)
        else:  # a value the machine takes: the whole chain takes it too
            loaded += 1
            args = ["check", str(prog), "-q", "--machine", str(f)]
            assert_documented(invoke(args, tmp_path), (label, args))
    assert loaded > 0  # (0 and -1 are valid for some keys: positions, angles, the margin)


@pytest.mark.parametrize("text, phrase", [
    ("[controller]\nrate_hz = 0.5\n", "[controller] rate_hz: must be in [1, 100000], got 0.5"),
    ("[controller]\nrate_hz = 1e12\n", "[controller] rate_hz: must be in [1, 100000]"),
    ("[geometry]\nleg_length_mm = 1e300\n", "[geometry] leg_length_mm: must be in (0, 10000]"),
    ("[geometry]\ntool_length_mm = 1e300\n", "[geometry] tool_length_mm: must be in (0, 10000]"),
    ("[home]\npose = [1e308, 0, 0, 0, 0]\n", "[home] pose: element 1 must be a finite number in [-10000, 10000]"),
    ("[joints]\nrho_range_mm = [nan, 900]\n", "[joints] rho_range_mm: element 1 must be a finite number"),
    ("[tools]\n" + "1" * 5000 + " = 80\n", "tool numbers must be whole numbers in [0, 999999999]"),
])
def test_the_cases_of_the_issue_are_one_line_errors_naming_the_key(tmp_path, text, phrase):
    f = tmp_path / "m.toml"
    f.write_text(text)
    with pytest.raises(MachineError) as e:
        load_machine(f)
    assert "\n" not in str(e.value) and phrase in str(e.value) and str(e.value).startswith(f"{f}: ")


@pytest.mark.parametrize("field, value", [("rate_hz", 0.5), ("rate_hz", 1e12), ("rate_hz", math.nan),
                                          ("rate_hz", math.inf), ("speed_scale", 0.0), ("speed_scale", 1.5),
                                          ("speed_scale", math.nan), ("tolerance_m", math.nan),
                                          ("tolerance_m", 0.0), ("tolerance_m", 1.0), ("rate_hz", True)])
def test_settings_refuse_values_out_of_their_bounds(field, value):
    with pytest.raises(SettingsError, match=rf"^{field}: "):
        Settings(**{field: value})


def test_settings_and_options_share_the_bounds():
    assert Settings(rate_hz=RATE_HZ.lo).rate_hz == 1.0 and Settings(rate_hz=RATE_HZ.hi).rate_hz == 1e5
    assert Bound(0.0, 1.0, lo_open=True).text == "(0, 1]"


# --- fuzz: any number for any option, any setting ---------------------------------------------

_NUMBER_TEXT = st.one_of(st.floats().map(repr), st.integers(-10**400, 10**400).map(str),
                         st.sampled_from(["nan", "-nan", "+inf", "1e309", "0x10", "1_000", " 5", "", "e", "--1"]))
_OPTIONS = [(p.opts[-1], p) for p in cli.commands["check"].params if isinstance(p.type, BoundedFloat)]


# 60 examples each in the fast tier, 200 in the slow tier's twins (``..._long``, other examples:
# hypothesis derives them from the test's name).
_OPTION_VALUES = dict(option=st.sampled_from(_OPTIONS), text=_NUMBER_TEXT)
_SETTING_VALUES = dict(field=st.sampled_from(["rate_hz", "speed_scale", "tolerance_m"]),
                       value=st.one_of(st.floats(), st.integers(-10**30, 10**30), st.booleans(), st.none()))


@hyp_settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(**_OPTION_VALUES)
def test_fuzz_option_values_are_within_their_bound_or_refused(option, text):
    option_value_within_its_bound_or_refused(option, text)


@pytest.mark.slow
@hyp_settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(**_OPTION_VALUES)
def test_fuzz_option_values_are_within_their_bound_or_refused_long(option, text):
    option_value_within_its_bound_or_refused(option, text)


def option_value_within_its_bound_or_refused(option, text):
    flag, param = option
    try:
        v = param.type.convert(text, param, None)
    except click.BadParameter as e:
        assert "\n" not in e.format_message()
        return
    assert param.type.bound.contains(v)


@hyp_settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(**_SETTING_VALUES)
def test_fuzz_settings_are_within_their_bound_or_refused(field, value):
    setting_within_its_bound_or_refused(field, value)


@pytest.mark.slow
@hyp_settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(**_SETTING_VALUES)
def test_fuzz_settings_are_within_their_bound_or_refused_long(field, value):
    setting_within_its_bound_or_refused(field, value)


def setting_within_its_bound_or_refused(field, value):
    try:
        s = Settings(**{field: value})
    except SettingsError as e:
        assert str(e).startswith(f"{field}: ") and "\n" not in str(e)
        return
    v = getattr(s, field)
    assert v is None and field == "rate_hz" or math.isfinite(v)
