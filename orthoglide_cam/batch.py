"""Batch conversion of a library of part programs, with one table of results.

:func:`collect_programs` turns files, folders and globs into a sorted list of programs;
:func:`run_batch` converts each of them exactly as ``orthoglide-cam convert`` does (the same
function, :func:`orthoglide_cam.cli.convert_program`), each into its own folder under OUTDIR
(:func:`output_folders`), on a local process pool or a Dask cluster, and writes
``batch_summary.csv`` and ``batch_summary.json``. A program that fails never stops the others:
its failure is a :class:`Status` in the :class:`BatchResult`, never an exception.
:data:`batch_command` is the click command (``docs/batch.md``).

The command line sits on top of this module; ``cli`` imports it at module level, so this module
imports ``cli`` (and click's option sets defined there) only inside functions.

>>> from pathlib import Path
>>> folders = output_folders([Path("lib/a/x.ngc"), Path("lib/b/x.ngc"), Path("lib/b/x.nc")], Path("out"))
>>> [f.as_posix() for f in folders.values()]
['out/a', 'out/b/x.ngc', 'out/b/x.nc']
>>> exit_code_of([Status.OK, Status.INFEASIBLE, Status.UNREADABLE])
<ExitCode.BAD_INPUT: 2>
"""

from __future__ import annotations

import contextlib
import csv
import glob
import io
import json
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path

import click

from .errors import ExitCode, InputError, OrthoglideError
from .machine import JOINT_NAMES, Machine

__all__ = [
    "PROGRAM_SUFFIXES", "SUMMARY_CSV", "SUMMARY_JSON", "SUMMARY_COLUMNS", "Status", "ProgramResult",
    "BatchResult", "BatchError", "collect_programs", "output_folders", "run_batch", "exit_code_of",
    "format_table", "default_jobs", "batch_command",
]

#: File name endings searched for in folders (compared without regard to case).
PROGRAM_SUFFIXES = (".ngc", ".nc", ".tap", ".gcode")
#: The summary files, at the top of OUTDIR.
SUMMARY_CSV = "batch_summary.csv"
SUMMARY_JSON = "batch_summary.json"
#: Columns of batch_summary.csv, in order (docs/batch.md explains each).
SUMMARY_COLUMNS = ("program", "status", "cycle_time_s", "peak_ratio", "peak_of", "feed_adherence", "line",
                   "message", "outdir")
#: Characters that make an input a glob pattern rather than a file or folder name.
_GLOB_CHARS = frozenset("*?[")
#: Exit code after Ctrl-C (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130
#: Width of the program column of the terminal table, at most (longer names are cut on the left).
_TABLE_PROGRAM_WIDTH = 48


class Status(str, Enum):
    """What became of one program."""

    OK = "ok"  #: table and summary written
    INFEASIBLE = "infeasible"  #: read and planned, but not within the machine's limits (exit 1)
    UNREADABLE = "unreadable"  #: the program (or its file) could not be read (exit 2)
    ERROR = "error"  #: anything else went wrong while converting it (exit 2)


class BatchError(OrthoglideError):
    """The batch itself cannot run (no Dask, unreachable scheduler). Exit code 2."""

    exit_code = ExitCode.BAD_INPUT


@dataclass(frozen=True)
class ProgramResult:
    """One row of the batch summary.

    ``peak_ratio`` is the largest of every joint's peak |speed| and |acceleration| as a fraction
    of its limit, and ``peak_of`` names it ("rho3 acceleration"). ``line`` and ``message`` are
    the first problem: the first violation in time (infeasible), the reader's one-line
    ``FILE:LINE:COL: message`` (unreadable), or the exception (error); empty for ok programs.
    ``outdir`` is the folder of the program's outputs, relative to the batch's OUTDIR.
    """

    program: str
    status: Status
    outdir: str
    cycle_time_s: float | None = None
    peak_ratio: float | None = None
    peak_of: str = ""
    feed_adherence: float | None = None
    line: int | None = None
    message: str = ""
    warnings: tuple[str, ...] = ()

    def row(self) -> dict:
        """The summary columns (:data:`SUMMARY_COLUMNS`) as plain JSON values."""
        d = asdict(self)
        d["status"] = self.status.value
        return {k: d[k] for k in SUMMARY_COLUMNS}


