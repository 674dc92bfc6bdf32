"""Tests of ``orthoglide_cam.kinematics``.

Oracles, each independent of the code under test where it can be:
- the test vectors of ``shared/notes/kinematics.md`` (checked by hand and numerically there);
- round trips between the inverse and the direct geometric models;
- finite differences of the inverse model, for the Jacobian, the rates, the accelerations and
  the Jacobian's time derivative;
- the paper's printed 5x5 matrix (equation ``jacobien_complet``), written out below term by term.

Units: SI inside (m, rad, s); the vectors are printed in mm and deg.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from orthoglide_cam.kinematics import Kinematics, UnreachableError, to_paper_twist
from orthoglide_cam.machine import default_machine

MM = 1e-3
DEG = math.pi / 180.0

#: The notes' machines: the default Orthoglide 5-axis and the smaller prototype.
L_DEFAULT = 0.5 / (1 / math.sqrt(6) + 1 / math.sqrt(18))  # 776.4571 mm, the design rule
DEFAULT = Kinematics(leg_length_m=L_DEFAULT, tool_length_m=0.072)
SMALL = Kinematics(leg_length_m=310.5829 * MM, tool_length_m=100.0 * MM)


def cube(kin: Kinematics) -> tuple[float, float]:
    """Wrist-centre cube [m] of the design rule: [-L/sqrt 6, L/sqrt 18] on each axis.

    For the default machine this is the notes' [-316.99, +183.01] mm (500 mm edge).
    """
    L = kin.leg_length_m
    return -L / math.sqrt(6), L / math.sqrt(18)


def tip_of(kin: Kinematics, c, a, b) -> np.ndarray:
    """Poses (N, 5) whose wrist centres are ``c`` (N, 3), written from the notes' d(a, b)."""
    c, a, b = np.atleast_2d(c), np.atleast_1d(a), np.atleast_1d(b)
    d = np.column_stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)])
    return np.column_stack([c - kin.tool_length_m * d, a, b])


def random_poses(kin: Kinematics, n: int, seed: int, max_angle_rad: float = 45 * DEG) -> np.ndarray:
    """n poses (n, 5) spread over the cube of the wrist centre and |alpha|, |beta| <= 45 deg."""
    rng = np.random.default_rng(seed)
    lo, hi = cube(kin)
    c = rng.uniform(lo, hi, (n, 3))
    a, b = rng.uniform(-max_angle_rad, max_angle_rad, (2, n))
    return tip_of(kin, c, a, b)


# --- the notes' test vectors ------------------------------------------------------------------
# tip (mm), (alpha, beta) (deg), wrist centre (mm), rho (mm), theta (deg): printed to 4 decimals.
VECTORS_DEFAULT = [
    ((0, 0, -72), (0, 0), (0, 0, 0), (776.4571, 776.4571, 776.4571), (0, 0)),
    ((140, 130, 60), (20, 0), (140, 105.3745, 127.6579), (898.6075, 858.3614, 884.0849), (20, 0)),
    ((-240, -230, -180), (0, 20), (-215.3745, -230, -112.3421), (517.6772, 507.4813, 597.3053), (0, 20)),
    ((-100, 50, -150), (-30, 40), (-53.7193, 77.5776, -102.2342), (712.0585, 845.3979, 668.4678), (-30, 44.0953)),
]
VECTORS_SMALL = [
    ((20, -30, -90), (30, 20), (54.2020, -76.9846, -8.6202), (354.9690, 228.7106, 287.3481), (30, 22.7959)),
]
VECTORS = [(DEFAULT, v) for v in VECTORS_DEFAULT] + [(SMALL, v) for v in VECTORS_SMALL]
VECTOR_IDS = [f"default-{i}" for i in range(len(VECTORS_DEFAULT))] + ["small-0"]
#: Half a unit of the 4th printed decimal, plus room for the rounding of the printed value.
PRINTED = 0.5e-4 + 1e-9


def _pose_si(tip_mm, ab_deg) -> np.ndarray:
    return np.array([*(v * MM for v in tip_mm), *(v * DEG for v in ab_deg)])


def test_default_leg_length_is_the_notes_value():
    assert abs(DEFAULT.leg_length_m / MM - 776.4571) <= PRINTED
    assert default_machine().leg_length_m == pytest.approx(L_DEFAULT, rel=1e-15)


