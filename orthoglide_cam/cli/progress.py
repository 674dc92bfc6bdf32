"""A small progress bar on stderr, for runs long enough to need one.

It draws nothing at all unless the stream is a terminal and the work has already taken
:data:`SHOW_AFTER_S`; then it redraws at most :data:`MAX_REDRAWS_PER_S` times a second, with the
rate and the time left. No dependencies.

>>> import io
>>> with Progress(100, "part", stream=io.StringIO()) as p:  # not a terminal: silent
...     p.update(100)
>>> p.n
100
"""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Callable, Iterator, TextIO

__all__ = ["Progress", "share_bar", "SHOW_AFTER_S", "MAX_REDRAWS_PER_S"]

#: Work that ends sooner than this shows no bar at all [s].
SHOW_AFTER_S = 1.5
#: Redraws per second at most (a terminal write per update would slow the work down).
MAX_REDRAWS_PER_S = 10.0
#: Width of the bar itself, in characters.
BAR_WIDTH = 24


def _fmt_duration(s: float) -> str:
    s = max(0, int(round(s)))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def _fmt_rate(r: float) -> str:
    for div, suf in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if r >= div:
            return f"{r / div:.1f}{suf}"
    return f"{r:.1f}"


class Progress:
    """Progress of ``total`` units of work, shown on ``stream`` (default stderr) as ``label``.

    ``enabled=None`` shows the bar only if the stream is a terminal; ``quiet=True`` never shows
    it. Call :meth:`update` with each step's size (or :meth:`update_to` with the count done) and
    :meth:`close` at the end (or use it as a context manager). ``unit`` names the units in the
    rate ("rows" gives "12.3k rows/s"); empty shows no rate.
    """

    def __init__(self, total: float, label: str = "", *, enabled: bool | None = None, quiet: bool = False,
                 unit: str = "", stream: TextIO | None = None,
                 show_after_s: float = SHOW_AFTER_S, clock: Callable[[], float] = time.monotonic):
        self.total = float(total) if total else 0.0
        self.label = label
        self.unit = unit
        self.n = 0
        self._stream = stream if stream is not None else sys.stderr
        if quiet:
            enabled = False
        elif enabled is None:
            isatty = getattr(self._stream, "isatty", None)
            try:
                enabled = bool(isatty and isatty())
            except (ValueError, OSError):  # closed stream
                enabled = False
        self.enabled = enabled
        self._clock = clock
        self._show_after = show_after_s
        self._t0 = clock()
        self._last_draw: float | None = None
        self._width = 0
        self.closed = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def shown(self) -> bool:
        """Whether anything has been drawn."""
        return self._last_draw is not None

    def update(self, n: float = 1) -> None:
        """Count ``n`` more units done; redraw if it is time to."""
        self.n += n
        if not self.enabled or self.closed:
            return
        now = self._clock()
        if now - self._t0 < self._show_after:
            return
        if self._last_draw is not None and now - self._last_draw < 1.0 / MAX_REDRAWS_PER_S:
            return
        self._draw(now)

    def update_to(self, n: float) -> None:
        """Set the count done to ``n`` (never backwards)."""
        if n > self.n:
            self.update(n - self.n)

    def _line(self, now: float) -> str:
        elapsed = max(now - self._t0, 1e-9)
        rate = self.n / elapsed
        parts = [self.label] if self.label else []
        if self.total > 0:
            frac = min(max(self.n / self.total, 0.0), 1.0)
            filled = int(round(frac * BAR_WIDTH))
            parts.append("[" + "#" * filled + "-" * (BAR_WIDTH - filled) + f"] {100 * frac:3.0f}%")
        if self.unit:
            parts.append(f"{_fmt_rate(rate)} {self.unit}/s")
        parts.append(_fmt_duration(elapsed))
        if self.total > 0 and 0 < self.n < self.total and rate > 0:
            parts.append(f"ETA {_fmt_duration((self.total - self.n) / rate)}")
        return " ".join(parts)

    def _draw(self, now: float) -> None:
        line = self._line(now)
        pad = " " * max(0, self._width - len(line))
        try:
            self._stream.write("\r" + line + pad)
            self._stream.flush()
        except (ValueError, OSError):  # closed or broken stream: give up quietly
            self.enabled = False
            return
        self._width = len(line)
        self._last_draw = now

    def close(self) -> None:
        """Finish: if a bar was drawn, draw it one last time and end its line."""
        if self.closed:
            return
        self.closed = True
        if self.enabled and self.shown:
            self._draw(self._clock())
            try:
                self._stream.write("\n")
                self._stream.flush()
            except (ValueError, OSError):
                pass


@contextlib.contextmanager
def share_bar(label: str, enabled: bool = True) -> Iterator[Callable[[float], None] | None]:
    """A bar for work reported as the share done (0 to 1), as the core's ``progress`` callbacks
    give it; yields the callback (None when not ``enabled``) and closes the bar at the end."""
    if not enabled:
        yield None
        return
    bar = Progress(1000, label)
    try:
        yield lambda share: bar.update_to(int(share * 1000))
    finally:
        bar.close()
