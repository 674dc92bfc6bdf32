"""Issue 16's measure on every sample program and every corpus program that converts: the
written table itself, measured independently of the planner and of the summary (differences of
consecutive samples), keeps every jerk limit, and the trapezoid of its accelerations reproduces
the change of its speeds within 2 % of (the acceleration limit x dt) at every interval."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

import orthoglide_cam as oc
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run.checks import RESIDUAL_SHARE

from .test_corpus_outcomes import CORPUS, EXPECTED, FILES
from .test_jerk import independent
from .test_pipeline import converted_sample

SAMPLES = sorted(p.name for p in Path(str(resources.files("orthoglide_cam").joinpath("samples"))).iterdir()
                 if p.suffix in (".ngc", ".apt"))
#: corpus programs converted in the fast tier (the rest, longer, in the slow one: the gear's 2 s too)
QUICK = {"3dtest.ngc", "daisy.ngc"}


def _assert_smooth(table, what):
    m = default_machine()
    for name, (jerk, residual, over) in independent(table, m, m.rate_hz).items():
        assert jerk <= 1.0 + 1e-9, (what, name, jerk)
        assert residual <= RESIDUAL_SHARE and over == 0.0, (what, name, residual)


@pytest.mark.xdist_group("pipeline_samples")  # the G-code samples' tables: test_pipeline's, converted once
@pytest.mark.parametrize("name", SAMPLES)
def test_every_sample_table_keeps_the_jerk_limits_and_is_consistent(name):
    # (converted_sample: convert_text with the default settings, bit for bit oc.convert(oc.sample(name)))
    r = converted_sample(name, "optimal")[0] if name.endswith(".ngc") else oc.convert(oc.sample(name))
    assert r.feasible
    _assert_smooth(r.table, name)


def test_without_the_jerk_limits_the_same_table_is_not_smooth():
    """The measure can fail: the laws of --no-jerk-limit jump their accelerations."""
    r = oc.convert(oc.sample("pocket.ngc"), settings=oc.Settings(jerk_limit=False))
    with pytest.raises(AssertionError):
        _assert_smooth(r.table, "pocket.ngc --no-jerk-limit")


CONVERTS = [f for f in FILES if EXPECTED[f] == "feasible"]


@pytest.mark.skipif(not CONVERTS, reason=f"corpus folder {CORPUS} absent")
@pytest.mark.parametrize("name", [f if f in QUICK else pytest.param(f, marks=pytest.mark.slow) for f in CONVERTS])
def test_every_corpus_table_keeps_the_jerk_limits_and_is_consistent(name):
    r = oc.convert(oc.read(CORPUS / name, origin_m="auto"))
    assert r.feasible
    _assert_smooth(r.table, name)