@dataclass(frozen=True)
class BatchResult:
    """A finished batch: one :class:`ProgramResult` per program, in the programs' order."""

    programs: tuple[ProgramResult, ...]
    outdir: Path
    summary_csv: Path
    summary_json: Path
    counts: dict[str, int] = field(default_factory=dict)

    @property
    def exit_code(self) -> ExitCode:
        """0 every program ok; 1 some infeasible; 2 some unreadable or failed (2 wins over 1)."""
        return exit_code_of(r.status for r in self.programs)


def exit_code_of(statuses: Iterable[Status]) -> ExitCode:
    """The batch's exit code from its programs' statuses (2 wins over 1 wins over 0)."""
    st = set(statuses)
    if st & {Status.UNREADABLE, Status.ERROR}:
        return ExitCode.BAD_INPUT
    if Status.INFEASIBLE in st:
        return ExitCode.INFEASIBLE
    return ExitCode.OK


# --- which programs, and where their outputs go ---------------------------------------------


def _is_program(p: Path) -> bool:
    return p.is_file() and p.suffix.lower() in PROGRAM_SUFFIXES


def _in_folder(folder: Path) -> list[Path]:
    found = [p for p in folder.rglob("*") if _is_program(p)]
    if not found:
        raise InputError(f"no {', '.join(PROGRAM_SUFFIXES)} program in this folder", file=str(folder))
    return found


def collect_programs(inputs: Iterable[str | os.PathLike]) -> list[Path]:
    """The programs named by files, folders and glob patterns: sorted, each once.

    A file is taken whatever its name ends with; a folder is searched recursively for
    :data:`PROGRAM_SUFFIXES`; a pattern (``*``, ``?``, ``[``; ``**`` spans folders) takes the
    files it matches and searches the folders it matches. Paths stay as given (relative ones
    relative to the working folder), sorted by their text; one file reached twice (also through
    a symbolic link) is kept once. Raises :class:`InputError` for an input that names nothing:
    a missing file or folder, a folder without programs, a pattern matching nothing.
    """
    found: list[Path] = []
    for item in inputs:
        text = os.fspath(item)
        p = Path(text)
        if p.is_dir():
            found += _in_folder(p)
        elif p.is_file():
            found.append(p)
        elif _GLOB_CHARS & set(text):
            matches = sorted(glob.glob(text, recursive=True))
            hits = [Path(m) for m in matches if Path(m).is_file()]
            for m in matches:
                if Path(m).is_dir():
                    hits += [q for q in Path(m).rglob("*") if _is_program(q)]
            if not hits:
                raise InputError("no program matches this pattern", file=text)
            found += hits
        else:
            raise InputError("no such file or folder", file=text)
    seen: set[str] = set()
    unique: list[Path] = []
    for p in sorted(found, key=str):
        key = os.path.realpath(p)
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return unique


def output_folders(programs: Sequence[Path], outdir: Path) -> dict[Path, Path]:
    """Where each program's outputs go: OUTDIR plus the program's folder below the common one.

    The programs' folders are taken relative to the deepest folder that holds them all, and that
    layout is mirrored under OUTDIR; programs that all live in one folder write straight into
    OUTDIR, as ``convert -o OUTDIR`` would. Programs of one folder whose stems clash
    (``x.ngc``, ``x.nc``), and a top-level program whose stem is ``batch_summary``, go one level
    deeper, into a folder named after the whole file name (``x.nc/``), so nothing overwrites
    anything. Returns {program: folder}.
    """
    if not programs:
        return {}
    parents = [Path(os.path.abspath(p)).parent for p in programs]
    try:
        common = Path(os.path.commonpath([str(d) for d in parents]))
        rel = [d.relative_to(common) for d in parents]
    except ValueError:  # no common folder (different drives): keep the whole path
        rel = [Path(*d.parts[1:]) for d in parents]
    stems: dict[tuple[Path, str], int] = {}
    for r, p in zip(rel, programs):
        stems[(r, p.stem)] = stems.get((r, p.stem), 0) + 1
    out: dict[Path, Path] = {}
    for r, p in zip(rel, programs):
        clash = stems[(r, p.stem)] > 1 or (r == Path(".") and p.stem == Path(SUMMARY_CSV).stem)
        out[p] = outdir / r / p.name if clash else outdir / r
    return out


