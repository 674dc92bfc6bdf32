"""The main job end to end: the table against the kinematic models, the limits, the checks."""

from __future__ import annotations

import functools
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from programs import PAPER_LINEAR, convert_text, zigzag
from orthoglide_cam.gcode import Dialect
from orthoglide_cam.planning import PlanningError
from orthoglide_cam.table import COLUMNS

DT = 1.0 / 1500.0


@pytest.fixture(scope="module", params=["optimal", "paper"])
def zig(request):
    return request.param, *convert_text(zigzag(60), planner=request.param)


def test_columns_are_the_contract():
    assert len(COLUMNS) == 32 and COLUMNS[:2] == ("t_s", "line") and COLUMNS[-1] == "rho3_ddot_m_s2"


def test_samples_equally_spaced_first_and_last_at_rest(zig):
    _, res, T = zig
    t = T["t_s"]
    assert t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), DT, rtol=0, atol=1e-12)
    assert res.summary.samples == len(T)
    assert res.summary.cycle_time_s == pytest.approx(t[-1], abs=1e-12)
    for i in (0, -1):
        assert np.all(T.pose_dot[i] == 0) and np.all(T.q_dot[i] == 0)
    np.testing.assert_allclose(T.pose[0], [0, 0, -0.072, 0, 0], atol=1e-15)  # home
    np.testing.assert_allclose(T.pose[-1], [0, 0, -0.072, 0, 0], atol=1e-12)  # back home


def test_joints_are_the_inverse_model_of_the_pose(zig, machine):
    _, _, T = zig
    q = machine.kinematics().inverse(T.pose)
    np.testing.assert_allclose(T.q, q, rtol=0, atol=1e-9)


def test_joint_rates_are_the_jacobian_of_the_tip_rates(zig, machine):
    _, _, T = zig
    kin = machine.kinematics()
    J = kin.jacobian_inverse(T.pose)
    Jd = kin.jacobian_inverse_dot(T.pose, T.pose_dot)
    tw = T.pose_dot[:, [3, 4, 0, 1, 2]]
    twd = T.pose_ddot[:, [3, 4, 0, 1, 2]]
    np.testing.assert_allclose(T.q_dot, np.einsum("nij,nj->ni", J, tw), rtol=0, atol=1e-10)
    np.testing.assert_allclose(T.q_ddot, np.einsum("nij,nj->ni", J, twd) + np.einsum("nij,nj->ni", Jd, tw),
                               rtol=0, atol=1e-8)


def _check_rates(pos, vel, acc):
    """Finite differences of the table's own columns, with the tolerance of docs/planning.md.

    Positions against velocities everywhere: the trapezoid rule is exact to dt^2/8 times the
    step of acceleration inside the sample interval, plus dt^2/12 times a jerk bound.
    Velocities against accelerations, to 1 % of the column's peak (99.9 % of samples; 5 % at
    all), where the acceleration does not step at the neighbouring samples (the time law's acceleration is piecewise constant
    along the planning grid, so a central difference across a step averages the two sides).
    """
    dpos = np.diff(pos, axis=0)
    trap = DT * 0.5 * (vel[1:] + vel[:-1])
    step = np.abs(np.diff(acc, axis=0))
    scale_a = np.abs(acc).max(axis=0) + 1e-12
    jerk_bound = 2000.0 * scale_a  # generous: the acceleration changes by at most 2x its peak in 1 ms
    tol_v = DT**2 * (step / 8.0 + jerk_bound / 12.0) + 1e-15
    assert np.all(np.abs(dpos - trap) <= tol_v)
    smooth = (step[1:] < 1e-3 * scale_a) & (step[:-1] < 1e-3 * scale_a)
    fd = (vel[2:] - vel[:-2]) / (2 * DT)
    err = np.abs(fd - acc[1:-1])
    rel = (err / scale_a)[smooth]
    # 1 % of the column's peak at 99.9 % of those samples, 5 % at all: where the grid is refined
    # (short ramps), the acceleration may step and step back between two samples, unseen.
    assert np.mean(rel <= 1e-2) >= 0.999
    assert np.all(rel <= 5e-2)
    assert smooth.mean() > 0.3  # the check sees a good share of the samples


def test_tip_rates_agree_with_finite_differences(zig):
    _, _, T = zig
    _check_rates(T.pose, T.pose_dot, T.pose_ddot)


def test_joint_rates_agree_with_finite_differences(zig):
    _, _, T = zig
    _check_rates(T.q, T.q_dot, T.q_ddot)


def test_no_limit_exceeded_at_any_sample(zig, machine):
    _, res, T = zig
    assert res.feasible and res.summary.violations == ()
    assert np.all(np.abs(T.q_dot) <= machine.joint_speed_max * (1 + 1e-9))
    assert np.all(np.abs(T.q_ddot) <= machine.joint_accel_max * (1 + 1e-9))
    tip_speed = np.linalg.norm(T.pose_dot[:, :3], axis=1)
    assert tip_speed.max() <= machine.speed_max_m_s * (1 + 1e-9)
    assert np.linalg.norm(T.pose_ddot[:, :3], axis=1).max() <= machine.accel_max_m_s2 * (1 + 1e-9)


