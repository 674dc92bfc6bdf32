"""The Python API's entry points on what a caller may hand them."""

from __future__ import annotations

import pytest

import orthoglide_cam as oc

TEXT = b"G21 G90 G94\nG01 X1 Y1 Z1 F1000\nG01 X2 Y0\nM30\n"


@pytest.mark.parametrize("entry", [oc.read, oc.check, oc.convert])
def test_a_programs_text_without_a_name_is_a_clear_type_error(entry):
    with pytest.raises(TypeError, match=r"name=\.\.\."):
        entry(TEXT)


def test_a_programs_text_with_a_name_reads_and_checks():
    prog = oc.read(TEXT, name="stdin")
    s = oc.check(prog).summary
    assert s.feasible and s.samples > 0 and s.program == "stdin"
