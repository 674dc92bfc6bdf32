"""The streaming reader (gcode.stream) against the program read whole: the same table to the last
bit, the same summary, the same errors; bounded rows held; a file that changes is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orthoglide_cam import api
from orthoglide_cam.errors import GCodeError, InputError
from orthoglide_cam.gcode import read_program
from orthoglide_cam.gcode.stream import ProgramStream, StreamedProgram
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Pipeline, Settings

M = default_machine()


def _curve(n: int, f: int = 1200) -> str:
    return "".join(f"G01 X{10 * math.sin(i / 50):.4f} Y{10 * math.cos(i / 70) - 10:.4f} "
                   f"A{5 * math.sin(i / 90):.3f} F{f}\n" for i in range(n))


PROGRAMS = {
    "curve": "G21 G90 G94 G64 P0.01\nG00 X0 Y0 Z-80\n" + _curve(3000) + "M30\n",
    "dwells": "G21 G90 G94\n" + "G04 P0.001\n" * 300 + "G02 X5 Y0 Z-80 I2.5 J0 F600\n" + _curve(900)
              + "G04 P0.2\n" + _curve(400, 900) + "G04 P0.001\n" * 300 + "M30\n",
    "arcs_rests": "G21 G90 G94\nG00 X0 Y0 Z-80\n" + "".join(
        f"G01 X{i % 7} Y{i % 5} F900\nG02 X{i % 7 + 4} Y{i % 5} R2\nG61\nG01 Z-81\nG64\nG00 Z-80\n" for i in range(60))
              + "M30\n",
    "language_late": "G21 G90 G94\nG00 X0 Y0 Z-80\n" + _curve(2500)
                     + "#1 = 0\no100 while [#1 LT 3]\nG01 X[#1] Y0\n#1 = [#1 + 1]\no100 endwhile\nM30\n",
    "comp_late": "G21 G90 G94\nG00 X0 Y0 Z-80\n" + _curve(2500) + "G01 X5 Y-5 A0 F600\nG41.1 D4\nG01 X10 Y0\nX20 Y0\n"
                 "X20 Y10\nX10 Y10\nX10 Y0\nG40\nG01 X5 Y-5\nM30\n",
    "out_of_range_late": "G21 G90 G94\nG00 X0 Y0 Z-80\n" + _curve(2000) + "G01 X900\nM30\n",
}


def _run(program, **tuning):
    chunks = []
    res = Pipeline(program, M, Settings(), sink=chunks.append, **tuning).run()
    return res.summary.to_dict(), (np.concatenate([c.data for c in chunks]) if chunks else None)


def _stream(path, chunk_bytes=4096):
    return ProgramStream(path, start_pose=M.home_pose, origin_m=(0.0, 0.0, 0.0), dialect=api.dialect_of(M),
                         max_blocks=10**6, chunk_bytes=chunk_bytes)


#: The windows of the streamed runs: 64 rows (many joins) for every program, and 2048 (few joins:
#: curve's 3,000 rows in two windows) for "curve" in the fast tier, for the others in the slow.
WINDOWS = [(name, 64) for name in sorted(PROGRAMS)] + [
    (name, 2048) if name == "curve" else pytest.param(name, 2048, marks=pytest.mark.slow) for name in sorted(PROGRAMS)]


@pytest.mark.parametrize("name, window", WINDOWS)
def test_streamed_run_equals_the_whole_program_run(tmp_path, name, window):
    path = tmp_path / f"{name}.ngc"
    path.write_text(PROGRAMS[name])
    whole = read_program(path, start_pose=M.home_pose, dialect=api.dialect_of(M))
    s_whole, t_whole = _run(whole, window_rows=window)
    s_stream, t_stream = _run(_stream(path), window_rows=window)
    assert s_stream == s_whole
    assert (t_whole is None) == (t_stream is None)
    if t_whole is not None:
        assert t_stream.shape == t_whole.shape and t_stream.tobytes() == t_whole.tobytes()


def test_the_stream_is_streamed_or_read_whole(tmp_path):
    for name, kind in (("curve", StreamedProgram), ("language_late", type(None)), ("comp_late", type(None))):
        path = tmp_path / f"{name}.ngc"
        path.write_text(PROGRAMS[name])
        pipe = Pipeline(_stream(path), M, Settings(), window_rows=64)
        pipe.check_size()
        assert isinstance(pipe.program, StreamedProgram) == (kind is StreamedProgram), name


@pytest.mark.parametrize("lines", [7000, pytest.param(12000, marks=pytest.mark.slow)])
def test_rows_held_stay_bounded(tmp_path, lines):
    """Rows held while a long program streams stay within two windows, a margin and a piece of
    the text: 7,000 lines (about 140 pieces of 2 KiB, more than 50 pulls) in the fast tier,
    12,000 in the slow."""
    path = tmp_path / "long.ngc"
    path.write_text("G21 G90 G94 G64 P0.01\nG00 X0 Y0 Z-80\n" + _curve(lines) + "M30\n")
    pipe = Pipeline(_stream(path, chunk_bytes=2048), M, Settings(), window_rows=64)
    pipe.check_size()
    rows = pipe.program.end.rows
    held = []
    pull = rows._pull

    def spy(top):
        pull(top)
        held.append(rows.hi - rows.lo)

    rows._pull = spy
    pipe.run()
    piece = max(len(p) for p in _stream(path, chunk_bytes=2048)._pieces(check=False))
    assert len(held) > 50 and max(held) <= 2 * 64 + 16 + piece
    with pytest.raises(RuntimeError, match="no longer held"):
        rows.get("end", 5)  # neither held nor pinned


def test_reader_errors_are_the_whole_readers(tmp_path):
    path = tmp_path / "bad.ngc"
    path.write_text("G21 G90 G94\nG00 X0 Y0 Z-80\n" + _curve(3000) + "G01 X1 Q7\nM30\n")
    with pytest.raises(GCodeError) as whole:
        read_program(path, start_pose=M.home_pose, dialect=api.dialect_of(M))
    with pytest.raises(GCodeError) as streamed:
        Pipeline(_stream(path), M, Settings()).check_size()
    assert str(streamed.value) == str(whole.value) and ":3003:8:" in str(whole.value)


def test_max_rows_error_is_the_whole_programs(tmp_path):
    path = tmp_path / "long.ngc"
    path.write_text(PROGRAMS["curve"])
    whole = read_program(path, start_pose=M.home_pose, dialect=api.dialect_of(M))
    errors = []
    for program in (whole, _stream(path)):
        with pytest.raises(InputError) as e:
            Pipeline(program, M, Settings(), max_rows=500).check_size()
        errors.append(str(e.value))
    assert errors[0] == errors[1] and "--max-rows is 500" in errors[0]


def test_a_program_changed_between_the_readings_is_refused(tmp_path):
    path = tmp_path / "p.ngc"
    path.write_text(PROGRAMS["curve"])
    pipe = Pipeline(_stream(path), M, Settings(), window_rows=64)
    pipe.check_size()
    path.write_text(PROGRAMS["curve"].replace("G00 X0 Y0 Z-80\n", "G00 X0 Y0 Z-80\nG04 P1\n"))
    with pytest.raises(InputError, match="changed while it was read"):
        pipe.run()


def test_convert_files_streams_and_writes_what_the_whole_program_gives(tmp_path):
    path = tmp_path / "p.ngc"
    path.write_text(PROGRAMS["dwells"])
    written = api.convert_files(path, tmp_path / "out", format="npz", plots="none")
    table = np.load(written.table)
    whole = api.convert(read_program(path, start_pose=M.home_pose, dialect=api.dialect_of(M)), M)
    assert written.summary.samples == whole.summary.samples
    assert table["rho1_m"].tobytes() == whole.table["rho1_m"].tobytes()


@pytest.mark.parametrize("lines", [1000, pytest.param(2500, marks=pytest.mark.slow)])
def test_a_reposted_program_streams_as_it_reads_whole(tmp_path, lines):
    """A program posted for a table (xyzac, great circles) streams to the table it gives read
    whole: 1,000 lines (about ten pieces of 4 KiB, many windows of 64 rows) in the fast tier,
    2,500 in the slow."""
    path = tmp_path / "ac.ngc"
    path.write_text("G21 G90 G94 G64 P0.01\nG00 X0 Y0 Z-80 A0 C0\n" + "".join(
        f"G01 X{10 * math.sin(i / 50):.4f} Y{5 * math.cos(i / 70):.4f} A{8 * math.sin(i / 90):.3f} "
        f"C{(i * 0.7) % 360:.3f} F1200\n" for i in range(lines)) + "M30\n")
    dialect = api.dialect_of(M, posted_for="xyzac")
    whole = read_program(path, start_pose=M.home_pose, dialect=dialect)
    stream = ProgramStream(path, start_pose=M.home_pose, origin_m=(0.0, 0.0, 0.0), dialect=dialect,
                           max_blocks=10**6, chunk_bytes=4096)
    assert whole.great_circle.all() and path.stat().st_size > 9 * 4096
    s_whole, t_whole = _run(whole, window_rows=64)
    s_stream, t_stream = _run(stream, window_rows=64)
    assert s_stream == s_whole and t_stream.tobytes() == t_whole.tobytes()


@pytest.mark.parametrize("name", ["arcs_rests", "comp_late", pytest.param("curve", marks=pytest.mark.slow),
                                  pytest.param("language_late", marks=pytest.mark.slow)])
def test_origin_auto_streamed_places_and_runs_as_read_whole(tmp_path, name, monkeypatch):
    """--origin auto: a program that streams is placed in one reading of its text and runs as
    read whole; one that is read whole is placed as before. The fast tier has one of each
    (arcs_rests streams, with arcs whose extremes count; comp_late does not), the slow the
    other two."""
    path = tmp_path / f"{name}.ngc"
    path.write_text(PROGRAMS[name].replace("G00 X0 Y0 Z-80", "G00 X0 Y0 Z0"))
    whole = api.read(path, M, origin_m="auto")
    readings = []
    real = ProgramStream._read

    def counted(self, check, origins):
        readings.append(len(origins))
        return real(self, check, origins)

    monkeypatch.setattr(ProgramStream, "_read", counted)
    prog = api._read(path, M, origin_m="auto", name=None, units=None, ignore_m=(), subroutine_path=(),
                     max_blocks=10**6, posted_for=None, tcp=True, stream=True)
    streamed = name in ("curve", "arcs_rests")
    assert isinstance(prog, ProgramStream) == streamed
    if streamed:
        assert readings == [2]  # one reading of the text for the placement, two interpreters
        assert prog.origin.tolist() == list(whole.origin_m)
    s_whole, t_whole = _run(whole, window_rows=64)
    s_stream, t_stream = _run(prog, window_rows=64)
    assert s_stream == s_whole and t_stream.tobytes() == t_whole.tobytes()
    assert s_stream["warnings"][-1].startswith("--origin auto: program zero at")


def test_a_program_removed_between_the_readings_is_refused(tmp_path):
    path = tmp_path / "p.ngc"
    path.write_text(PROGRAMS["curve"])
    pipe = Pipeline(_stream(path), M, Settings(), window_rows=64)
    pipe.check_size()
    path.unlink()
    with pytest.raises(InputError, match="changed while it was read"):
        pipe.run()


def test_in_step_iterators_give_every_item_and_hold_only_the_current_one():
    import weakref

    from orthoglide_cam.gcode.stream import in_step

    class Item:
        def __init__(self, k):
            self.k = k

    made: list[weakref.ref] = []

    def source():
        for k in range(200):
            it = Item(k)
            made.append(weakref.ref(it))
            yield it
            del it

    for n in (1, 2, 3):
        made.clear()
        got = []
        for items in zip(*in_step(source(), n)):
            assert len({id(i) for i in items}) == 1  # each iterator gets the same item, in step
            got.append(items[0].k)
            del items  # (no cycles: an item is freed when its last reference goes)
            alive = [r for r in made if r() is not None]
            assert len(alive) <= 2, (n, len(alive))  # (itertools.tee held up to 57)
        assert got == list(range(200))
    a, b = in_step(iter(range(5)), 2)  # not in step: the one behind gets what it missed
    assert list(a) == list(range(5)) and list(b) == list(range(5))