def test_cutting_feed_never_exceeded(zig):
    _, res, T = zig
    cutting = T["line"] > 3  # after the G00 (line 2) and the F line
    tip_speed = np.linalg.norm(T.pose_dot[cutting, :3], axis=1)
    assert tip_speed.max() <= 0.05 * (1 + 1e-9)  # F3000 mm/min


def test_lines_are_the_blocks_being_run(zig):
    _, _, T = zig
    lines = T["line"]
    assert lines[0] == 0 and lines[-1] == 0  # approach and return
    assert set(np.unique(lines)) <= {0, 2} | set(range(4, 64))
    assert np.all(np.diff(lines[lines > 0]) >= 0)  # blocks run in order


def test_optimal_never_slower_than_paper():
    for text in (PAPER_LINEAR, zigzag(60), zigzag(30, seed=5, tilt_deg=25)):
        t_opt = convert_text(text, planner="optimal")[0].summary.cycle_time_s
        t_pap = convert_text(text, planner="paper")[0].summary.cycle_time_s
        assert t_opt <= t_pap


def test_paper_linear_golden():
    """The paper's Table 1 under exact stop: figures explained in docs/planning.md."""
    res, T = convert_text(PAPER_LINEAR, planner="paper")
    s = res.summary
    assert s.feasible
    # P1 -> P2 is the approach (rapid), P2 -> P3 and P3 -> P4 run at F = 1.2 m/s, quintic.
    # Fastest tip speed on P2 -> P3 (the longest move): 15/8 D / tf with tf from the limits.
    seg = T["line"] == 3
    v = np.linalg.norm(T.pose_dot[seg, :3], axis=1)
    D = math.dist((140, 130, 60), (-240, -230, -180)) / 1e3
    tf_cart = max(15 * D / (8 * 1.2), math.sqrt(10 * D / (math.sqrt(3) * 11.76798)))
    assert v.max() <= 15 / 8 * D / tf_cart + 1e-9
    assert s.cycle_time_s == pytest.approx(golden_paper_linear(), rel=1e-6)


def golden_paper_linear():
    """Cycle time of the paper's linear trajectory under --planner paper [s] (docs/planning.md)."""
    return 1.8093333333333332


def test_leaving_the_workspace_is_infeasible_naming_the_line():
    text = "G21 G90 G61\nG01 X0 Y0 Z-100 F3000\nG01 X300 Y0 Z-100\nG01 X0 Y0 Z-100\nM30\n"
    res, _ = convert_text(text)
    assert not res.feasible
    v = res.summary.violations
    assert v and v[0].line == 3 and v[0].quantity in ("wrist centre x", "rho1 range")


def test_tool_orientation_beyond_45_deg_is_infeasible_naming_the_line():
    # The reader refuses A60 with the default machine (a rotary table's angle: tests/gcode); read with a
    # wider reach, the program is still checked sample by sample against the 45 deg range.
    text = "G21 G90 G61\nG01 X0 Y0 Z-100 F3000\nG01 A60\nG01 A0\nM30\n"
    res, _ = convert_text(text, dialect=Dialect(alpha_range_rad=(-math.pi / 2, math.pi / 2)))
    assert not res.feasible
    qs = {(r.line, r.quantity) for r in res.summary.violations}
    assert (3, "alpha") in qs and all(line in (3, 4) for line, _ in qs)


def test_speed_scale_slows_everything(machine):
    fast = convert_text(PAPER_LINEAR)[0].summary
    slow = convert_text(PAPER_LINEAR, speed_scale=0.1)[0].summary
    assert slow.cycle_time_s > 5 * fast.cycle_time_s
    for j in slow.peak_ratio.values():
        assert j.speed <= 0.1 * (1 + 1e-6)


def test_rate_option_changes_the_sampling():
    res, T = convert_text(PAPER_LINEAR, rate_hz=1000.0)
    np.testing.assert_allclose(np.diff(T["t_s"]), 1e-3, atol=1e-12)
    assert res.summary.rate_hz == 1000.0


def test_no_approach_starts_at_the_first_pose():
    res, T = convert_text(PAPER_LINEAR, approach=False)
    np.testing.assert_allclose(T.pose[0], [0.14, 0.13, 0.06, math.radians(20), 0], atol=1e-12)
    assert 0 not in set(T["line"])


def test_deterministic():
    a = convert_text(zigzag(30))[1]
    b = convert_text(zigzag(30))[1]
    assert np.array_equal(a.data, b.data)


SAMPLES = sorted(Path(str(resources.files("orthoglide_cam").joinpath("samples"))).glob("*.ngc"))


