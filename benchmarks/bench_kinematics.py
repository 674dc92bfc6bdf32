"""Benchmark: inverse geometric model + joint rates + joint accelerations, per sample.

Times, in one run and on the same random tip motions (wrist centre in the default 500 mm cube,
|alpha|, |beta| <= 45 deg, rates of the order of the machine's limits):

1. ``Kinematics.joint_motion``, the package's route (blocks of 4096 rows), at N = 1,000,000;
2. a plain per-sample Python loop of the same maths (``math`` module), on a subset;
3. a straightforward whole-array numpy version of the same maths, without blocking, at N;
4. the explicit matrix route, ``inverse`` + ``jacobian_inverse`` + ``jacobian_inverse_dot`` and
   ``einsum`` for ``qdot = Jinv t`` and ``qddot = Jinv tdot + Jinv_dot t``, for reference.

All four are checked against each other before anything is reported. Each figure is the best of
``--repeat`` runs (the least disturbed by other processes), in nanoseconds per sample.

Run from the repository root:

    .venv/bin/python benchmarks/bench_kinematics.py

Exit status 1 if the package's route misses the floor of 2 million samples per second.
"""

from __future__ import annotations

import os

# One core: the floor is stated per core, and the batched small matrix products of route 4 may
# otherwise spread over BLAS threads. Must be set before numpy is imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from orthoglide_cam.kinematics import Kinematics, to_paper_twist  # noqa: E402
from orthoglide_cam.machine import default_machine  # noqa: E402

#: The issue's floor for route 1, samples per second on one core.
FLOOR_SAMPLES_S = 2_000_000
#: The paper's dSPACE 1103 controller: about 10 us of computation per 1.5 kHz cycle.
PAPER_US_PER_CYCLE = 10.0
PAPER_RATE_HZ = 1500.0


