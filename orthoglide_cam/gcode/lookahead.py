"""The look-ahead and smoothing switches of Fanuc and Haas controls, which their posts write in a
program's first lines: read as what they are, switches of the controller's own planner that
move nothing, and passed over with a warning (this tool's planner looks ahead over whole runs
and keeps the machine's limits whatever the program asks of a controller).

Each is recognised only alone on its block (an N word beside it allowed) and only in the form
the control's manual gives, so that LinuxCNC's codes of the same numbers keep their meaning:
``G05.1 X.. Y.. I.. J..`` is LinuxCNC's quadratic spline, refused as before; ``G05.1 Q1`` is
Fanuc's AI contour control.

- ``G05.1 Q1`` / ``G05.1 Q0`` (an R1 to R10 precision level allowed): Fanuc's AI contour control
  (AICC, AI advanced preview control) on / off;
- ``G05 P10000`` / ``G05 P0``: Fanuc's high-precision contour control (HPCC) on / off (other P
  values of G05 run a binary high-speed machining cycle, which moves the machine: refused);
- ``G08 P1`` / ``G08 P0``: Fanuc's advanced preview control (look-ahead) on / off;
- ``G187``, ``G187 P1`` to ``P3`` (rough, medium, finish), with an optional corner tolerance
  ``E`` (program units): Haas's smoothness setting.
"""

from __future__ import annotations

from collections.abc import Sequence

from .codes import gcode10
from .lexer import Word

__all__ = ["controller_switch"]

#: code x10 -> (the switch's name, {letter: the values it may take (None: any number)}, the
#: letters it needs)
_SWITCHES: dict[int, tuple[str, dict[str, frozenset | None], frozenset]] = {
    51: ("Fanuc's AI contour control", {"Q": frozenset({0.0, 1.0}), "R": frozenset(map(float, range(1, 11)))},
         frozenset("Q")),
    50: ("Fanuc's high-precision contour control (HPCC)", {"P": frozenset({0.0, 10000.0})}, frozenset("P")),
    80: ("Fanuc's advanced preview control", {"P": frozenset({0.0, 1.0})}, frozenset("P")),
    1870: ("Haas's smoothness setting", {"P": frozenset({1.0, 2.0, 3.0}), "E": None}, frozenset()),
}


def controller_switch(words: Sequence[Word], line: int) -> str | None:
    """The warning for a block that is one of the controls' look-ahead or smoothing switches
    (module docstring), or None for any other block (read as usual)."""
    rest = words[1:] if words and words[0].letter == "N" else words
    if not rest or rest[0].letter != "G" or not 5.0 <= rest[0].value <= 187.0:  # (most blocks: at once)
        return None
    code = gcode10(rest[0].value)
    if code not in _SWITCHES or any(w.letter in "GN" for w in rest[1:]):
        return None
    name, allowed, needed = _SWITCHES[code]
    letters = [w.letter for w in rest[1:]]
    if len(set(letters)) != len(letters) or not needed <= set(letters):
        return None
    for w in rest[1:]:
        values = allowed.get(w.letter, frozenset())
        if not (w.value in values if values is not None else 0.0 <= w.value < float("inf")):
            return None
    text = " ".join(w.text for w in rest)
    return (f"line {line}: '{text}', {name}, switches the controller's own path smoothing: passed over "
            "(this tool's corner blends and time law keep the machine's limits)")