@pytest.mark.parametrize(("kin", "vec"), VECTORS, ids=VECTOR_IDS)
def test_inverse_matches_the_notes_vectors(kin, vec):
    tip_mm, ab_deg, c_mm, rho_mm, theta_deg = vec
    sol = kin.solve_inverse(_pose_si(tip_mm, ab_deg))
    assert sol.reachable.tolist() == [True]
    np.testing.assert_allclose(sol.wrist_centre[0] / MM, c_mm, rtol=0, atol=PRINTED)
    np.testing.assert_allclose(sol.q[0, 2:] / MM, rho_mm, rtol=0, atol=PRINTED)
    np.testing.assert_allclose(sol.q[0, :2] / DEG, theta_deg, rtol=0, atol=PRINTED)
    # the raising variant and the motion routine give the same joints
    np.testing.assert_array_equal(kin.inverse(_pose_si(tip_mm, ab_deg)), sol.q)
    motion = kin.joint_motion(_pose_si(tip_mm, ab_deg))
    np.testing.assert_allclose(motion.q, sol.q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(motion.wrist_centre, sol.wrist_centre, rtol=0, atol=1e-15)
    assert np.all(motion.qdot == 0) and np.all(motion.qddot == 0)


@pytest.mark.parametrize(("kin", "vec"), VECTORS, ids=VECTOR_IDS)
def test_forward_matches_the_notes_vectors(kin, vec):
    tip_mm, ab_deg, _, rho_mm, theta_deg = vec
    q = np.array([*(v * DEG for v in theta_deg), *(v * MM for v in rho_mm)])
    pose = kin.forward(q)[0]
    # the printed joints are rounded to 1e-4 mm / deg; the tip follows them to about that
    np.testing.assert_allclose(pose[:3] / MM, tip_mm, rtol=0, atol=5e-4)
    np.testing.assert_allclose(pose[3:] / DEG, ab_deg, rtol=0, atol=5e-4)


def test_all_vectors_in_one_call():
    poses = np.array([_pose_si(t, ab) for t, ab, *_ in VECTORS_DEFAULT])
    q = DEFAULT.inverse(poses)
    rho = np.array([v[3] for v in VECTORS_DEFAULT])
    np.testing.assert_allclose(q[:, 2:] / MM, rho, rtol=0, atol=PRINTED)


def test_single_pose_and_bad_shapes():
    assert DEFAULT.inverse([0, 0, -0.072, 0, 0]).shape == (1, 5)
    assert DEFAULT.forward([0, 0, L_DEFAULT, L_DEFAULT, L_DEFAULT]).shape == (1, 5)
    with pytest.raises(ValueError, match=r"shape \(N, 5\)"):
        DEFAULT.inverse(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="same shape"):
        DEFAULT.joint_motion(np.zeros((3, 5)), np.zeros((2, 5)))


# --- round trips --------------------------------------------------------------------------------
ROUND_TRIP = 1e-12  # m and rad

angle = st.floats(-45 * DEG, 45 * DEG)


# The round trips of single poses: 100 examples each in the fast tier (test_round_trips_on_a_large_batch
# takes 100,000 random poses through both), 300 in the slow tier's twins (``..._long``, other
# examples: hypothesis derives them from the test's name).
KINS = pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
HEALTH = [HealthCheck.function_scoped_fixture]
POSES = dict(u=st.tuples(*[st.floats(0.0, 1.0)] * 3), a=angle, b=angle)
JOINTS = dict(th1=angle, th2=st.floats(-54.7356 * DEG, 54.7356 * DEG), u=st.tuples(*[st.floats(0.0, 1.0)] * 3))


@KINS
@settings(max_examples=100, deadline=None, suppress_health_check=HEALTH)
@given(**POSES)
def test_direct_of_inverse_is_identity(kin, u, a, b):
    direct_of_inverse_is_identity(kin, u, a, b)


@pytest.mark.slow
@KINS
@settings(max_examples=300, deadline=None, suppress_health_check=HEALTH)
@given(**POSES)
def test_direct_of_inverse_is_identity_long(kin, u, a, b):
    direct_of_inverse_is_identity(kin, u, a, b)


def direct_of_inverse_is_identity(kin, u, a, b):
    lo, hi = cube(kin)
    c = lo + (hi - lo) * np.array(u)
    pose = tip_of(kin, c, a, b)
    back = kin.forward(kin.inverse(pose))
    np.testing.assert_allclose(back, pose, rtol=0, atol=ROUND_TRIP)


@KINS
@settings(max_examples=100, deadline=None, suppress_health_check=HEALTH)
@given(**JOINTS)
def test_inverse_of_direct_is_identity(kin, th1, th2, u):
    inverse_of_direct_is_identity(kin, th1, th2, u)


@pytest.mark.slow
@KINS
@settings(max_examples=300, deadline=None, suppress_health_check=HEALTH)
@given(**JOINTS)
def test_inverse_of_direct_is_identity_long(kin, th1, th2, u):
    inverse_of_direct_is_identity(kin, th1, th2, u)


def inverse_of_direct_is_identity(kin, th1, th2, u):
    # joints anywhere in the default joint box, scaled to the machine: [L/sqrt 6, L (1 + 1/sqrt 18)]
    L = kin.leg_length_m
    lo, hi = L / math.sqrt(6), L * (1 + 1 / math.sqrt(18))
    rho = lo + (hi - lo) * np.array(u)
    q = np.array([th1, th2, *rho])
    S, R = np.sum(1 / rho**2), np.sum(rho**2)
    assume(1 - S * (R - 4 * L**2) > 1e-3)  # away from the parallel singularity (D = 0)
    back = kin.inverse(kin.forward(q))
    np.testing.assert_allclose(back[0], q, rtol=0, atol=ROUND_TRIP)


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_round_trips_on_a_large_batch(kin):
    poses = random_poses(kin, 100_000, seed=1)
    q = kin.inverse(poses)
    assert np.abs(kin.forward(q) - poses).max() <= ROUND_TRIP
    assert np.abs(kin.inverse(kin.forward(q)) - q).max() <= ROUND_TRIP


def test_the_isotropic_point():
    """At the isotropic point rho = (L, L, L), c = 0, and J_O is the identity (notes)."""
    L = L_DEFAULT
    home = DEFAULT.forward([0, 0, L, L, L])[0]
    np.testing.assert_allclose(home, [0, 0, -0.072, 0, 0], rtol=0, atol=1e-15)
    sol = DEFAULT.solve_inverse(home)
    assert sol.leg_margin[0] == pytest.approx(1.0, abs=1e-15)
    J = DEFAULT.jacobian_inverse(home)[0]
    np.testing.assert_allclose(J[2:, 2:], np.eye(3), rtol=0, atol=1e-15)


def test_leg_margin_in_the_cube():
    """min_i (rho_i - c_i)/L is sqrt(2/3) at the worst corner of the default cube, never less."""
    lo, hi = cube(DEFAULT)
    corners = np.array(np.meshgrid(*[[lo, hi]] * 3)).reshape(3, -1).T
    ab = np.full(len(corners), 0.3), np.full(len(corners), -0.2)
    poses = np.vstack([tip_of(DEFAULT, corners, *ab), random_poses(DEFAULT, 10_000, seed=2)])
    sol = DEFAULT.solve_inverse(poses)
    assert sol.leg_margin.min() == pytest.approx(math.sqrt(2 / 3), abs=1e-12)
    assert np.all(sol.leg_margin >= math.sqrt(2 / 3) - 1e-12)
    # and it is (rho_i - c_i)/L as documented
    np.testing.assert_allclose(sol.leg_margin, np.min(sol.q[:, 2:] - sol.wrist_centre, axis=1) / L_DEFAULT)


# --- the Jacobian against finite differences ---------------------------------------------------
#: Paper twist index of each pose coordinate (x, y, z, alpha, beta) -> (alphadot, betadot, x, y, z).
TWIST_COLUMN = [2, 3, 4, 0, 1]


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_jacobian_against_central_differences(kin):
    poses = random_poses(kin, 500, seed=3)
    J = kin.jacobian_inverse(poses)
    h = 1e-6  # m and rad; truncation ~h^2 * q''' ~ 1e-12, rounding ~eps*|q|/h ~ 1e-10
    for k in range(5):
        e = np.zeros(5)
        e[k] = h
        fd = (kin.inverse(poses + e) - kin.inverse(poses - e)) / (2 * h)
        np.testing.assert_allclose(J[:, :, TWIST_COLUMN[k]], fd, rtol=0, atol=1e-8, err_msg=f"column {k}")


def test_to_paper_twist_order():
    v = np.array([[1.0, 2.0, 3.0, 4.0, 5.0]])  # xdot, ydot, zdot, alphadot, betadot
    np.testing.assert_array_equal(to_paper_twist(v), [[4.0, 5.0, 1.0, 2.0, 3.0]])


# --- rates and accelerations: joint_motion against the matrix route ----------------------------
def _random_motion(kin: Kinematics, n: int, seed: int):
    rng = np.random.default_rng(seed)
    poses = random_poses(kin, n, seed)
    # tip rates of the order of the machine's limits: 1 m/s, 3 rad/s; 12 m/s^2, 270 rad/s^2
    v = rng.normal(size=(n, 5)) * [1, 1, 1, 3, 3]
    acc = rng.normal(size=(n, 5)) * [12, 12, 12, 270, 270]
    return poses, v, acc


def _scale_of(J, x):
    """|J| |x| per sample and row: the size of the terms summed in J @ x (rounding scale)."""
    return np.einsum("nij,nj->ni", np.abs(J), np.abs(x))


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_joint_motion_equals_the_explicit_matrix_route(kin):
    # more rows than one block (4096) so that the blocked path and its stitching are exercised
    poses, v, acc = _random_motion(kin, 10_000, seed=4)
    m = kin.joint_motion(poses, v, acc)
    J = kin.jacobian_inverse(poses)
    Jd = kin.jacobian_inverse_dot(poses, v)
    t, tdot = to_paper_twist(v), to_paper_twist(acc)
    qdot = np.einsum("nij,nj->ni", J, t)
    qddot = np.einsum("nij,nj->ni", J, tdot) + np.einsum("nij,nj->ni", Jd, t)
    rel = 1e-12
    assert np.all(np.abs(m.qdot - qdot) <= rel * _scale_of(J, t))
    assert np.all(np.abs(m.qddot - qddot) <= rel * (_scale_of(J, tdot) + _scale_of(Jd, t)))
    np.testing.assert_allclose(m.q, kin.inverse(poses), rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.wrist_centre, kin.wrist_centre(poses), rtol=0, atol=1e-15)


def test_joint_motion_defaults_to_rest_and_is_linear_in_the_acceleration():
    poses, v, acc = _random_motion(DEFAULT, 100, seed=5)
    rest = DEFAULT.joint_motion(poses)
    assert np.all(rest.qdot == 0) and np.all(rest.qddot == 0)
    # with v = 0 the quadratic (Jinv_dot t) term vanishes: qddot = Jinv tdot
    m = DEFAULT.joint_motion(poses, None, acc)
    J = DEFAULT.jacobian_inverse(poses)
    np.testing.assert_allclose(m.qddot, np.einsum("nij,nj->ni", J, to_paper_twist(acc)), rtol=1e-12, atol=1e-12)
    # with v != 0, qddot = Jinv tdot + Jinv_dot t is affine in the acceleration, with slope Jinv
    one, two = DEFAULT.joint_motion(poses, v, acc), DEFAULT.joint_motion(poses, v, 2 * acc)
    np.testing.assert_array_equal(one.qdot, two.qdot)
    np.testing.assert_allclose(two.qddot - one.qddot, np.einsum("nij,nj->ni", J, to_paper_twist(acc)), rtol=1e-9,
                               atol=1e-9)
    assert np.abs(one.qddot - m.qddot).max() > 1e-6  # the velocity term is there


# --- along smooth trajectories: accelerations and Jinv_dot against finite differences ----------
def sine_trajectory(kin: Kinematics, t: np.ndarray):
    """pose(t), pose'(t), pose''(t), (n, 5) each: sines that keep the wrist centre inside the cube
    and |alpha|, |beta| <= 40 deg. The wrist centre moves, so the tip's motion mixes both blocks."""
    lo, hi = cube(kin)
    mid, half = (lo + hi) / 2, 0.45 * (hi - lo)
    amp = np.array([half, half, half, 40 * DEG, 40 * DEG])
    off = np.array([mid, mid, mid, 0.0, 0.0])
    w = np.array([2.1, 3.3, 1.7, 2.9, 3.7])  # rad/s
    ph = np.array([0.3, 1.1, -0.7, 0.5, 2.0])
    arg = np.outer(t, w) + ph
    s = off + amp * np.sin(arg)
    sd = amp * w * np.cos(arg)
    sdd = -amp * w**2 * np.sin(arg)
    # these are wrist-centre coordinates; turn them into the tip: p = c - l d(a, b)
    a, ad, add = s[:, 3], sd[:, 3], sdd[:, 3]
    b, bd, bdd = s[:, 4], sd[:, 4], sdd[:, 4]
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    d = np.column_stack([sb, -sa * cb, ca * cb])
    d_a = np.column_stack([0 * a, -ca * cb, -sa * cb])
    d_b = np.column_stack([cb, sa * sb, -ca * sb])
    d_aa = np.column_stack([0 * a, sa * cb, -ca * cb])
    d_ab = np.column_stack([0 * a, ca * sb, sa * sb])
    d_bb = np.column_stack([-sb, sa * cb, -ca * cb])
    dd = d_a * ad[:, None] + d_b * bd[:, None]
    ddd = (
        d_a * add[:, None]
        + d_b * bdd[:, None]
        + d_aa * (ad**2)[:, None]
        + 2 * d_ab * (ad * bd)[:, None]
        + d_bb * (bd**2)[:, None]
    )
    l = kin.tool_length_m
    pose = np.column_stack([s[:, :3] - l * d, a, b])
    pose_dot = np.column_stack([sd[:, :3] - l * dd, ad, bd])
    pose_ddot = np.column_stack([sdd[:, :3] - l * ddd, add, bdd])
    return pose, pose_dot, pose_ddot


#: Finite differences in time, with 4th-order central stencils, along these sines (|w| <= 3.7
#: rad/s). For q: step 1e-3 s; the second difference's rounding error is ~64 eps |q| / (12 h^2)
#: ~ 6e-10 m/s^2 for |q| ~ 1 m and its truncation error ~h^4 |q^(6)| / 90 is smaller; measured
#: 6e-10 of the largest |qddot| of each joint (2e-10 for qdot), so the tolerances below leave a
#: factor of more than 10. For Jinv: step 1e-4 s, where truncation (~h^4 |Jinv^(5)| / 30) and
#: rounding (~1.5 eps |Jinv| / h) are both ~1e-11; measured 1.2e-11 absolute on entries up to 2.8.
FD_STEP_Q_S = 1e-3
FD_STEP_J_S = 1e-4
FD_TOL_QDOT = 1e-9  # relative to max |qdot_j| along the trajectory
FD_TOL_QDDOT = 1e-8  # relative to max |qddot_j| along the trajectory
FD_TOL_JDOT = 1e-9  # absolute, on Jinv_dot entries [1/s, m/s]


def _stencil_times(kin, t, h):
    return [sine_trajectory(kin, t + k * h)[0] for k in (-2, -1, 0, 1, 2)]


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_rates_and_accelerations_against_differences_of_q(kin):
    t = np.linspace(0.0, 4.0, 801)
    pose, v, acc = sine_trajectory(kin, t)
    # the trajectory really stays in the workspace and does move every coordinate
    lo, hi = cube(kin)
    c = kin.wrist_centre(pose)
    assert np.all((c >= lo) & (c <= hi)) and np.all(np.abs(pose[:, 3:]) <= 40 * DEG + 1e-15)
    m = kin.joint_motion(pose, v, acc)
    h = FD_STEP_Q_S
    qm2, qm1, q0, qp1, qp2 = (kin.inverse(p) for p in _stencil_times(kin, t, h))
    np.testing.assert_allclose(q0, m.q, rtol=0, atol=1e-15)
    qdot_fd = (qm2 - 8 * qm1 + 8 * qp1 - qp2) / (12 * h)
    qddot_fd = (-qm2 + 16 * qm1 - 30 * q0 + 16 * qp1 - qp2) / (12 * h * h)
    scale_v = np.abs(m.qdot).max(axis=0)
    scale_a = np.abs(m.qddot).max(axis=0)
    assert np.all(scale_a > 0.1)  # every joint accelerates noticeably
    assert np.all(np.abs(m.qdot - qdot_fd) <= FD_TOL_QDOT * scale_v)
    assert np.all(np.abs(m.qddot - qddot_fd) <= FD_TOL_QDDOT * scale_a)


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_jacobian_derivative_against_differences_of_jacobian(kin):
    t = np.linspace(0.0, 4.0, 401)
    pose, v, _ = sine_trajectory(kin, t)
    Jd = kin.jacobian_inverse_dot(pose, v)
    h = FD_STEP_J_S
    Jm2, Jm1, _, Jp1, Jp2 = (kin.jacobian_inverse(p) for p in _stencil_times(kin, t, h))
    Jd_fd = (Jm2 - 8 * Jm1 + 8 * Jp1 - Jp2) / (12 * h)
    assert np.abs(Jd).max() > 0.1  # the test is not comparing zeros
    np.testing.assert_allclose(Jd, Jd_fd, rtol=0, atol=FD_TOL_JDOT)
    # the rows and columns that must stay constant do: theta1 = alpha, and the 0 (2x3) block
    assert np.all(Jd[:, 0, :] == 0) and np.all(Jd[:, :2, 2:] == 0)


# --- the paper's printed 5x5 matrix -------------------------------------------------------------
def paper_matrix(kin: Kinematics, pose: np.ndarray) -> np.ndarray:
    """Equation ``jacobien_complet`` of the paper, entry by entry, with x, y, z = WRIST CENTRE
    (notes: the printed matrix is right with that reading) and theta2 from the IGM. Written out
    here from the .tex, independently of the package's block formulas."""
    l, L = kin.tool_length_m, kin.leg_length_m
    xt, yt, zt, al, be = pose
    Sa, Ca, Sb, Cb = math.sin(al), math.cos(al), math.sin(be), math.cos(be)
    # wrist centre c = p - l p_tt, with the paper's p_tt = [-S b, S a C b, -C a C b]
    x, y, z = xt + l * Sb, yt - l * Sa * Cb, zt + l * Ca * Cb
    r1 = x + math.sqrt(L**2 - y**2 - z**2)
    r2 = y + math.sqrt(L**2 - z**2 - x**2)
    r3 = z + math.sqrt(L**2 - x**2 - y**2)
    th2 = math.atan(Sb / (Ca * Cb))
    St2, Ct2 = math.sin(th2), math.cos(th2)
    den = Sb * St2 + Ca * Cb * Ct2
    # the quantities the printed matrix is evaluated at are the package's IGM ones
    q = kin.inverse(pose)[0]
    np.testing.assert_allclose([th2, r1, r2, r3], q[1:], rtol=0, atol=1e-15)
    e1, e2, e3 = -x + r1, -y + r2, -z + r3
    return np.array(
        [
            [1, 0, 0, 0, 0],
            [St2 * Sa * Cb / den, (Ca * Sb * St2 + Ct2 * Cb) / den, 0, 0, 0],
            [
                y * l * Ca * Cb / e1 + z * l * Sa * Cb / e1,
                l * Cb - y * l * Sa * Sb / e1 + z * l * Ca * Sb / e1,
                1,
                -y / e1,
                -z / e1,
            ],
            [
                -l * Ca * Cb + z * l * Sa * Cb / e2,
                -x * l * Cb / e2 + l * Sa * Sb + z * l * Ca * Sb / e2,
                -x / e2,
                1,
                -z / e2,
            ],
            [
                y * l * Ca * Cb / e3 - l * Sa * Cb,
                -x * l * Cb / e3 - y * l * Sa * Sb / e3 - l * Ca * Sb,
                -x / e3,
                -y / e3,
                1,
            ],
        ]
    )


@pytest.mark.parametrize("kin", [DEFAULT, SMALL], ids=["default", "small"])
def test_jacobian_equals_the_papers_printed_matrix(kin):
    poses = np.vstack([[_pose_si(t, ab) for t, ab, *_ in VECTORS_DEFAULT], random_poses(kin, 200, seed=6)])
    if kin is SMALL:  # the default vectors lie outside the small machine's reach
        poses = poses[len(VECTORS_DEFAULT) :]
    J = kin.jacobian_inverse(poses)
    for n, pose in enumerate(poses):
        np.testing.assert_allclose(J[n], paper_matrix(kin, pose), rtol=1e-13, atol=1e-14, err_msg=f"pose {n}")


def test_printed_matrix_with_tip_coordinates_is_wrong():
    """The erratum matters: reading x, y, z as the tip breaks the match (so the test above can fail)."""
    pose = _pose_si((-100, 50, -150), (-30, 40))

    J = DEFAULT.jacobian_inverse(pose)[0]
    tip_reading = paper_matrix(Kinematics(L_DEFAULT, 0.0), pose)  # l = 0: c == tip in the formulas
    assert np.abs(J[2:, 2:] - tip_reading[2:, 2:]).max() > 1e-2


# --- reachability: reported per sample, no NaN leaks -------------------------------------------
def _mixed_batch():
    poses = random_poses(DEFAULT, 10_000, seed=7)
    bad = np.array([3, 4096, 5000, 9999])  # across blocks of joint_motion
    # wrist centre with c_x^2 + c_y^2 > L^2: leg 3 cannot close (negative square-root argument)
    poses[bad] = tip_of(DEFAULT, [[0.6, 0.6, 0.0]] * bad.size, np.zeros(bad.size), np.zeros(bad.size))
    poses[5000, 0] = np.nan  # a NaN coordinate is out of reach too, never a NaN joint
    return poses, bad


def test_solve_inverse_flags_unreachable_samples():
    poses, bad = _mixed_batch()
    sol = DEFAULT.solve_inverse(poses)
    np.testing.assert_array_equal(np.flatnonzero(~sol.reachable), bad)
    assert np.all(np.isnan(sol.q[bad])) and np.all(np.isnan(sol.leg_margin[bad]))
    good = np.setdiff1d(np.arange(len(poses)), bad)
    assert np.all(np.isfinite(sol.q[good])) and np.all(np.isfinite(sol.leg_margin[good]))


def test_inverse_raises_with_the_indices():
    poses, bad = _mixed_batch()
    with pytest.raises(UnreachableError) as e:
        DEFAULT.inverse(poses)
    np.testing.assert_array_equal(e.value.indices, bad)
    assert "first at sample 3" in str(e.value)
    assert isinstance(e.value, ValueError)


@pytest.mark.parametrize("method", ["joint_motion", "jacobian_inverse"])
def test_rate_models_raise_with_the_indices(method):
    poses, bad = _mixed_batch()
    with pytest.raises(UnreachableError) as e:
        getattr(DEFAULT, method)(poses)
    np.testing.assert_array_equal(e.value.indices, bad)


def test_jacobian_derivative_raises_with_the_indices():
    poses, bad = _mixed_batch()
    with pytest.raises(UnreachableError) as e:
        DEFAULT.jacobian_inverse_dot(poses, np.ones_like(poses))
    np.testing.assert_array_equal(e.value.indices, bad)


def test_forward_raises_where_the_legs_cannot_close():
    L = L_DEFAULT
    q = np.array([[0, 0, L, L, L], [0, 0, 1.5, 1.5, 1.5], [0.1, 0.2, 0.7, 0.8, 0.9], [0, 0, np.nan, L, L]])
    with pytest.raises(UnreachableError) as e:
        DEFAULT.forward(q)
    np.testing.assert_array_equal(e.value.indices, [1, 3])


def test_forward_never_returns_nan():
    """A non-finite wrist angle is reported like a leg that cannot close, not passed on as NaN."""
    L = L_DEFAULT
    q = np.array([[0, 0, L, L, L], [np.nan, 0, L, L, L], [0, np.inf, L, L, L]])
    with pytest.raises(UnreachableError) as e:
        DEFAULT.forward(q)
    np.testing.assert_array_equal(e.value.indices, [1, 2])


def test_no_nan_in_outputs_over_the_workspace():
    poses, v, acc = _random_motion(DEFAULT, 20_000, seed=8)
    m = DEFAULT.joint_motion(poses, v, acc)
    for arr in (m.q, m.qdot, m.qddot, DEFAULT.jacobian_inverse(poses), DEFAULT.jacobian_inverse_dot(poses, v)):
        assert np.all(np.isfinite(arr))