def make_motion(kin: Kinematics, m, n: int, seed: int = 0):
    """n random tip motions: poses, pose rates and pose accelerations, each (n, 5), SI units."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(m.wrist_centre_min_m), np.array(m.wrist_centre_max_m)
    c = rng.uniform(lo, hi, (n, 3))
    a = rng.uniform(*m.alpha_range_rad, n)
    b = rng.uniform(*m.beta_range_rad, n)
    d = np.column_stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)])
    pose = np.column_stack([c - kin.tool_length_m * d, a, b])
    v = rng.normal(size=(n, 5)) * [1.0, 1.0, 1.0, 3.0, 3.0]
    acc = rng.normal(size=(n, 5)) * [12.0, 12.0, 12.0, 270.0, 270.0]
    return pose, v, acc


# --- route 2: a plain per-sample loop -------------------------------------------------------------
def loop_python(kin: Kinematics, pose, v, acc):
    """The maths of docs/kinematics.md, one sample at a time, with the ``math`` module."""
    l, L = kin.tool_length_m, kin.leg_length_m
    L2 = L * L
    sin, cos, sqrt, atan2 = math.sin, math.cos, math.sqrt, math.atan2
    q_out, qd_out, qdd_out = [], [], []
    rows = zip(pose.tolist(), v.tolist(), acc.tolist())
    for (x, y, z, a, b), (xd, yd, zd, ad, bd), (xdd, ydd, zdd, add, bdd) in rows:
        sa, ca, sb, cb = sin(a), cos(a), sin(b), cos(b)
        # wrist centre c = p + l d and its first two time derivatives
        c = (x + l * sb, y - l * sa * cb, z + l * ca * cb)
        cd = (
            xd + l * cb * bd,
            yd + l * (-ca * cb * ad + sa * sb * bd),
            zd + l * (-sa * cb * ad - ca * sb * bd),
        )
        cdd = (
            xdd + l * (cb * bdd - sb * bd * bd),
            ydd + l * (-ca * cb * add + sa * sb * bdd + sa * cb * (ad * ad + bd * bd) + 2 * ca * sb * ad * bd),
            zdd + l * (-sa * cb * add - ca * sb * bdd - ca * cb * (ad * ad + bd * bd) + 2 * sa * sb * ad * bd),
        )
        rho, rhod, rhodd = [0.0] * 3, [0.0] * 3, [0.0] * 3
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            arg = L2 - c[j] * c[j] - c[k] * c[k]
            if not arg > 0.0:
                raise ValueError(f"sample out of reach of leg {i + 1}")
            s = sqrt(arg)  # rho_i - c_i
            sd = -(c[j] * cd[j] + c[k] * cd[k]) / s
            sdd = -(cd[j] * cd[j] + cd[k] * cd[k] + c[j] * cdd[j] + c[k] * cdd[k] + sd * sd) / s
            rho[i], rhod[i], rhodd[i] = c[i] + s, cd[i] + sd, cdd[i] + sdd
        # Agile Eye: theta2 = atan2(n, m), n = sin b, m = cos a cos b
        nn, nd, ndd = sb, cb * bd, cb * bdd - sb * bd * bd
        mm = ca * cb
        md = -sa * cb * ad - ca * sb * bd
        mdd = -ca * cb * (ad * ad + bd * bd) + 2 * sa * sb * ad * bd - sa * cb * add - ca * sb * bdd
        den = nn * nn + mm * mm
        num = mm * nd - nn * md
        numd = mm * ndd - nn * mdd
        dend = 2 * (nn * nd + mm * md)
        q_out.append((a, atan2(nn, mm), *rho))
        qd_out.append((ad, num / den, *rhod))
        qdd_out.append((add, (numd * den - num * dend) / (den * den), *rhodd))
    return np.array(q_out), np.array(qd_out), np.array(qdd_out)


# --- route 3: straightforward whole-array numpy ------------------------------------------------------
def whole_array_numpy(kin: Kinematics, pose, v, acc):
    """The same maths on whole columns at once, no blocking (the obvious numpy translation)."""
    l, L = kin.tool_length_m, kin.leg_length_m
    a, b, ad, bd, add, bdd = pose[:, 3], pose[:, 4], v[:, 3], v[:, 4], acc[:, 3], acc[:, 4]
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    d = np.column_stack([sb, -sa * cb, ca * cb])
    d_a = np.column_stack([np.zeros_like(a), -ca * cb, -sa * cb])
    d_b = np.column_stack([cb, sa * sb, -ca * sb])
    d_aa = np.column_stack([np.zeros_like(a), sa * cb, -ca * cb])
    d_ab = np.column_stack([np.zeros_like(a), ca * sb, sa * sb])
    d_bb = np.column_stack([-sb, sa * cb, -ca * cb])
    ad_, bd_ = ad[:, None], bd[:, None]
    c = pose[:, :3] + l * d
    cd = v[:, :3] + l * (d_a * ad_ + d_b * bd_)
    add_, bdd_ = add[:, None], bdd[:, None]
    cdd = acc[:, :3] + l * (d_a * add_ + d_b * bdd_ + d_aa * ad_**2 + 2 * d_ab * ad_ * bd_ + d_bb * bd_**2)
    cj, ck = np.roll(c, -1, axis=1), np.roll(c, -2, axis=1)  # columns (j, k) for rows i = 0, 1, 2
    cdj, cdk = np.roll(cd, -1, axis=1), np.roll(cd, -2, axis=1)
    cddj, cddk = np.roll(cdd, -1, axis=1), np.roll(cdd, -2, axis=1)
    arg = L * L - cj**2 - ck**2
    if not np.all(arg > 0):
        raise ValueError("samples out of reach")
    s = np.sqrt(arg)
    sd = -(cj * cdj + ck * cdk) / s
    sdd = -(cdj**2 + cdk**2 + cj * cddj + ck * cddk + sd**2) / s
    m, md = ca * cb, -sa * cb * ad - ca * sb * bd
    mdd = -ca * cb * (ad**2 + bd**2) + 2 * sa * sb * ad * bd - sa * cb * add - ca * sb * bdd
    nd, ndd = cb * bd, cb * bdd - sb * bd**2
    den = sb**2 + m**2
    num, numd = m * nd - sb * md, m * ndd - sb * mdd
    dend = 2 * (sb * nd + m * md)
    q = np.column_stack([a, np.arctan2(sb, m), c + s])
    qd = np.column_stack([ad, num / den, cd + sd])
    qdd = np.column_stack([add, (numd * den - num * dend) / den**2, cdd + sdd])
    return q, qd, qdd


# --- route 4: the explicit matrices ------------------------------------------------------------------
def matrix_route(kin: Kinematics, pose, v, acc):
    """q from the IGM; qdot = Jinv t; qddot = Jinv tdot + Jinv_dot t (paper twist order)."""
    t, tdot = to_paper_twist(v), to_paper_twist(acc)
    J = kin.jacobian_inverse(pose)
    Jd = kin.jacobian_inverse_dot(pose, v)
    q = kin.inverse(pose)
    qd = np.einsum("nij,nj->ni", J, t)
    qdd = np.einsum("nij,nj->ni", J, tdot) + np.einsum("nij,nj->ni", Jd, t)
    return q, qd, qdd


def package_route(kin: Kinematics, pose, v, acc):
    r = kin.joint_motion(pose, v, acc)
    return r.q, r.qdot, r.qddot


def package_code_one_block(kin: Kinematics, pose, v, acc):
    """The package's own per-block code applied to all N rows at once: what blocking buys."""
    r = kin._joint_motion(pose, v, acc, 0)
    return r.q, r.qdot, r.qddot


