"""Every sample computed once: the table is written from the planner's final check of each law.

The check of a stretch's accepted law keeps its sampled motion (poses, rates, joints) up to a
bound, and the emission writes those; what is beyond the bound is computed again by the same
function in the same blocks. So the table must not depend on the bound: with nothing kept (every
sample computed again), one block kept, or everything kept, the tables are equal bit for bit, on
whole runs, windowed runs (``window_rows``), repaired laws and the paper's time-scaled laws. And
while emitting, no sample goes through the inverse models again when all were kept.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from orthoglide_cam.gcode import read_program
from orthoglide_cam.kinematics import Kinematics
from orthoglide_cam.machine import default_machine
from orthoglide_cam.planning import checks as pchecks
from orthoglide_cam.planning import windows
from orthoglide_cam.run import Settings
from orthoglide_cam.run import pipeline as P
from orthoglide_cam.table import JOINTS, POSE

MACHINE = default_machine()


def sample(name: str) -> str:
    return str(resources.files("orthoglide_cam").joinpath(f"samples/{name}"))


def set_keep(monkeypatch, keep_max: int) -> None:
    """The planner's keep bound (whole stretches: keep_max; window segments: half of it each)."""
    monkeypatch.setattr(pchecks.check_samples, "__defaults__", (True, keep_max))
    monkeypatch.setattr(windows, "KEEP_SAMPLES", 2 * keep_max)


def table(path: str, settings: Settings = Settings(), **tuning):
    """The run's table (n, 32) and the planned segments' (repairs, gamma, samples kept?)."""
    parts, seen = [], []
    orig = P.Pipeline._emit_planned

    def record(self, ps, kin):
        seen.append((ps.repairs, ps.gamma, ps.samples is not None))
        return orig(self, ps, kin)

    prog = read_program(path, start_pose=MACHINE.home_pose)
    P.Pipeline._emit_planned = record
    try:
        res = P.Pipeline(prog, MACHINE, settings, sink=lambda t: parts.append(t.data.copy()), **tuning).run()
    finally:
        P.Pipeline._emit_planned = orig
    rows = np.concatenate(parts)
    assert rows.shape[0] == res.summary.samples
    return rows, seen, res.summary


#: windows longer than the finishing sample's runs: each planned whole
WHOLE = {"window_rows": 4096}

CASES = [
    ("finishing_5axis.ngc", Settings(), WHOLE),  # whole runs, 120,605 samples (two blocks and more)
    ("finishing_5axis.ngc", Settings(), {"window_rows": 64}),  # windowed, one segment repaired
    ("paper_linear.ngc", Settings(planner="paper"), {}),
    ("pocket.ngc", Settings(), {"window_rows": 256}),
]


def test_the_table_is_the_motion_at_the_controller_clock():
    """Independently of the planner's blocks: the time column is the controller's clock k / rate
    (to an ulp of the time: the check works in local times from each stretch's start), the poses
    are those of the law, and the joints those of the inverse models (to 1e-12 m or rad)."""
    rows, _, _ = table(sample("paper_circle.ngc"))
    rate = MACHINE.rate_hz
    k = np.arange(rows.shape[0])
    assert np.allclose(rows[:, 0], k / rate, rtol=0, atol=1e-12)
    kin = Kinematics(MACHINE.leg_length_m, MACHINE.tool_length_m)
    q = kin.solve_inverse(rows[:, POSE:POSE + 5]).q
    assert np.allclose(rows[:, JOINTS:JOINTS + 5], q, rtol=0, atol=1e-12)


def kept(n: int, keep_max: int) -> int:
    """Samples a check keeps of n: its first whole blocks of CHECK_BLOCK, while within keep_max
    (by hand: n = 100,000, keep 65,536 -> the first block, 65,536; keep 32,768 -> none; n =
    20,000, keep 32,768 -> all)."""
    k = 0
    for a in range(0, n, pchecks.CHECK_BLOCK):
        b = min(pchecks.CHECK_BLOCK, n - a)
        if b > keep_max - k:
            break
        k += b
    return k


def test_kept_by_hand():
    assert kept(100_000, 65_536) == 65_536 and kept(100_000, 32_768) == 0 and kept(20_000, 32_768) == 20_000


class Counter:
    """Rows through the inverse models while the planned segments are emitted."""

    def __init__(self, monkeypatch):
        self.emitting = False
        self.rows = {"joint_motion": 0, "solve_inverse": 0}
        self.checked = 0  # samples of the final checks (each segment's accepted law)
        for name in self.rows:
            orig = getattr(Kinematics, name)

            def wrapped(kin, pose, *a, _orig=orig, _name=name, **kw):
                if self.emitting:
                    self.rows[_name] += np.atleast_2d(pose).shape[0]
                return _orig(kin, pose, *a, **kw)

            monkeypatch.setattr(Kinematics, name, wrapped)
        orig_emit = P.Pipeline._emit_planned

        def emit(pipe, ps, kin):
            self.emitting = True
            try:
                return orig_emit(pipe, ps, kin)
            finally:
                self.emitting = False

        monkeypatch.setattr(P.Pipeline, "_emit_planned", emit)


#: the finishing sample's runs of test_each_sample_is_projected_once (rows, segments, summary), by
#: (tuning, keep bound: None for the default), which test_table_does_not_depend_on_what_the_check_kept
#: (below it, in the same xdist group) compares instead of running them again
_SHARED: dict = {}