# --- one program ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Job:
    """Everything a worker needs to convert one program (picklable: plain values only)."""

    program: str  #: as the user named it (relative to ``cwd``)
    outdir: str  #: the program's output folder (relative to ``cwd``)
    rel_outdir: str  #: the same, relative to the batch's OUTDIR, for the summary
    machine: Machine
    settings: object
    origin_m: tuple[float, float, float]
    fmt: str
    plots: str
    cwd: str | None = None  #: the submitting process's working folder (Dask), None locally

    def paths(self) -> tuple[str, str]:
        """Program and output folder as this worker must open them.

        As given where the worker runs in the submitter's working folder (local processes, a
        LocalCluster), so that every output is byte-identical to ``convert``'s, the program's
        name in STEM.summary.json included; made absolute otherwise (a remote Dask worker).
        """
        if self.cwd is None or os.getcwd() == self.cwd:
            return self.program, self.outdir
        return os.path.join(self.cwd, self.program), os.path.join(self.cwd, self.outdir)


class _Discard(io.TextIOBase):
    """A text stream that drops what it is given."""

    def write(self, s: str) -> int:
        return len(s)


_silence_lock = threading.Lock()
_silence_depth = 0
_silence_saved: tuple = ()


@contextlib.contextmanager
def _silenced():
    """Drop stdout and stderr while converting: the summary tells the first problem of each.

    ``convert_program`` prints an infeasible program's violations even when quiet. Counted, so
    that threads of one process (a Dask worker) that overlap restore the real streams last.
    """
    global _silence_depth, _silence_saved
    with _silence_lock:
        if _silence_depth == 0:
            _silence_saved = (sys.stdout, sys.stderr)
            sys.stdout = sys.stderr = _Discard()
        _silence_depth += 1
    try:
        yield
    finally:
        with _silence_lock:
            _silence_depth -= 1
            if _silence_depth == 0:
                sys.stdout, sys.stderr = _silence_saved


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _first_violation(summary: dict) -> tuple[int | None, str]:
    v = summary.get("violations") or []
    if not v:
        return None, f"{summary.get('violating_samples', 0)} violating sample(s)"
    rec = v[0]
    if rec["quantity"] == "reach":
        return int(rec["line"]), "out of reach of the legs"
    unit = f" {rec['unit']}" if rec.get("unit") else ""
    when = "programmed pose" if rec.get("time_s") is None else f"t = {rec['time_s']:.4f} s"
    return int(rec["line"]), (f"{rec['quantity']} {rec['value']:.6g}{unit} beyond its limit "
                              f"{rec['limit']:.6g}{unit} ({when})")


def _peak(summary: dict) -> tuple[float | None, str]:
    best, of = None, ""
    for joint in JOINT_NAMES:
        rec = summary.get("peak_ratio", {}).get(joint)
        if not rec:
            continue
        for q in ("speed", "acceleration"):
            if best is None or rec[q] > best:
                best, of = float(rec[q]), f"{joint} {q}"
    return best, of


def _from_summary(job: _Job, code: int, summary: dict) -> ProgramResult:
    peak, of = _peak(summary)
    line, message = (None, "") if code == ExitCode.OK else _first_violation(summary)
    fa = summary.get("feed_adherence")
    return ProgramResult(
        program=job.program, status=Status.OK if code == ExitCode.OK else Status.INFEASIBLE,
        outdir=job.rel_outdir,
        cycle_time_s=None if summary["cycle_time_s"] is None else float(summary["cycle_time_s"]),
        peak_ratio=peak, peak_of=of,
        feed_adherence=None if fa is None else float(fa), line=line, message=message,
        warnings=tuple(str(w) for w in summary.get("warnings", [])),
    )