def best_time(fn, repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def max_rel_diff(x, ref) -> float:
    """Largest |x - ref| over the three outputs, relative to each joint column's max |ref|."""
    worst = 0.0
    for a, r in zip(x, ref):
        scale = np.maximum(np.abs(r).max(axis=0), 1e-300)
        worst = max(worst, float((np.abs(a - r) / scale).max()))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="samples for the vectorized routes")
    ap.add_argument("--loop-n", type=int, default=20_000, help="samples for the per-sample Python loop")
    ap.add_argument("--repeat", type=int, default=5, help="runs per route; the best is reported")
    args = ap.parse_args(argv)

    m = default_machine()
    kin = m.kinematics()
    pose, v, acc = make_motion(kin, m, args.n)
    sub = slice(0, min(args.loop_n, args.n))

    routes = [
        ("Kinematics.joint_motion (package, blocks)", package_route, args.n, args.repeat),
        ("package's code as one block of N", package_code_one_block, args.n, args.repeat),
        ("whole-array numpy, no blocking", whole_array_numpy, args.n, args.repeat),
        ("explicit Jinv, Jinv_dot + einsum", matrix_route, args.n, max(1, args.repeat // 2)),
        ("plain Python loop (math), per sample", loop_python, sub.stop, 1 if args.loop_n > 5_000 else args.repeat),
    ]

    # Same results first: every route against the package's, on the loop's subset and on all N.
    ref = package_route(kin, pose, v, acc)
    ref_sub = tuple(r[sub] for r in ref)
    diffs = {}
    for name, fn, n, _ in routes[1:]:
        if n == args.n:
            diffs[name] = max_rel_diff(fn(kin, pose, v, acc), ref)
        else:
            diffs[name] = max_rel_diff(fn(kin, pose[sub], v[sub], acc[sub]), ref_sub)
    if max(diffs.values()) > 1e-12:
        print("routes disagree:", diffs, file=sys.stderr)
        return 2

    print("orthoglide-cam kinematics benchmark: IGM + joint rates + joint accelerations")
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, one thread")
    print(f"N = {args.n:,} samples (Python loop: {sub.stop:,}); best of {args.repeat} runs")
    print()
    print(f"{'route':<42} {'samples':>10} {'ns/sample':>10} {'Msamples/s':>11} {'vs loop':>8} {'max rel diff':>13}")
    results = {}
    for name, fn, n, repeat in routes:
        p, vv, aa = (pose, v, acc) if n == args.n else (pose[sub], v[sub], acc[sub])
        results[name] = best_time(lambda: fn(kin, p, vv, aa), repeat) / n
    loop = results[routes[-1][0]]
    for name, _, n, _ in routes:
        ns = results[name] * 1e9
        diff = "reference" if name not in diffs else f"{diffs[name]:.1e}"
        print(f"{name:<42} {n:>10,} {ns:>10.1f} {1e-6 / results[name]:>11.2f} {loop / results[name]:>7.0f}x {diff:>13}")
    print()
    pkg = results[routes[0][0]]
    rate = 1.0 / pkg
    print(f"context: the paper's controller (dSPACE 1103, 933 MHz PowerPC) took about "
          f"{PAPER_US_PER_CYCLE:.0f} us per {PAPER_RATE_HZ / 1e3:.1f} kHz cycle")
    print(f"         (velocities, direct kinematics and control loop) = {PAPER_US_PER_CYCLE * 1e3:,.0f} ns "
          f"per sample; not the same work, and a real-time target")
    print(f"package route: {pkg * 1e9:.0f} ns per sample; one second of motion at {PAPER_RATE_HZ:.0f} Hz "
          f"({PAPER_RATE_HZ:.0f} samples) in {PAPER_RATE_HZ * pkg * 1e6:.0f} us")
    ok = rate >= FLOOR_SAMPLES_S
    print(f"floor {FLOOR_SAMPLES_S / 1e6:.0f} M samples/s: {'met' if ok else 'MISSED'} ({rate / 1e6:.2f} M samples/s)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
