"""The progress bar: silent unless on a terminal and slow, throttled, with rate and ETA."""

from __future__ import annotations

import io

from orthoglide_cam.cli.progress import MAX_REDRAWS_PER_S, SHOW_AFTER_S, Progress


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def make(total=1000, **kw):
    stream, clock = FakeTTY(), Clock()
    return Progress(total, "part", stream=stream, clock=clock, **kw), stream, clock


def test_quick_work_prints_nothing():
    p, s, c = make()
    for _ in range(100):
        c.t += 0.01  # 1 s in all, below the threshold
        p.update(10)
    p.close()
    assert s.getvalue() == "" and p.n == 1000 and not p.shown


def test_slow_work_shows_a_bar_with_rate_and_eta():
    p, s, c = make(unit="rows")
    c.t += SHOW_AFTER_S + 0.5
    p.update(500)
    out = s.getvalue()
    assert out.startswith("\rpart [") and " 50%" in out and "rows/s" in out and "ETA 0:02" in out
    p.close()
    assert s.getvalue().endswith("\n") and "100%" not in out


def test_redraws_are_throttled():
    p, s, c = make()
    c.t += SHOW_AFTER_S
    for _ in range(1000):  # 1000 updates within one second
        c.t += 0.001
        p.update(1)
    assert 1 <= s.getvalue().count("\r") <= MAX_REDRAWS_PER_S + 1


def test_not_a_terminal_or_quiet_prints_nothing():
    for kw in ({"stream": io.StringIO()}, {"stream": FakeTTY(), "quiet": True}, {"stream": FakeTTY(), "enabled": False}):
        clock = Clock()
        with Progress(10, "x", clock=clock, **kw) as p:
            clock.t += 10
            p.update(5)
        assert kw["stream"].getvalue() == ""


def test_update_to_and_context_manager():
    p, s, c = make(total=10)
    with p:
        c.t += 5
        p.update_to(4)
        p.update_to(3)  # never backwards
        assert p.n == 4
    assert p.closed and s.getvalue().endswith("\n")


def test_unknown_total_and_broken_stream():
    class Broken(FakeTTY):
        def write(self, _):
            raise OSError("EPIPE")

    clock = Clock()
    p = Progress(0, "", stream=Broken(), clock=clock)
    clock.t += 5
    p.update(3)  # must not raise
    p.close()
    assert not p.enabled