def _convert_one(job: _Job) -> ProgramResult:
    """Convert one program as ``convert`` does; every failure becomes a status, none is raised.

    Module level, so that process pools and Dask can send it by reference.
    """
    from .cli import convert_program

    fail = dict(program=job.program, outdir=job.rel_outdir)
    if _stop_event is not None and _stop_event.is_set():
        return ProgramResult(status=Status.ERROR, message="interrupted", **fail)
    program, outdir = job.paths()
    try:
        with _silenced():
            code, summary = convert_program(program, Path(outdir), job.machine, job.settings,
                                            job.origin_m, job.fmt, job.plots, True)
    except InputError as e:
        return ProgramResult(status=Status.UNREADABLE, line=e.line, message=_one_line(e), **fail)
    except OSError as e:
        # The program's own file: unreadable, as convert's exit code 2 says. Anything else
        # (the output folder, a full disk) is an error of the run, not of the program.
        mine = e.filename is not None and os.path.abspath(os.fspath(e.filename)) == os.path.abspath(program)
        name = e.filename if e.filename is not None else program
        return ProgramResult(status=Status.UNREADABLE if mine else Status.ERROR,
                             message=_one_line(f"{name}: {e.strerror or e}"), **fail)
    except Exception as e:  # noqa: BLE001 - a batch reports every failure and goes on
        return ProgramResult(status=Status.ERROR, message=_one_line(f"{type(e).__name__}: {e}"), **fail)
    return _from_summary(job, code, summary)


# --- the batch ------------------------------------------------------------------------------


def default_jobs() -> int:
    """Worker processes by default: the cores this process may run on (os.cpu_count otherwise)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _failed_run(job: _Job, e: BaseException) -> ProgramResult:
    """A job whose worker died or could not run it (the pool broke, the cluster lost it)."""
    return ProgramResult(program=job.program, status=Status.ERROR, outdir=job.rel_outdir,
                         message=_one_line(f"{type(e).__name__}: {e}" if str(e) else type(e).__name__))


def _run_inline(jobs: list[_Job], done: Callable[[int, ProgramResult], None]) -> None:
    for i, job in enumerate(jobs):
        done(i, _convert_one(job))


#: Set in pool workers when the batch is interrupted: jobs that have not started yet return at once.
_stop_event = None


def _init_worker(stop_event) -> None:
    global _stop_event
    _stop_event = stop_event


def _run_pool(jobs: list[_Job], workers: int, done: Callable[[int, ProgramResult], None]) -> None:
    """Run the jobs on a process pool; on an interrupt, stop at once and re-raise.

    On KeyboardInterrupt the jobs not yet started are cancelled (and any already queued to a
    worker return at once, through the stop event); the running ones end with the
    KeyboardInterrupt that Ctrl-C also sends to the workers, their writers removing their
    temporary files. (Not ``with ProcessPoolExecutor``: its exit would undo the cancelling.)
    """
    ctx = multiprocessing.get_context()
    stop = ctx.Event()
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(stop,))
    futures = {}
    try:
        futures = {pool.submit(_convert_one, job): i for i, job in enumerate(jobs)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - BrokenProcessPool, unpicklable result
                res = _failed_run(jobs[i], e)
            done(i, res)
    except BaseException:
        stop.set()
        for fut in futures:
            fut.cancel()
        raise
    finally:
        pool.shutdown(wait=True)


#: How long to wait for the Dask scheduler to answer [s].
DASK_CONNECT_TIMEOUT_S = 10


def _run_dask(jobs: list[_Job], address: str, done: Callable[[int, ProgramResult], None]) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise BatchError("--dask needs Dask distributed: pip install 'orthoglide-cam[dask]'") from None
    try:
        client = Client(address, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as e:
        raise BatchError(_one_line(f"cannot reach the Dask scheduler at {address}: {e}")) from None
    futures = []
    try:
        futures = client.map(_convert_one, jobs, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in dask_completed(futures):
            i = index[fut.key]
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - a lost worker, KilledWorker
                res = _failed_run(jobs[i], e)
            done(i, res)
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        client.close()


def _progress_bar(total: int, enabled: bool):
    """The package's progress bar counting programs on stderr (a terminal only), if it has one."""
    if not enabled:
        return None
    try:
        from .progress import Progress
    except ImportError:  # pragma: no cover - the bar is a nicety
        return None
    return Progress(total, "batch", enabled=None, unit="programs")


