"""The G and M codes the reader knows: their modal groups, the ones it refuses (with why), and
the words it does not take. G and M codes are handled as ``round(10 * value)``: G91.1 -> 911.
"""

from __future__ import annotations

#: The G codes (x10) that are read, by modal group.
G_GROUP: dict[int, str] = {
    0: "motion", 10: "motion", 20: "motion", 30: "motion", 800: "motion",
    40: "dwell",
    170: "plane", 180: "plane", 190: "plane",
    200: "units", 210: "units",
    400: "cutter", 430: "length", 490: "length",
    540: "coords",
    610: "path", 611: "path", 640: "path",
    900: "distance", 910: "distance", 901: "arc_distance", 911: "arc_distance",
    940: "feed_mode",
    960: "spindle_mode", 970: "spindle_mode",
    980: "retract", 990: "retract",
}
#: The G codes (x10) that are refused, with the message that says why.
G_REFUSED: dict[int, str] = {
    50: "G05 cubic splines are not supported",
    51: "G05.1 quadratic splines are not supported",
    52: "G05.2 NURBS are not supported",
    53: "G05.3 NURBS are not supported",
    70: "lathe diameter mode G07 is not supported",
    80: "lathe radius mode G08 is not supported",
    100: "G10 (setting offsets and tool data) is not supported",
    280: "G28 (return to a stored position) is not supported",
    281: "G28.1 is not supported",
    300: "G30 (return to a stored position) is not supported",
    301: "G30.1 is not supported",
    330: "spindle-synchronized motion G33 is not supported",
    331: "rigid tapping G33.1 is not supported",
    410: "cutter radius compensation (G41) is not supported: post the tool-tip path",
    411: "cutter radius compensation (G41.1) is not supported: post the tool-tip path",
    420: "cutter radius compensation (G42) is not supported: post the tool-tip path",
    421: "cutter radius compensation (G42.1) is not supported: post the tool-tip path",
    431: "dynamic tool length offset G43.1 is not supported",
    432: "G43.2 (additional tool length offset) is not supported",
    520: "G52 local offsets are not supported: place the program with the origin",
    530: "G53 (move in machine coordinates) is not supported",
    730: "canned cycle G73 is not supported",
    760: "threading cycle G76 is not supported",
    920: "G92 coordinate offsets are not supported: place the program with the origin",
    921: "G92.1 (G92 offsets) is not supported",
    922: "G92.2 (G92 offsets) is not supported",
    923: "G92.3 (G92 offsets) is not supported",
    930: "inverse-time feed (G93) is not supported: program F in units per minute (G94)",
    950: "feed per revolution (G95) is not supported: program F in units per minute (G94)",
}
for _c in range(810, 900, 10):
    G_REFUSED[_c] = f"canned cycle G{_c // 10} is not supported"
for _c in (550, 560, 570, 580, 590, 591, 592, 593):
    G_REFUSED[_c] = (f"work offset G{_c / 10:g} is not supported: only G54, which is the program "
                      "placement given by the origin")
for _c in (381, 382, 383, 384, 385):
    G_REFUSED[_c] = f"probing G{_c / 10:g} is not supported"

# M codes: group name; M07 and M08 may share a block (both coolants on).
M_GROUP: dict[int, str] = {0: "stop", 1: "stop", 2: "stop", 30: "stop",
                            3: "spindle", 4: "spindle", 5: "spindle", 6: "tool",
                            7: "coolant", 8: "coolant2", 9: "coolant"}
NO_AXIS = "CUVWE"  #: axis letters of other machines
#: Letters refused with their own message (other letters outside PARAM_LETTERS: a generic one).
LETTER_USE = {
    "D": "D words (cutter compensation, tool diameter) are not supported",
    "L": "L words (G10, canned cycle repeats) are not supported",
}
#: The letters of words with a value (not G and M codes).
PARAM_LETTERS = set("NFSTHPQRIJKXYZAB")


def gcode10(value: float) -> int | None:
    """round(10 * value) when value is a G/M number with at most one decimal, else None."""
    if not 0.0 <= value < 10000.0:  # also NaN and infinity, which round() cannot take
        return None
    c = round(value * 10.0)
    if abs(value * 10.0 - c) < 1e-6 and c < 100000:
        return int(c)
    return None


def g_name(code10: int) -> str:
    """'G01', 'G90.1', ... for a G code x10."""
    return f"G{code10 // 10:02d}" + (f".{code10 % 10}" if code10 % 10 else "")

