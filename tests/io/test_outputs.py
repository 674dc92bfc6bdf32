"""The files of a run: their names, hashes, the checks before writing, and messages that name the
file asked for, never its temporary (issue 18)."""

from __future__ import annotations

import hashlib
import os

import numpy as np
import pytest

from orthoglide_cam.errors import InputError
from orthoglide_cam.io import atomic_write_text, open_table_writer
from orthoglide_cam.io.outputs import (check_names, name_max, refuse_inputs, remove_outputs, sha256_of,
                                       stem_outputs)


def test_an_error_about_the_temporary_names_the_target(tmp_path):
    """The target's name fits, its temporary's (14 bytes longer) does not: ENAMETOOLONG."""
    target = tmp_path / ("t" * (name_max(tmp_path) - 4))
    with pytest.raises(OSError) as e:
        atomic_write_text(target, "x")
    assert e.value.filename == str(target) and ".tmp" not in str(e.value)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_a_table_writer_error_names_the_table(tmp_path, fmt):
    target = tmp_path / ("t" * (name_max(tmp_path) - 8) + f".{fmt}")  # fits; its temporary does not
    with pytest.raises(OSError) as e:
        with open_table_writer(target, fmt) as w:
            w.write(np.zeros((3, 32)))
    assert e.value.filename == str(target)


def test_a_rename_onto_a_folder_names_the_folder(tmp_path):
    (tmp_path / "a.csv").mkdir()
    with pytest.raises(OSError) as e:
        atomic_write_text(tmp_path / "a.csv", "x")
    assert e.value.filename == str(tmp_path / "a.csv") and e.value.filename2 is None
    assert os.listdir(tmp_path) == ["a.csv"]


def test_sha256_in_blocks(tmp_path):
    data = os.urandom(3000)
    (tmp_path / "f").write_bytes(data)
    assert sha256_of(tmp_path / "f", block_bytes=1000) == hashlib.sha256(data).hexdigest()


def test_check_names_measures_the_longest_temporary(tmp_path):
    limit = name_max(tmp_path)
    fits = "s" * (limit - len(".summary.json") - 14)
    check_names(tmp_path, fits, stem_outputs(fits, ["tip"]), source="p.ngc")
    with pytest.raises(InputError, match=r"^p\.ngc: the output name stem 's+' is too long"):
        check_names(tmp_path, fits + "s", stem_outputs(fits + "s", ["tip"]), source="p.ngc")
    # in bytes, not characters
    with pytest.raises(InputError, match="too long"):
        check_names(tmp_path / "new", "é" * (len(fits) // 2 + 1), stem_outputs("é" * (len(fits) // 2 + 1), []),
                    source="p.ngc")


def test_refuse_inputs_by_identity(tmp_path):
    prog = tmp_path / "p.ngc"
    prog.write_text("G0 X0\n")
    os.symlink(prog, tmp_path / "p.csv")
    refuse_inputs(tmp_path, ["q.csv"], {"the program": prog})
    refuse_inputs(tmp_path, ["p.csv"], {"the program": tmp_path / "missing.ngc"})
    with pytest.raises(InputError, match=r"p\.ngc: the program is also an output of this run"):
        refuse_inputs(tmp_path, ["p.npz", "p.csv"], {"the program": prog})


def test_remove_outputs_leaves_folders_and_missing_files(tmp_path):
    (tmp_path / "a.csv").write_text("")
    (tmp_path / "a.npz").mkdir()
    assert remove_outputs(tmp_path, ["a.csv", "a.npz", "a.mat"]) == [tmp_path / "a.csv"]
    assert os.listdir(tmp_path) == ["a.npz"]
    assert remove_outputs(tmp_path / "missing", ["a.csv"]) == []