def run_batch(programs: Sequence[str | os.PathLike], outdir: str | os.PathLike, machine: Machine, settings,
              origin: tuple[float, float, float] = (0.0, 0.0, 0.0), fmt: str = "csv", plots: str = "none",
              jobs: int | None = None, dask_address: str | None = None, progress: bool = True) -> BatchResult:
    """Convert every program as ``convert`` does into its own folder under OUTDIR; summarize.

    programs: paths (:func:`collect_programs` makes them); outputs go where
    :func:`output_folders` says. machine, settings, origin [m], fmt and plots are those of
    ``convert``. jobs: worker processes (default :func:`default_jobs`; 1 converts in this
    process); dask_address: a Dask scheduler (``tcp://host:8786``) to run on instead, where
    ``jobs`` is ignored. progress: a bar counting programs on stderr when it is a terminal.

    Every program ends with a :class:`Status`; none raises. Writes OUTDIR/batch_summary.csv and
    OUTDIR/batch_summary.json (atomically) and returns the :class:`BatchResult`. Raises
    :class:`BatchError` only if the Dask cluster cannot be used at all.
    """
    from .output import atomic_write_text

    outdir = Path(outdir)
    progs = [Path(p) for p in programs]
    folders = output_folders(progs, outdir)
    remote = dask_address is not None
    job_list = [
        _Job(program=os.fspath(p), outdir=os.fspath(folders[p]), rel_outdir=os.path.relpath(folders[p], outdir),
             machine=machine, settings=settings, origin_m=tuple(float(v) for v in origin), fmt=fmt, plots=plots,
             cwd=os.getcwd() if remote else None)
        for p in progs
    ]
    results: list[ProgramResult | None] = [None] * len(job_list)
    bar = _progress_bar(len(job_list), progress)

    def done(i: int, res: ProgramResult) -> None:
        results[i] = res
        if bar is not None:
            bar.update(1)

    workers = min(jobs or default_jobs(), max(1, len(job_list)))
    try:
        if remote:
            _run_dask(job_list, dask_address, done)
        elif workers == 1:
            _run_inline(job_list, done)
        else:
            _run_pool(job_list, workers, done)
    finally:
        if bar is not None:
            bar.close()
    rows = tuple(r if r is not None else _failed_run(j, RuntimeError("never ran"))
                 for r, j in zip(results, job_list))
    counts = {s.value: sum(r.status is s for r in rows) for s in Status}
    outdir.mkdir(parents=True, exist_ok=True)
    result = BatchResult(programs=rows, outdir=outdir, summary_csv=outdir / SUMMARY_CSV,
                         summary_json=outdir / SUMMARY_JSON, counts=counts)
    atomic_write_text(result.summary_csv, _summary_csv(rows))
    atomic_write_text(result.summary_json, _summary_json(result, settings, fmt, plots))
    return result


def _summary_csv(rows: Sequence[ProgramResult]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_COLUMNS)
    for r in rows:
        w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in r.row().values()])
    return buf.getvalue()


def _summary_json(result: BatchResult, settings, fmt: str, plots: str) -> str:
    doc = {
        "exit_code": int(result.exit_code),
        "counts": result.counts,
        "format": fmt,
        "plots": plots,
        "settings": asdict(settings) if hasattr(settings, "__dataclass_fields__") else None,
        "programs": [dict(r.row(), warnings=list(r.warnings)) for r in result.programs],
    }
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


# --- the terminal table ---------------------------------------------------------------------


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{v * 100:.1f}"


def format_table(result: BatchResult) -> str:
    """The summary as a terminal table, one program a line, then the counts and the exit code."""
    width = min(_TABLE_PROGRAM_WIDTH, max([len("program")] + [len(r.program) for r in result.programs]))

    def name(s: str) -> str:
        return s if len(s) <= width else "..." + s[-(width - 3):]

    head = f"{'program':<{width}}  {'status':<10}  {'cycle [s]':>9}  {'peak [%]':>8}  {'feed [%]':>8}  first problem"
    lines = [head]
    for r in result.programs:
        ct = "-" if r.cycle_time_s is None else f"{r.cycle_time_s:.3f}"
        where = f"line {r.line}: " if r.line is not None and r.status is Status.INFEASIBLE else ""
        lines.append(f"{name(r.program):<{width}}  {r.status.value:<10}  {ct:>9}  {_pct(r.peak_ratio):>8}  "
                     f"{_pct(r.feed_adherence):>8}  {where}{r.message}".rstrip())
    c = result.counts
    lines.append(f"{len(result.programs)} program(s): " + ", ".join(f"{c.get(s.value, 0)} {s.value}" for s in Status)
                 + f"; exit code {int(result.exit_code)}; summary in {result.summary_csv} and "
                 f"{result.summary_json.name}")
    return "\n".join(lines)


