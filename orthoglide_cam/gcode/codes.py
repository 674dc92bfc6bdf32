"""The G and M codes the reader knows: their modal groups, the ones it refuses (with why), and
the words it does not take. G and M codes are handled as ``round(10 * value)``: G91.1 -> 911.
"""

from __future__ import annotations

#: The G codes (x10) that are read, by modal group.
G_GROUP: dict[int, str] = {
    0: "motion", 10: "motion", 20: "motion", 30: "motion", 800: "motion",
    # group 0 (non-modal): G04, G10, G28, G28.1, G30, G30.1, G52, G53, G92, G92.1-G92.3
    40: "nonmodal", 100: "nonmodal", 280: "nonmodal", 281: "nonmodal", 300: "nonmodal",
    301: "nonmodal", 520: "nonmodal", 530: "nonmodal", 920: "nonmodal", 921: "nonmodal",
    922: "nonmodal", 923: "nonmodal",
    170: "plane", 180: "plane", 190: "plane",
    200: "units", 210: "units",
    400: "cutter", 410: "cutter", 411: "cutter", 420: "cutter", 421: "cutter",
    430: "length", 490: "length",
    540: "coords", 550: "coords", 560: "coords", 570: "coords", 580: "coords", 590: "coords",
    591: "coords", 592: "coords", 593: "coords",
    610: "path", 611: "path", 640: "path",
    900: "distance", 910: "distance", 901: "arc_distance", 911: "arc_distance",
    930: "feed_mode", 940: "feed_mode",
    960: "spindle_mode", 970: "spindle_mode",
    980: "retract", 990: "retract",
}
#: The canned cycles (x10): motion-group codes, expanded by :func:`~.cycles.expand_cycle`.
CYCLES = frozenset({730, 810, 820, 830, 840, 850, 860, 870, 880, 890})
#: The cycles that use P (the dwell at the bottom) and Q (the peck): with G64 in the block, its P
#: and Q go to G64 unless the cycle uses them (then the block is ambiguous).
CYCLE_USES = {"P": frozenset({820, 860, 880, 890}), "Q": frozenset({730, 830})}
for _c in CYCLES:
    G_GROUP[_c] = "motion"
#: Group-0 codes that take the block's axis words for themselves (no motion-mode move).
AXIS_USERS = frozenset({100, 280, 300, 520, 920})
#: The G codes (x10) that are refused, with the message that says why.
G_REFUSED: dict[int, str] = {
    50: "G05 cubic splines are not supported (G05 P10000 or G05 P0 alone on a block, Fanuc's HPCC switch, is passed over)",
    51: "G05.1 quadratic splines are not supported (G05.1 Q1 or Q0 alone on a block, Fanuc's AI contour control, is passed over)",
    52: "G05.2 NURBS are not supported",
    53: "G05.3 NURBS are not supported",
    70: "lathe diameter mode G07 is not supported",
    80: "lathe radius mode G08 is not supported (G08 P1 or P0 alone on a block, Fanuc's preview control, is passed over)",
    1870: "G187 (Haas's smoothness setting) is passed over only alone on its block: G187, G187 P1 to P3, with an E (corner tolerance) or not",
    330: "spindle-synchronized motion G33 is not supported",
    331: "rigid tapping G33.1 is not supported",
    431: "dynamic tool length offset G43.1 is not supported",
    432: "G43.2 (additional tool length offset) is not supported",
    760: "G76 is a lathe's threading cycle: not supported on this mill",
    950: ("feed per revolution (G95) is not supported: the reader does not follow the spindle's "
          "speed; program F in units per minute (G94) or inverse time (G93)"),
}
for _c in (381, 382, 383, 384, 385):
    G_REFUSED[_c] = f"probing G{_c / 10:g} is not supported"

# M codes: group name; M07 and M08 may share a block (both coolants on).
M_GROUP: dict[int, str] = {0: "stop", 1: "stop", 2: "stop", 30: "stop",
                            3: "spindle", 4: "spindle", 5: "spindle", 6: "tool",
                            7: "coolant", 8: "coolant2", 9: "coolant",
                            70: "modal_state", 71: "modal_state", 72: "modal_state", 73: "modal_state"}
#: M codes (integers) of 3D printers (temperatures, fans): a program with them is not for a mill.
M_PRINTER = frozenset({104, 109, 140, 190, 106, 107, 82, 83, 84, 117})
NO_AXIS = "UVW"  #: axis letters of other machines (C and E have their own messages)
#: Letters refused with their own message (other letters outside PARAM_LETTERS: a generic one).
LETTER_USE: dict[str, str] = {}
#: The letters of words with a value (not G and M codes).
PARAM_LETTERS = set("NFSTHPQRIJKXYZABDL")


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

