"""The quintic's lengths without evaluating the path (``paper._line_lengths``): on a path of one
line, the floats of the 65-point trapezoids and curvature (``paper._sampled_lengths``), so the
same quintic to the bit as the law computed as it was (:func:`reference_rest_law`)."""

from __future__ import annotations

from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

import orthoglide_cam as oc
from orthoglide_cam.limits import Limits
from orthoglide_cam.path import PrimKind, StretchKind
from orthoglide_cam.planning import paper
from orthoglide_cam.planning.paper import paper_rest_law
from orthoglide_cam.run import build_stretches


def reference_rest_law(stretch, lim, curvature=True):
    """paper_rest_law as it was: its lengths from the path evaluated at 65 points whatever it is
    (``paper._sampled_lengths``, the one-line shortcut switched off)."""
    shortcut = paper._line_lengths
    paper._line_lengths = lambda path: None
    try:
        return paper_rest_law(stretch, lim, curvature)
    finally:
        paper._line_lengths = shortcut


def _rests(stretches):
    return [s for feed in (300.0, 3000.0, 20000.0) for s in stretches(12, feed_mm_min=feed, exact_stop=True)
            if s.kind == StretchKind.REST and s.path is not None]


def _random_lines(rests, rng, n):
    """n one-line stretches like ``rests``' with random directions (some with no tip motion or no
    rotation, scales over decades), starts along u and lengths."""
    ones = [s for s in rests if len(s.path) == 1 and s.path.kind[0] == PrimKind.LINE]
    out = []
    for i in range(n):
        st = ones[i % len(ones)]
        p = st.path
        lines = p.lines_p.copy()
        d = rng.standard_normal(5) * 10.0 ** rng.uniform(-4.0, 1.0, 5)
        if i % 7 == 3:
            d[:3] = 0.0
        elif i % 7 == 5:
            d[3:] = 0.0
        lines[p.ref[0], 1] = d
        lines[p.ref[0], 2, 3] = 0.0  # (orientation linear in alpha, beta)
        u0 = rng.uniform(0.0, 3.0) * (i % 3 > 0)
        length = 10.0 ** rng.uniform(-6.0, 0.0)
        out.append(replace(st, path=replace(p, lines_p=lines, u0=np.array([u0, u0 + length])), rapid=bool(i % 2)))
    return out


def _same(a, b):
    return a.tf == b.tf and a.length == b.length and a.start == b.start


@pytest.mark.parametrize("jerk_limited", [True, False])
def test_one_line_gives_the_sampled_floats(machine, stretches, jerk_limited):
    lim = Limits.from_machine(machine, jerk_limited=jerk_limited)
    rests = _rests(stretches)
    moves = rests + _random_lines(rests, np.random.default_rng(16), 1000)
    lines = 0
    for st in moves:
        fast = paper._line_lengths(st.path)
        if fast is not None:
            lines += 1
            assert fast == paper._sampled_lengths(st.path)
        for curvature in (True, False):
            assert _same(paper_rest_law(st, lim, curvature), reference_rest_law(st, lim, curvature))
    assert lines >= 1000


def test_the_sample_programs_rest_moves_keep_their_quintic(machine):
    lim = Limits.from_machine(machine)
    folder = resources.files("orthoglide_cam").joinpath("samples")
    count = 0
    for f in sorted(str(p) for p in folder.iterdir() if str(p).endswith(".ngc")):
        sts = build_stretches(oc.read(f), machine, oc.Settings(approach=False))
        for st in sts:
            if st.kind == StretchKind.REST and st.path is not None:
                count += 1
                assert _same(paper_rest_law(st, lim), reference_rest_law(st, lim))
    assert count >= 5


def test_other_paths_are_sampled(stretches, run_stretch):
    """A great circle (the orientation's rate varies along it) and a path of several primitives
    are left to the sampled lengths."""
    st = next(s for s in _rests(stretches) if len(s.path) == 1 and s.path.kind[0] == PrimKind.LINE)
    lines = st.path.lines_p.copy()
    lines[st.path.ref[0], 2, 3] = 0.3
    assert paper._line_lengths(replace(st.path, lines_p=lines)) is None
    assert paper._line_lengths(run_stretch(20).path) is None
    assert paper._line_lengths(st.path) is not None