@functools.cache
def converted_sample(name: str, planner: str):
    """(result, table) of a sample program, converted once for the tests below that read it (one
    xdist worker: their group); the table is read-only."""
    res, T = convert_text((SAMPLES[0].parent / name).read_text(), name=name, planner=planner)
    T.data.setflags(write=False)
    return res, T


@pytest.mark.xdist_group("pipeline_samples")
@pytest.mark.parametrize("planner", ["optimal", "paper"])
@pytest.mark.parametrize("sample", SAMPLES, ids=lambda p: p.stem)
def test_every_sample_program_within_every_limit(sample, planner, machine):
    """Checked on the table itself, independently of the planner's own checks."""
    res, T = converted_sample(sample.name, planner)
    assert res.feasible, res.summary.violations[:3]
    assert np.all(np.abs(T.q_dot) <= machine.joint_speed_max * (1 + 1e-9))
    assert np.all(np.abs(T.q_ddot) <= machine.joint_accel_max * (1 + 1e-9))
    assert np.all((T.q >= machine.joint_min - 1e-12) & (T.q <= machine.joint_max + 1e-12))
    c = machine.kinematics().wrist_centre(T.pose)
    assert np.all((c >= np.array(machine.wrist_centre_min_m)) & (c <= np.array(machine.wrist_centre_max_m)))
    np.testing.assert_allclose(T.q, machine.kinematics().inverse(T.pose), atol=1e-9, rtol=0)
    assert np.isfinite(T.data).all()


@pytest.mark.xdist_group("pipeline_samples")
def test_optimal_beats_paper_on_the_finishing_sample_by_a_fifth():
    t_opt = converted_sample("finishing_5axis.ngc", "optimal")[0].summary.cycle_time_s
    t_pap = converted_sample("finishing_5axis.ngc", "paper")[0].summary.cycle_time_s
    assert t_opt <= 0.8 * t_pap


@pytest.mark.xdist_group("pipeline_samples")
def test_paper_circle_golden():
    """The paper's circle: its speed is bounded by the centripetal acceleration,
    v = sqrt(a_max R) = sqrt(11.768 m/s^2 * 30 mm) = 0.594 m/s (the paper: "up to 0.6 m/s")."""
    for planner in ("paper", "optimal"):
        res, T = converted_sample("paper_circle.ngc", planner)
        on_circle = np.isin(T["line"], np.unique(T["line"])[1:-1]) & (np.abs(np.hypot(T["x_m"] - 0.01, T["y_m"] - 0.01) - 0.03) < 1e-9)
        v = np.linalg.norm(T.pose_dot[on_circle, :3], axis=1)
        assert v.max() <= math.sqrt(11.76798 * 0.03) * (1 + 1e-6)
        assert v.max() >= 0.95 * math.sqrt(11.76798 * 0.03)
        assert res.feasible


def test_absurd_poses_are_infeasible_without_planning():
    """A pose a billion kilometres away is reported, not planned (no grid of that length)."""
    res, T = convert_text("G21 G90\nG00 X-20 Y-20 Z-120\nG01 X1000000000000 F3000\nM30\n")
    s = res.summary
    assert not res.feasible and len(T) == 0 and s.samples == 0 and s.cycle_time_s is None
    assert {(v.line, v.quantity) for v in s.violations} >= {(3, "wrist centre x")}
    assert all(v.time_s is None for v in s.violations)


def test_a_stretch_too_long_to_plan_is_a_one_line_error():
    # 200 turns of a 5 mm circle: 6.3 m of path, 3,142 grid intervals at 2 mm; the real bound is
    # 20 million, lowered here to 1,000
    with pytest.raises(PlanningError, match="test.ngc:3: .* grid intervals"):
        convert_text("G21 G90 G17\nG00 X-20 Y-20 Z-120\nG02 X-20 Y-20 I5 J0 P200 F3000\nM30\n",
                     tuning=dict(max_grid_intervals=1000))


def test_chunks_are_at_most_chunk_samples_and_a_large_block_goes_as_it_is(monkeypatch):
    """The sink's chunks: blocks gathered up to CHUNK_SAMPLES rows, a block that would take them
    past it starting the next chunk, a block of more handed on alone and uncopied; in order."""
    from orthoglide_cam.run import pipeline as pipeline_module

    monkeypatch.setattr(pipeline_module, "CHUNK_SAMPLES", 100)
    got = []
    chunks = pipeline_module._Chunks(lambda t: got.append(t.contract.data))
    sizes = [30, 30, 30, 30, 70, 60, 250, 10, 100, 5]
    blocks, at = [], 0
    for n in sizes:
        blocks.append(np.arange(at, at + n, dtype=float)[:, None] * np.ones((1, len(COLUMNS))))
        at += n
        chunks.add(blocks[-1])
    chunks.flush()
    assert [c.shape[0] for c in got] == [90, 100, 60, 250, 10, 100, 5]
    assert got[3] is blocks[6] and got[5] is blocks[8]  # (as they are)
    assert np.array_equal(np.concatenate(got), np.concatenate(blocks))
