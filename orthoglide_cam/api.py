"""The Python API: what the command line does, as functions that print nothing.

>>> import orthoglide_cam as oc
>>> r = oc.convert(oc.sample("paper_linear.ngc"))
>>> r.feasible, round(r.summary.cycle_time_s, 3), r.table["rho1_m"].shape == (r.summary.samples,)
(True, 1.332, True)

``convert`` keeps the table in memory (or streams it to ``sink=``); ``check`` keeps none (its
memory stays bounded however long the program); ``convert_files`` streams the table, the
summary and the figures into a folder as ``orthoglide-cam convert`` does; ``write`` and
``plot`` write a result's table, summary and figures. Every function takes the program as a
path or a :class:`~orthoglide_cam.gcode.Program` already read (:func:`read`), the machine as a
:class:`~orthoglide_cam.machine.Machine` (default: the built-in one), and the options as
:class:`~orthoglide_cam.run.Settings`, the same the command line uses. Errors are the
package's exceptions (:mod:`orthoglide_cam.errors`), each one line naming the file and line.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

from .cl import is_cl, read_cl
from .errors import InfeasibleError, InputError
from .gcode import Dialect, Program, read_program
from .gcode.dialect import DEFAULT_M_REFUSED
from .gcode.ngc import MAX_BLOCKS
from .gcode.lexer import LanguageNeeded
from .gcode.stream import ProgramStream, ReadWhole
from .io import atomic_write_text, open_table_writer, summary_to_json
from .io.outputs import check_names, refuse_inputs, remove_outputs, sha256_of, stem_outputs, summary_name
from .machine import Machine, default_machine, load_machine
from .machine.posted_keys import POSTED_KINDS
from .plots import FIGURES, TableDigest, start_plots, write_plots
from .plots.digest import SLICE_ROWS
from .run import Pipeline, Result, Settings, Summary, run
from .run.pipeline import Sink
from .run.placement import DELTA_M, PlacementError, moved_share, place, place_blocks
from .run.summary import OutputFile
from .table import Table

__all__ = ["load_machine", "read", "convert", "check", "write", "plot", "convert_files", "Written", "sample",
           "SAMPLES", "output_names", "dialect_of", "AUTO", "POSTED_FOR", "MAX_BLOCKS"]

#: The sample programs shipped with the package (``orthoglide_cam/samples``).
SAMPLES = ("paper_linear.ngc", "paper_circle.ngc", "pocket.ngc", "finishing_5axis.ngc", "paper_linear.apt",
           "finishing_5axis.apt")
Progress = Callable[[float], None]
ProgramLike = str | os.PathLike | Program
#: ``origin_m=AUTO``: the origin that places the program in the workspace (run.placement).
AUTO = "auto"
#: ``--origin auto`` of a streamed program: rows of its placement's blocks.
PLACEMENT_ROWS = 65536
#: Rows of a table chunk handed to the figures' digest at a time (its temporaries scale with
#: them: 19 MB less at the peak of a converted million-line program with its figures).
DIGEST_SLICE = SLICE_ROWS
#: ``posted_for=`` (``--posted-for``): the kinematics a program may have been posted for, which
#: the reader re-posts for this machine: rotary tables A+C, B+C, A+B, or a B/C or A/B head
#: (:data:`~orthoglide_cam.machine.posted_keys.POSTED_KINDS`).
POSTED_FOR = POSTED_KINDS


def sample(name: str) -> Path:
    """The path of a sample program shipped with the package (one of :data:`SAMPLES`)."""
    if name not in SAMPLES:
        raise ValueError(f"no sample {name!r}; the samples are {', '.join(SAMPLES)}")
    return Path(str(resources.files("orthoglide_cam").joinpath("samples", name)))


def dialect_of(machine: Machine, *, units: str | None = None, ignore_m: Iterable[int] = (),
               machine_g54: bool = True, posted_for: str | None = None, tcp: bool = True) -> Dialect:
    """How ``machine`` reads programs (its ``[gcode]``, ``[work_offsets]`` and tool radii), with
    the options of one run: ``units`` ("mm" or "inch", ``--units``) the unit of a program that
    states none, with no warning; ``ignore_m`` (``--ignore-m``) M codes accepted for this run,
    even those the machine file refuses. The reader's own refusals
    (:data:`~orthoglide_cam.gcode.dialect.DEFAULT_M_REFUSED`) hold unless the machine file
    accepts the code. ``machine_g54``: the machine file's G54, if it gives one, is G54 (False
    when the user gives the origin: G54 is then that origin). ``posted_for``
    (``--posted-for``, one of :data:`POSTED_FOR`): the program was posted for a machine of that
    kinematics, whose geometry [m] is the machine file's ``posted_for_geometry_m``; ``tcp``
    (``--tcp``/``--no-tcp``): posted with tool-centre-point control (tool-tip coordinates), or
    without (the other machine's joint coordinates). None: the program is posted for this
    machine (A and B are its wrist's alpha and beta), and the rotary-table refusal of an A or B
    beyond the wrist's reach, or of a C word, names ``--posted-for``."""
    if units is not None and units not in ("mm", "inch"):
        raise ValueError(f"units must be 'mm' or 'inch', got {units!r}")
    if posted_for is not None and posted_for not in POSTED_FOR:
        raise ValueError(f"posted_for must be one of {', '.join(POSTED_FOR)} or None, got {posted_for!r}")
    if posted_for is None and not tcp:
        raise ValueError("tcp=False is for a program posted for another machine (posted_for=)")
    ignored = frozenset(int(m) for m in ignore_m)
    offsets = {code: off for code, off in machine.work_offsets_m.items() if machine_g54 or code != 540}
    # the reader's own refusals, but for those the machine file accepts; then the file's own
    refused = {**{m: why for m, why in DEFAULT_M_REFUSED.items() if m not in machine.m_codes_accepted},
               **dict(machine.m_codes_refused)}
    return Dialect(default_units=units or machine.default_units, warn_units=units is None,
                   work_offsets_m=offsets, g28_pose_m=tuple(machine.g28_pose), g30_pose_m=tuple(machine.g30_pose),
                   m_accepted=frozenset(machine.m_codes_accepted) | ignored,
                   m_refused={m: why for m, why in refused.items() if m not in ignored},
                   tool_radius_m=machine.tool_radii, alpha_range_rad=tuple(machine.alpha_range_rad),
                   beta_range_rad=tuple(machine.beta_range_rad), posted_for=posted_for, posted_tcp=bool(tcp),
                   posted_geometry_m=machine.posted_for_geometry_m if posted_for is not None else {})


def _origin_of(machine: Machine, origin_m) -> tuple[tuple[float, float, float], bool]:
    """(the origin the reader gets [m], whether the machine file's G54 is G54)."""
    if origin_m is not None:
        return tuple(float(v) for v in origin_m), False
    g54 = machine.work_offsets_m.get(540)
    return (tuple(g54[:3]) if g54 is not None else (0.0, 0.0, 0.0)), True


def read(program: ProgramLike | bytes, machine: Machine | None = None, *, origin_m=None,
         name: str | None = None, units: str | None = None, ignore_m: Iterable[int] = (),
         subroutine_path: Iterable[str | os.PathLike] = (), max_blocks: int = MAX_BLOCKS,
         posted_for: str | None = None, tcp: bool = True) -> Program:
    """Read a G-code file, or APT CL data (``docs/cl.md``: by its extension ``.apt``/``.cls``/``.cl``
    or its first statement), for a machine: from its home pose, with its tool table and the way its
    file says programs are read (:func:`dialect_of`). A Program is returned as it is. With
    ``name``, ``program`` may also be the program's text (str or bytes: standard input, say),
    and ``name`` is what messages call it.

    ``origin_m``: the program's zero (G54) in the machine frame, (3,) [m]; None: the machine
    file's G54 if it gives one, else (0, 0, 0); :data:`AUTO` ("auto"): the origin that places
    every programmed pose in the workspace with the widest margin (``run.placement``; the
    program is read three times), said in the program's warnings, or
    :class:`~orthoglide_cam.run.placement.PlacementError` (an InfeasibleError, exit code 1) for
    a program too large for the workspace. ``units``, ``ignore_m``, ``posted_for`` and ``tcp``:
    see :func:`dialect_of`.

    ``subroutine_path`` (``--subroutine-path``): the folders, in order, where ``o<name> call``
    finds ``name.ngc`` when the program does not define it (LinuxCNC's SUBROUTINE_PATH);
    ``max_blocks`` (``--max-blocks``, at least 1): the blocks executed (a loop's each time it
    runs) after which a program is stopped as endless, a GCodeError at the innermost loop's
    line. Both for G-code that uses the RS274/NGC language (docs/gcode-language.md).
    """
    return _read(program, machine, origin_m=origin_m, name=name, units=units, ignore_m=ignore_m,
                 subroutine_path=subroutine_path, max_blocks=max_blocks, posted_for=posted_for, tcp=tcp)


def _read(program, machine, *, origin_m, name, units, ignore_m, subroutine_path, max_blocks, posted_for, tcp,
          stream: bool = False) -> Program | ProgramStream:
    """:func:`read`; with ``stream``, a regular G-code file is a ProgramStream instead, which the
    run reads once to check and again into the path builder (never whole: gcode.stream); with
    ``--origin auto`` too, placed by one reading at origin 0 and ``DELTA_M`` side by side."""
    if isinstance(program, Program):
        return program
    if isinstance(program, (bytes, bytearray)) and name is None:
        raise TypeError("a program given as its text needs a name for messages: orthoglide_cam.read(text, "
                        "name=...), then check or convert the Program it returns")
    m = machine or default_machine()
    auto = isinstance(origin_m, str)
    if auto and origin_m != AUTO:
        raise ValueError(f"origin_m must be 3 numbers [m], None or {AUTO!r}, got {origin_m!r}")
    if auto and name is None and not Path(program).is_file():  # a FIFO or a device: read it once
        with open(program, "rb") as fh:
            program, name = fh.read(), os.fspath(program)
    origin, g54 = _origin_of(m, (0.0, 0.0, 0.0) if auto else origin_m)
    tools = {**{n: math.nan for n in m.tool_radii}, **m.tools}  # a tool with a radius only: the default length
    if int(max_blocks) != max_blocks or max_blocks < 1:
        raise ValueError(f"max_blocks must be a whole number at least 1, got {max_blocks!r}")
    if is_cl(program, name=name):  # APT CL data: no language, no subroutines
        reader, language = read_cl, {}
    else:
        reader, language = read_program, {"subroutine_path": tuple(subroutine_path), "max_blocks": int(max_blocks)}
    dialect = dialect_of(m, units=units, ignore_m=ignore_m, machine_g54=g54, posted_for=posted_for, tcp=tcp)

    def at(o) -> Program:
        return reader(program, name=name, start_pose=m.home_pose, origin_m=o, tool_table_m=tools or None,
                      dialect=dialect, **language)

    def streamed(o, note: str | None = None) -> ProgramStream:
        return ProgramStream(program, name=name, start_pose=m.home_pose, origin_m=o, tool_table_m=tools or None,
                             dialect=dialect, note=note, **language)

    stream = stream and reader is read_program and (name is None or isinstance(program, os.PathLike)) \
        and Path(program).is_file()
    if not auto:
        return streamed(origin) if stream else at(origin)
    if stream:  # one reading of the text for the placement (two interpreters in step), then the run's
        s0 = streamed((0.0, 0.0, 0.0))
        try:
            placement = place_blocks(s0.paired_blocks(DELTA_M, PLACEMENT_ROWS), m, s0.source)
        except (LanguageNeeded, ReadWhole):  # the language or cutter compensation: read whole, as below
            pass
        else:
            return streamed(placement.origin_m, placement.note())
    p0 = at((0.0, 0.0, 0.0))
    placement = place(p0, moved_share(p0, at(DELTA_M), DELTA_M), m)
    p = at(placement.origin_m)
    return dataclasses.replace(p, warnings=(*p.warnings, placement.note()))


def convert(program: ProgramLike, machine: Machine | None = None, settings: Settings | None = None, *,
            origin_m=None, sink: Sink | None = None, progress: Progress | None = None,
            max_rows: int | None = None, units: str | None = None, ignore_m: Iterable[int] = (),
            subroutine_path: Iterable[str | os.PathLike] = (), max_blocks: int = MAX_BLOCKS,
            posted_for: str | None = None, tcp: bool = True, with_jerk: bool = False) -> Result:
    """Convert a program into the controller's joint table; returns a :class:`~orthoglide_cam.run.Result`.

    Without ``sink`` the table is kept in memory as ``result.table`` (a
    :class:`~orthoglide_cam.table.Table`: ``result.table["rho1_ddot_m_s2"]``); with ``sink`` each
    chunk of it goes there instead and ``result.table`` is None (a long program's table never
    has to fit in memory). ``result.summary`` is the typed :class:`~orthoglide_cam.run.Summary`;
    an infeasible program still has its table (the command line does not write it).
    ``progress`` receives the share of the program done, from 0 to 1. ``max_rows`` (None: no
    bound) refuses a table of more rows with an InputError (see :class:`~orthoglide_cam.run.Pipeline`).
    A program without motion is an InputError ("no motion in the program"). ``origin_m``,
    ``units``, ``ignore_m``, ``subroutine_path``, ``max_blocks``, ``posted_for`` and ``tcp`` are
    :func:`read`'s. ``with_jerk``: the table has the ten jerk columns after the 32
    (:data:`~orthoglide_cam.table.JERK_COLUMNS`, ``docs/formats.md``).
    """
    m = machine or default_machine()
    chunks: list[Table] = []
    prog = _read(program, m, origin_m=origin_m, name=None, units=units, ignore_m=ignore_m,
                 subroutine_path=subroutine_path, max_blocks=max_blocks, posted_for=posted_for, tcp=tcp, stream=True)
    result = run(prog, m, settings or Settings(), sink=sink or chunks.append, progress=progress, max_rows=max_rows,
                 with_jerk=with_jerk)
    if sink is None:
        result.table = Table.concat(chunks, with_jerk)
    return result


def check(program: ProgramLike, machine: Machine | None = None, settings: Settings | None = None, *,
          origin_m=None, progress: Progress | None = None, max_rows: int | None = None, units: str | None = None,
          ignore_m: Iterable[int] = (), subroutine_path: Iterable[str | os.PathLike] = (),
          max_blocks: int = MAX_BLOCKS, posted_for: str | None = None, tcp: bool = True) -> Result:
    """Read, plan and check a program without keeping its table (``result.table`` is None);
    ``max_rows`` as for :func:`convert`; the reading options (``origin_m``, ``units``,
    ``ignore_m``, ``subroutine_path``, ``max_blocks``, ``posted_for``, ``tcp``) as for :func:`read`."""
    m = machine or default_machine()
    prog = _read(program, m, origin_m=origin_m, name=None, units=units, ignore_m=ignore_m,
                 subroutine_path=subroutine_path, max_blocks=max_blocks, posted_for=posted_for, tcp=tcp, stream=True)
    return run(prog, m, settings or Settings(), progress=progress, max_rows=max_rows)


def _stem(result: Result, stem: str | None) -> str:
    return stem or Path(result.summary.program).stem or "program"


def write(result: Result, outdir: str | os.PathLike, *, format: str = "csv", stem: str | None = None) -> list[Path]:
    """Write a converted result's table (csv, npz or mat) and its summary into ``outdir``:
    ``STEM.<format>`` and ``STEM.summary.json`` (STEM: the program's). Returns the paths.
    Raises InfeasibleError for a program that cannot run (no table is written for it)."""
    if result.table is None:
        raise ValueError("the result has no table: convert() without sink= keeps it")
    if not result.feasible:
        first = result.summary.violations[0].text() if result.summary.violations else "violations"
        raise InfeasibleError(f"{result.summary.program}: not within the machine's limits: {first}")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    stem = _stem(result, stem)
    summary = result.summary.to_dict()
    table = out / f"{stem}.{format}"
    with open_table_writer(table, format, summary=summary, with_jerk=result.table.has_jerk) as w:
        w.write(result.table)
    return [table, atomic_write_text(out / f"{stem}.summary.json", summary_to_json(summary))]


def plot(result: Result, outdir: str | os.PathLike, *, format: str = "png", stem: str | None = None) -> list[Path]:
    """Draw a converted result's figures into ``outdir`` (png files or one pdf report)."""
    if result.table is None:
        raise ValueError("the result has no table: convert() without sink= keeps it")
    return write_plots(result.table.contract, result.summary.to_dict(), outdir, _stem(result, stem), format)


def output_names(stem: str) -> tuple[str, ...]:
    """Every file a run of :func:`convert_files` for ``stem`` may write in its folder, the table
    in each format, each figure, the report and the summary: the run writes some of them and
    removes the others."""
    return stem_outputs(stem, FIGURES)


@dataclass(frozen=True)
class Written:
    """What :func:`convert_files` wrote: the table (None for an infeasible program), the summary
    file and the figures, the summary itself (its ``outputs`` name the table and the figures
    with their SHA-256), and the files of an earlier run it removed."""

    summary: Summary
    table: Path | None
    summary_file: Path
    figures: tuple[Path, ...]
    removed: tuple[Path, ...] = ()

    @property
    def feasible(self) -> bool:
        return self.summary.feasible


class _Discard(Exception):
    """Raised inside the table writer to discard the table of an infeasible program."""


def _inputs_of(program, name: str | None, inputs) -> dict[str, str | os.PathLike]:
    """{what: path} of the files the run reads: the program's (unless given as text), ``inputs``."""
    named = dict(inputs) if isinstance(inputs, Mapping) else {"an input of the run": p for p in inputs}
    named = {what: p for what, p in named.items() if p is not None}
    if name is None or isinstance(program, os.PathLike):
        named = {"the program": program, **named}
    return named


def convert_files(program: str | os.PathLike | bytes, outdir: str | os.PathLike, machine: Machine | None = None,
                  settings: Settings | None = None, *, origin_m=None, format: str = "csv",
                  plots: str = "png", progress: Progress | None = None, name: str | None = None,
                  inputs: Iterable[str | os.PathLike] | Mapping[str, str | os.PathLike] = (),
                  max_rows: int | None = None, units: str | None = None, ignore_m: Iterable[int] = (),
                  subroutine_path: Iterable[str | os.PathLike] = (), max_blocks: int = MAX_BLOCKS,
                  posted_for: str | None = None, tcp: bool = True, with_jerk: bool = False) -> Written:
    """Convert a program file into OUTDIR as ``orthoglide-cam convert`` does, in bounded memory.

    Streams ``STEM.<format>`` (csv, npz or mat), then draws, with ``plots`` "png" or "pdf", the
    figures (also for an infeasible program: they show where), removes every other file of the
    stem an earlier run may have left (:func:`output_names`: the table in another format, other
    figures, the table of a now infeasible program) and writes ``STEM.summary.json`` last,
    naming the files it belongs to with their SHA-256 (``summary.outputs``). The table of an
    infeasible program is not written. Every file appears whole or not at all.

    STEM is the program file's stem, or ``name``'s when given: ``program`` is then the program's
    text (str or bytes, standard input) or a file that messages call ``name``. ``inputs``: other
    files the run reads (the machine file), as paths or {what it is: path}; no output may be one
    of them or the program, also through a link (InputError, before anything is written).
    ``max_rows``: see :func:`convert`; the reading options (``origin_m``, ``units``, ``ignore_m``,
    ``subroutine_path``, ``max_blocks``, ``posted_for``, ``tcp``): see :func:`read`. ``with_jerk``:
    the table has the ten jerk columns after the 32 (see :func:`convert`).

    Raises InputError (exit code 2) before writing anything for a stem too long for the folder's
    file names or an output that is an input. A program that cannot be converted (it cannot be
    read, has no motion, its table would be longer than ``max_rows``, a stretch cannot be
    planned: InputError, or an OSError reading it) writes nothing and removes every file of its
    stem, the summary included, before the error is raised: nothing in OUTDIR describes a
    program that was not converted. So does ``origin_m="auto"`` for a program too large for the
    workspace (a PlacementError, exit code 1). An error while writing (a full disk) or an interrupt leaves
    the earlier run's files as they were, less those already replaced.
    """
    m = machine or default_machine()
    src = os.fspath(name if name is not None else program)
    stem = Path(src).stem or "program"
    out = Path(outdir)
    names = output_names(stem)
    check_names(out, stem, names, source=src)
    refuse_inputs(out, names, _inputs_of(program, name, inputs))
    table = out / f"{stem}.{format}"
    # the process that draws the figures, started now: matplotlib's import overlaps the conversion,
    # and it digests the table's chunks as they are made (what the figures need, in bounded
    # memory, held there); where none can be forked, the digest is made here
    early = start_plots(plots)
    digest = TableDigest() if plots != "none" and early is None else None
    try:
        writer = None
        reading = True  # (an OSError then is the program's)

        def sink(chunk: Table) -> None:
            writer.write(chunk, owned=True)  # (the pipeline hands each chunk over: a fresh array, never changed)
            if early is not None:  # (the figures read the 32 columns)
                early.add(chunk.contract.data)
            elif digest is not None:
                digest.add(chunk.contract.data)

        try:
            prog = _read(program, m, origin_m=origin_m, name=name, units=units, ignore_m=ignore_m,
                         subroutine_path=subroutine_path, max_blocks=max_blocks, posted_for=posted_for, tcp=tcp,
                         stream=True)
            pipe = Pipeline(prog, m, settings or Settings(), sink=sink, progress=progress, max_rows=max_rows,
                            with_jerk=with_jerk)
            del prog
            pipe.check_size()
            reading = False
            out.mkdir(parents=True, exist_ok=True)
            try:
                with open_table_writer(table, format, with_jerk=with_jerk) as writer:
                    result = pipe.run()
                    if not result.feasible:
                        raise _Discard
                    writer.summary = summary = result.summary.to_dict()
            except _Discard:
                pass
        except (InputError, PlacementError, OSError) as e:
            if not isinstance(e, OSError) or reading:  # the program's fault, not the output's
                remove_outputs(out, names)
            raise
        del pipe  # (what the figures do not need)
        figures = ()
        try:
            sha = {}
            if (early.rows if early is not None else digest is not None and digest.rows):
                if not result.feasible:  # (a feasible run's is the table's: the same dict, not made twice)
                    summary = result.summary.to_dict()
                rows = None  # (the drawing process's digest)
                if early is not None:
                    early.send(None, summary)
                    if result.feasible:  # (hashed while the figures are drawn)
                        sha[table] = sha256_of(table)
                else:
                    rows, digest = digest.take(), None  # (its rows handed over, not copied)
                figures = tuple(write_plots(rows, summary, out, stem, plots, drawn_by=early))
            written = ([table] if result.feasible else []) + list(figures)
            removed = remove_outputs(out, [n for n in names if n not in {p.name for p in written} | {summary_name(stem)}])
            final = dataclasses.replace(result.summary, outputs=tuple(
                OutputFile(p.name, sha[p] if p in sha else sha256_of(p)) for p in written))
            summary_file = atomic_write_text(out / summary_name(stem), summary_to_json(final.to_dict()))
        except BaseException:
            # a figure that fails, a signal while drawing: this run's table and figures go (no table is
            # left that no summary names); the earlier run's files stay, its summary naming them
            remove_outputs(out, ([table.name] if result.feasible else []) + [f.name for f in figures])
            raise
        return Written(final, table if result.feasible else None, summary_file, figures, tuple(removed))
    finally:
        if early is not None:
            early.close()  # (killed and reaped if it is still there: an error, an interrupt)