def _shared(name, settings, tuning, keep_max):
    if name == "finishing_5axis.ngc" and settings == Settings():
        return _SHARED.get((tuple(sorted(tuning.items())), keep_max))
    return None


@pytest.mark.xdist_group("one_pass_finishing")
@pytest.mark.parametrize("tuning", [WHOLE, {"window_rows": 64}])
def test_each_sample_is_projected_once(monkeypatch, tuning):
    """All kept: emitting the planned segments projects no sample again (every projection of a
    written sample was the check's). Keeping one block of 65,536 per stretch, the emission
    projects exactly the samples beyond it, once each."""
    c = Counter(monkeypatch)
    rows, seen, s = table(sample("finishing_5axis.ngc"), **tuning)
    assert c.rows == {"joint_motion": 0, "solve_inverse": 0}
    key = tuple(sorted(tuning.items()))
    _SHARED[key, None] = rows, seen, s
    # one block per stretch: the two runs of the whole-run case have 120,605 samples in all, less
    # the rests' few; a window's segment has fewer than a block, so nothing is projected again
    windowed = tuning != WHOLE
    set_keep(monkeypatch, pchecks.CHECK_BLOCK // (2 if windowed else 1))
    sizes = []
    orig = pchecks.sample_times

    def times(t0, duration, rate_hz):
        t = orig(t0, duration, rate_hz)
        if c.emitting:
            sizes.append(t.size)
        return t

    monkeypatch.setattr(pchecks, "sample_times", times)
    rows2, seen2, s2 = table(sample("finishing_5axis.ngc"), **tuning)
    assert rows2.tobytes() == rows.tobytes()
    keep = pchecks.CHECK_BLOCK // (2 if windowed else 1)
    _SHARED[key, keep] = rows2, seen2, s2
    beyond = sum(n - kept(n, keep) for n in sizes)
    assert c.rows["joint_motion"] == beyond
    assert c.rows["solve_inverse"] == 0
    if not windowed:
        assert beyond > 0  # the case does compute some samples again


#: The keep bounds compared with everything kept: nothing kept, one block kept (the rest computed
#: again). The finishing sample planned whole with nothing kept (a third run of its 120,605
#: samples, 2 s) is in the slow tier: the fast one has its one block kept (test_each_sample_is_
#: projected_once's run), and nothing kept on the windowed runs, the paper's whole runs and the pocket.
KEEPS = [pytest.param(*c, (0, pchecks.CHECK_BLOCK), id=f"{c[0]}-{c[1].planner}-{c[2]}") for c in CASES[1:]] + [
    pytest.param(*CASES[0], (pchecks.CHECK_BLOCK,), id=f"{CASES[0][0]}-{CASES[0][1].planner}-{CASES[0][2]}"),
    pytest.param(*CASES[0], (0,), id=f"{CASES[0][0]}-{CASES[0][1].planner}-{CASES[0][2]}-nothing-kept",
                 marks=pytest.mark.slow)]


@pytest.mark.xdist_group("one_pass_finishing")  # after test_each_sample_is_projected_once: its runs
@pytest.mark.parametrize("name,settings,tuning,keeps", KEEPS)
def test_table_does_not_depend_on_what_the_check_kept(monkeypatch, name, settings, tuning, keeps):
    ref, seen, s_ref = _shared(name, settings, tuning, None) or table(sample(name), settings, **tuning)
    assert all(kept for _, _, kept in seen)  # every law was checked with the joints
    if tuning.get("window_rows") == 64:
        assert any(rep > 0 for rep, _, _ in seen)  # a repaired law is among them
    for keep_max in keeps:
        set_keep(monkeypatch, keep_max)
        got, _, s_got = _shared(name, settings, tuning, keep_max) or table(sample(name), settings, **tuning)
        assert got.shape == ref.shape
        assert got.tobytes() == ref.tobytes()  # bit for bit
        assert s_got == s_ref


def test_kept_blocks_are_released_once_written(monkeypatch):
    """checked_blocks hands out the kept blocks themselves (no copy, no recomputation), empties
    the stretch's list as it goes, and computes the rest in blocks of CHECK_BLOCK."""
    prog = read_program(sample("finishing_5axis.ngc"), start_pose=MACHINE.home_pose)
    seen = []

    def capture(self, ps, kin):
        if ps.samples is not None and not seen and ps.duration * self.rate > pchecks.CHECK_BLOCK + 1:
            kept = ps.samples
            ids = [id(b) for b in kept]
            out = list(pchecks.checked_blocks(ps, self.t0, self.rate, kin))
            assert ps.samples is None and kept == []  # released
            seen.append((ids, [id(b) for b in out[:len(ids)]], [b[0].size for b in out]))
            return None
        return orig(self, ps, kin)

    orig = P.Pipeline._emit_planned
    set_keep(monkeypatch, pchecks.CHECK_BLOCK)
    monkeypatch.setattr(P.Pipeline, "_emit_planned", capture)
    P.Pipeline(prog, MACHINE, Settings(), **WHOLE).run()  # (segments longer than a block)
    ids, first, sizes = seen[0]
    assert len(ids) == 1 and ids == first and len(sizes) >= 2
    assert all(n == pchecks.CHECK_BLOCK for n in sizes[:-1]) and 0 < sizes[-1] <= pchecks.CHECK_BLOCK
