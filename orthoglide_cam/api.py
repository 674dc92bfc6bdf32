"""The Python API: what the command line does, as functions that print nothing.

>>> import orthoglide_cam as oc
>>> r = oc.convert(oc.sample("paper_linear.ngc"))
>>> r.feasible, round(r.summary.cycle_time_s, 3), r.table["rho1_m"].shape == (r.summary.samples,)
(True, 1.272, True)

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

import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

from .errors import InfeasibleError
from .gcode import Program, read_program
from .io import atomic_write_text, open_table_writer, summary_to_json
from .machine import Machine, default_machine, load_machine
from .plots import TableDigest, write_plots
from .run import Result, Settings, Summary, run
from .run.pipeline import Sink
from .table import Table

__all__ = ["load_machine", "read", "convert", "check", "write", "plot", "convert_files", "Written", "sample",
           "SAMPLES"]

#: The sample programs shipped with the package (``orthoglide_cam/samples``).
SAMPLES = ("paper_linear.ngc", "paper_circle.ngc", "pocket.ngc", "finishing_5axis.ngc")
Progress = Callable[[float], None]
ProgramLike = str | os.PathLike | Program


def sample(name: str) -> Path:
    """The path of a sample program shipped with the package (one of :data:`SAMPLES`)."""
    if name not in SAMPLES:
        raise ValueError(f"no sample {name!r}; the samples are {', '.join(SAMPLES)}")
    return Path(str(resources.files("orthoglide_cam").joinpath("samples", name)))


def read(program: ProgramLike, machine: Machine | None = None, *, origin_m=(0.0, 0.0, 0.0)) -> Program:
    """Read a G-code file for a machine: from its home pose, with its tool table; ``origin_m``
    (3,) is the program's zero in the machine frame [m]. A Program is returned as it is."""
    if isinstance(program, Program):
        return program
    m = machine or default_machine()
    return read_program(program, start_pose=m.home_pose, origin_m=origin_m, tool_table_m=m.tools or None)


def convert(program: ProgramLike, machine: Machine | None = None, settings: Settings | None = None, *,
            origin_m=(0.0, 0.0, 0.0), sink: Sink | None = None, progress: Progress | None = None) -> Result:
    """Convert a program into the controller's joint table; returns a :class:`~orthoglide_cam.run.Result`.

    Without ``sink`` the table is kept in memory as ``result.table`` (a
    :class:`~orthoglide_cam.table.Table`: ``result.table["rho1_ddot_m_s2"]``); with ``sink`` each
    chunk of it goes there instead and ``result.table`` is None (a long program's table never
    has to fit in memory). ``result.summary`` is the typed :class:`~orthoglide_cam.run.Summary`;
    an infeasible program still has its table (the command line does not write it).
    ``progress`` receives the share of the program done, from 0 to 1.
    """
    m = machine or default_machine()
    chunks: list[Table] = []
    result = run(read(program, m, origin_m=origin_m), m, settings or Settings(), sink=sink or chunks.append,
                 progress=progress)
    if sink is None:
        result.table = Table.concat(chunks)
    return result


def check(program: ProgramLike, machine: Machine | None = None, settings: Settings | None = None, *,
          origin_m=(0.0, 0.0, 0.0), progress: Progress | None = None) -> Result:
    """Read, plan and check a program without keeping its table (``result.table`` is None)."""
    m = machine or default_machine()
    return run(read(program, m, origin_m=origin_m), m, settings or Settings(), progress=progress)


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
    with open_table_writer(table, format, summary=summary) as w:
        w.write(result.table)
    return [table, atomic_write_text(out / f"{stem}.summary.json", summary_to_json(summary))]


def plot(result: Result, outdir: str | os.PathLike, *, format: str = "png", stem: str | None = None) -> list[Path]:
    """Draw a converted result's figures into ``outdir`` (png files or one pdf report)."""
    if result.table is None:
        raise ValueError("the result has no table: convert() without sink= keeps it")
    return write_plots(result.table, result.summary.to_dict(), outdir, _stem(result, stem), format)


@dataclass(frozen=True)
class Written:
    """What :func:`convert_files` wrote: the table (None for an infeasible program), the summary
    file and the figures, and the summary itself."""

    summary: Summary
    table: Path | None
    summary_file: Path
    figures: tuple[Path, ...]

    @property
    def feasible(self) -> bool:
        return self.summary.feasible


class _Discard(Exception):
    """Raised inside the table writer to discard the table of an infeasible program."""


def convert_files(program: str | os.PathLike, outdir: str | os.PathLike, machine: Machine | None = None,
                  settings: Settings | None = None, *, origin_m=(0.0, 0.0, 0.0), format: str = "csv",
                  plots: str = "png", progress: Progress | None = None) -> Written:
    """Convert a program file into OUTDIR as ``orthoglide-cam convert`` does, in bounded memory.

    Streams ``STEM.<format>`` (csv, npz or mat), writes ``STEM.summary.json`` and, with ``plots``
    "png" or "pdf", the figures (also for an infeasible program: they show where). The table of
    an infeasible program is not written (nor left behind). Every file appears whole or not at
    all.
    """
    m = machine or default_machine()
    prog = read(program, m, origin_m=origin_m)
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(program).stem
    table = out / f"{stem}.{format}"
    digest = TableDigest() if plots != "none" else None  # what the figures need, in bounded memory
    try:
        with open_table_writer(table, format) as w:
            def sink(chunk: Table) -> None:
                w.write(chunk)
                if digest is not None:
                    digest.add(chunk)

            result = run(prog, m, settings or Settings(), sink=sink, progress=progress)
            if not result.feasible:
                raise _Discard
            w.summary = result.summary.to_dict()
    except _Discard:
        pass
    del prog  # (a million lines: 110 MB that the figures do not need)
    summary = result.summary.to_dict()
    summary_file = atomic_write_text(out / f"{stem}.summary.json", summary_to_json(summary))
    figures = ()
    if digest is not None and digest.rows:
        figures = tuple(write_plots(digest.table(), summary, out, stem, plots))
    return Written(result.summary, table if result.feasible else None, summary_file, figures)
