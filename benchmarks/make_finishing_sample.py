"""Write orthoglide_cam/samples/finishing_5axis.ngc: a 5-axis finishing program on a freeform patch.

Deterministic (no randomness): running it again gives the same bytes, which a test checks.

The surface, in the machine frame [mm] (program zero = machine zero, as in the paper):

    z(x, y) = Z0 + BUMP sin(2 pi (x - X0) / 90) cos(2 pi (y - Y0) / 120) + RIDGE cos(2 pi (x - X0 + y - Y0) / 150)

over x in [X0, X0 + 120], y in [Y0, Y0 + 90]: two smooth bumps and a ridge, slopes up to
about 22 deg. A ball-end tool follows zig-zag passes along x, 3 mm apart in y; along a pass the
step is chosen like a CAM chordal tolerance (0.002 mm) and clipped to [0.5, 2] mm; the step-over
between passes follows the surface in two 1.5 mm segments. The tool axis
is the surface normal, so the orientation changes smoothly along each pass: with the machine's
tool axis u = [-sin b, sin a cos b, -cos a cos b] pointing from the wrist to the tip, u = -n
gives b = asin(n_x), a = atan2(-n_y, n_z). Each tilt is capped at 25 deg.

    .venv/bin/python benchmarks/make_finishing_sample.py [OUT]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "orthoglide_cam" / "samples" / "finishing_5axis.ngc"
X0, Y0, Z0 = -90.0, -70.0, -110.0  # corner of the patch and mean height [mm]
LX, LY = 120.0, 90.0  # patch size [mm]
BUMP, RIDGE = 4.5, 2.5  # amplitudes [mm]
STEP_OVER = 3.0  # between passes [mm]
CHORD_TOL = 0.002  # chordal deviation that sets the step along a pass [mm]
STEP_MIN, STEP_MAX = 0.5, 2.0  # segment length limits [mm]
MAX_TILT_DEG = 25.0
FEED, PLUNGE_FEED = 3000, 800  # mm/min
SAFE_Z = -80.0


def surface(x, y):
    """Height z [mm] and its partial derivatives (dz/dx, dz/dy, d2z/dx2) at (x, y) [mm]."""
    kx, ky, kd = 2 * math.pi / 90, 2 * math.pi / 120, 2 * math.pi / 150
    u, v = x - X0, y - Y0
    z = Z0 + BUMP * np.sin(kx * u) * np.cos(ky * v) + RIDGE * np.cos(kd * (u + v))
    zx = BUMP * kx * np.cos(kx * u) * np.cos(ky * v) - RIDGE * kd * np.sin(kd * (u + v))
    zy = -BUMP * ky * np.sin(kx * u) * np.sin(ky * v) - RIDGE * kd * np.sin(kd * (u + v))
    zxx = -BUMP * kx**2 * np.sin(kx * u) * np.cos(ky * v) - RIDGE * kd**2 * np.cos(kd * (u + v))
    return z, zx, zy, zxx


def orientation(zx, zy):
    """Tool orientation (a, b) [deg] along the surface normal, tilt capped at MAX_TILT_DEG."""
    n = np.stack([-zx, -zy, np.ones_like(zx)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    b = np.degrees(np.arcsin(n[..., 0]))
    a = np.degrees(np.arctan2(-n[..., 1], n[..., 2]))
    return np.clip(a, -MAX_TILT_DEG, MAX_TILT_DEG), np.clip(b, -MAX_TILT_DEG, MAX_TILT_DEG)


def pass_points(y: float) -> np.ndarray:
    """x values [mm] of one pass at height y: chordal steps, clipped to [STEP_MIN, STEP_MAX]."""
    xs = [X0]
    while xs[-1] < X0 + LX:
        _, zx, _, zxx = surface(xs[-1], y)
        curvature = abs(zxx) / (1 + zx * zx) ** 1.5
        step = math.sqrt(8 * CHORD_TOL / curvature) if curvature > 0 else STEP_MAX
        step = min(max(step, STEP_MIN), STEP_MAX)
        dx = step / math.sqrt(1 + zx * zx)  # 3D step -> x step, then one secant correction
        chord = math.hypot(dx, surface(xs[-1] + dx, y)[0] - surface(xs[-1], y)[0])
        xs.append(min(xs[-1] + dx * step / chord, X0 + LX))
    if len(xs) > 2 and xs[-1] - xs[-2] < STEP_MIN:  # a short last step: merge, split if long
        del xs[-2]
        if xs[-1] - xs[-2] > STEP_MAX:
            xs.insert(-1, 0.5 * (xs[-1] + xs[-2]))
    return np.array(xs)


def num(v: float) -> str:
    """A coordinate as CAM posts write it: 3 decimals, no negative zero."""
    s = f"{v:.3f}"
    return "0.000" if s == "-0.000" else s


def program() -> str:
    lines = [
        "%",
        "(finishing_5axis.ngc: a realistic 5-axis finishing program for the Orthoglide 5-axis.)",
        "(Written by benchmarks/make_finishing_sample.py, deterministic; do not edit by hand.)",
        f"(Surface: a freeform patch, x {X0:g}..{X0 + LX:g} mm, y {Y0:g}..{Y0 + LY:g} mm,)",
        f"(z about {Z0:g} mm, two bumps and a ridge, slopes up to about 22 deg.)",
        f"(Zig-zag passes along x, {STEP_OVER:g} mm apart; steps from a {CHORD_TOL:g} mm chordal tolerance,)",
        f"(clipped to {STEP_MIN:g}..{STEP_MAX:g} mm; step-over along the surface in two segments.)",
        "(Tool axis along the surface normal, tilt within)",
        f"(+-{MAX_TILT_DEG:g} deg: A and B change smoothly along every pass.)",
        "(Ball-end tool T1. Machine frame = program frame; the wrist centre stays inside the)",
        "(default workspace cube with more than 20 mm margin.)",
        "G21 G90 G94 G17",
        "G64 P0.01 (blend within 0.01 mm)",
        "T1 M06",
        "S18000 M03",
        "M08",
    ]
    ys = np.arange(Y0, Y0 + LY + 1e-9, STEP_OVER)
    first = True
    for k, y in enumerate(ys):
        xs = pass_points(float(y))
        if k % 2:
            xs = xs[::-1]
        z, zx, zy, _ = surface(xs, np.full_like(xs, y))
        a, b = orientation(zx, zy)
        if first:
            lines.append(f"G00 X{num(xs[0])} Y{num(y)} Z{num(SAFE_Z)} A{num(a[0])} B{num(b[0])} (approach)")
            lines.append(f"G01 Z{num(z[0])} F{PLUNGE_FEED}")
            lines.append(f"F{FEED}")
            first = False
        else:
            lines.append(f"(pass {k + 1})")
            ym = y - 0.5 * STEP_OVER  # step-over: two segments on the surface
            zm, zxm, zym, _ = surface(xs[0], ym)
            am, bm = orientation(zxm, zym)
            lines.append(f"G01 Y{num(ym)} Z{num(zm)} A{num(am)} B{num(bm)}")
            lines.append(f"Y{num(y)} Z{num(z[0])} A{num(a[0])} B{num(b[0])}")
        for x, zz, aa, bb in zip(xs[1:], z[1:], a[1:], b[1:]):
            lines.append(f"X{num(x)} Z{num(zz)} A{num(aa)} B{num(bb)}")
    lines += [
        f"G00 Z{num(SAFE_Z)} (retract)",
        "M09",
        "M05",
        "G00 X0 Y0 Z-72.000 A0 B0 (home)",
        "M30",
        "%",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else OUT
    out.write_text(program())
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
