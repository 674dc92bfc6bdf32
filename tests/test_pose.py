"""ik and fk's examination of one pose (issue 18, points 6 and 7): fk checks the joints it is given
(not those ik re-derives from their pose, which may be another assembly), and a value that is not
finite or far beyond any machine is refused as bad input naming it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from orthoglide_cam.cli import cli
from orthoglide_cam.errors import ExitCode
from orthoglide_cam.pose import PoseValueError, inspect_joints, inspect_pose

DEG = math.pi / 180.0


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_fk_of_negative_sliders_is_out_of_limits():
    """Before: exit 0, "within every joint range" (ik of the pose found the positive assembly)."""
    r = run("fk", 0, 0, -800, -800, -800)
    assert r.exit_code == ExitCode.INFEASIBLE, r.output
    assert "within every joint range" not in r.output
    assert "rho1 = -800.0000 mm outside [316.9873, 959.4698] mm" in r.output


def test_fk_reports_the_given_joints_and_their_ranges(machine):
    rep = inspect_joints(machine, [0.0, 0.0, -0.8, -0.8, -0.8])
    assert rep.rho_mm == [-800.0, -800.0, -800.0]
    assert sum("outside" in p for p in rep.problems) == 3
    assert any("working mode" in p for p in rep.problems)


def test_fk_of_a_wrist_angle_beyond_the_range_is_out_of_limits(machine):
    """theta2 = 180 deg gives the same pose as theta2 = 0: the given joint is what is checked."""
    rep = inspect_joints(machine, [0.0, math.pi, 0.7764571, 0.7764571, 0.7764571])
    assert not rep.within_limits
    assert rep.problems[0].startswith("theta2 = 180.0000 deg outside")


def test_fk_within_limits_stays_within_limits(machine):
    q = [20 * DEG, 0.0, 0.8986075, 0.8583614, 0.8840849]
    rep = inspect_joints(machine, q)
    assert rep.within_limits, rep.problems
    np.testing.assert_allclose(rep.tip_mm, [140.0, 130.0, 60.0], atol=1e-3)
    assert run("fk", 20, 0, 898.6075, 858.3614, 884.0849).exit_code == 0


def test_fk_of_ik_round_trips_within_limits(machine):
    for pose in ([0.14, 0.13, 0.06, 20 * DEG, 0.0], [0.0, 0.0, -0.072, 0.0, 0.0], [-0.1, 0.05, 0.0, -0.3, 0.4]):
        ik = inspect_pose(machine, pose)
        q = [ik.theta_deg[0] * DEG, ik.theta_deg[1] * DEG, *(v / 1e3 for v in ik.rho_mm)]
        fk = inspect_joints(machine, q)
        assert fk.problems == ik.problems


@pytest.mark.parametrize("args", [(0, 0, 0, 0, 0), (0, 0, 1e-300, 800, 800), (0, 0, 5000, -5000, 5000)])
def test_fk_of_joints_that_do_not_close_is_no_assembly(args):
    r = run("fk", *args)
    assert r.exit_code == ExitCode.INFEASIBLE and "no assembly" in r.output
    assert "Warning" not in r.output


@pytest.mark.parametrize("cmd, args, name", [
    ("ik", ("inf", 0, -72, 0, 0), "X = inf mm"),
    ("ik", (0, "nan", -72, 0, 0), "Y = nan mm"),
    ("ik", (0, 0, "-inf", 0, 0), "Z = -inf mm"),
    ("ik", (0, 0, -72, 1e300, 0), "A = 1e+300 deg"),
    ("ik", (0, 0, 1e308, 0, 0), "Z = 1e+308 mm"),
    ("fk", ("nan", 0, 800, 800, 800), "THETA1 = nan deg"),
    ("fk", (0, "inf", 800, 800, 800), "THETA2 = inf deg"),
    ("fk", (0, 0, 800, 1e300, 800), "RHO2 = 1e+300 mm"),
])
def test_values_beyond_their_bounds_are_bad_input_naming_them(cmd, args, name):
    r = run(cmd, *args)
    assert r.exit_code == ExitCode.BAD_INPUT, r.output
    lines = r.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"orthoglide-cam: {name}: must be a finite number in"), lines


def test_the_api_raises_the_same(machine):
    with pytest.raises(PoseValueError, match=r"^X = inf mm: must be a finite number in \[-10000, 10000\] mm$"):
        inspect_pose(machine, [math.inf, 0, 0, 0, 0])
    with pytest.raises(ValueError):  # PoseValueError is a ValueError too
        inspect_joints(machine, [0, 0, 0.8, 0.8, math.nan])