# --- the command ----------------------------------------------------------------------------


class _BatchCommand(click.Command):
    """A click command that adds ``cli.planning_options`` the first time its parameters are used.

    ``cli`` imports this module at module level, so the options defined there cannot be applied
    when this module is imported; they are fetched on first use instead.
    """

    _planning_added = False

    @property
    def params(self) -> list:
        if not self._planning_added:
            self._planning_added = True
            from .cli import planning_options

            holder = planning_options(lambda: None)
            self._params.extend(reversed(holder.__click_params__))
        return self._params

    @params.setter
    def params(self, value: list) -> None:
        self._params = value


@click.command("batch", cls=_BatchCommand, short_help="Convert many programs in parallel; one summary table.")
@click.argument("inputs", nargs=-1, required=True, metavar="PROGRAMS...")
@click.option("-o", "--outdir", type=click.Path(file_okay=False), required=True,
              help="Folder for every program's outputs and batch_summary.csv/.json.")
@click.option("--format", "fmt", type=click.Choice(["csv", "npz", "mat"]), default="csv", show_default=True,
              help="Table format, as for convert.")
@click.option("--plots", type=click.Choice(["png", "pdf", "none"]), default="none", show_default=True,
              help="Plots of each feasible program, as for convert (none by default: they take longer "
                   "than the conversion).")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None, metavar="N",
              help="Worker processes; default: the number of cores. 1 converts in this process.")
@click.option("--dask", "dask_address", default=None, metavar="ADDRESS",
              help="Run the conversions on a Dask distributed cluster (tcp://host:8786) instead of "
                   "local processes; needs pip install 'orthoglide-cam[dask]' and OUTDIR and the "
                   "programs on a filesystem the workers share.")
def batch_command(inputs, outdir, fmt, plots, jobs, dask_address, planner, rate_hz, speed_scale, tolerance_mm,
                  origin, no_approach, quiet, machine_file):
    """Convert every program of PROGRAMS (files, folders, globs) as convert does; one summary.

    Folders are searched recursively for .ngc, .nc, .tap and .gcode files. Each program writes
    its own STEM.<format> and STEM.summary.json under OUTDIR, mirroring the programs' folders
    below the one they share (docs/batch.md). A failing program never stops the others. At the
    end a table is printed and written as OUTDIR/batch_summary.csv and batch_summary.json:
    status (ok, infeasible, unreadable, error), cycle time, peak ratio, feed adherence and the
    first error or violation with its line.

    \b
    Example:
      orthoglide-cam batch library/ extra/*.ngc -o results -j 4 --speed-scale 0.5
    Exit codes: 0 every program converted; 1 some program cannot run within the machine's
    limits; 2 some program could not be read or converted, or bad input or usage (2 wins over 1).
    """
    from .cli import _machine, _parse_origin, _settings

    m = _machine(machine_file)
    settings = _settings(planner, rate_hz, speed_scale, tolerance_mm, no_approach)
    origin_m = _parse_origin(origin)
    programs = collect_programs(inputs)
    try:
        result = run_batch(programs, Path(outdir), m, settings, origin_m, fmt, plots, jobs, dask_address,
                           progress=not quiet)
    except KeyboardInterrupt:
        # Not click's "Aborted!" with exit code 1, which means "infeasible" here.
        click.echo("orthoglide-cam: interrupted; the batch summary was not written", err=True)
        sys.exit(EXIT_INTERRUPTED)
    if quiet:
        for r in result.programs:
            if r.status is not Status.OK:
                where = f":{r.line}" if r.line is not None and r.status is Status.INFEASIBLE else ""
                click.echo(f"{r.program}{where}: {r.status.value}: {r.message}", err=True)
    else:
        click.echo(format_table(result))
    sys.exit(int(result.exit_code))
