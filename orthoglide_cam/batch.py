"""Batch conversion of a library of part programs, with one table of results.

:func:`collect_programs` turns files, folders and globs into a sorted list of programs;
:func:`run_batch` converts each of them exactly as ``orthoglide-cam convert`` does (the same
function, :func:`orthoglide_cam.cli.convert_program`), each into its own folder under OUTDIR
(:func:`output_folders`), on a local process pool or a Dask cluster, and writes
``batch_summary.csv`` and ``batch_summary.json``. A program that fails never stops the others:
its failure is a :class:`Status` in the :class:`BatchResult`, never an exception. It prints
nothing: the command line (``orthoglide_cam.cli``) shows the result (``docs/batch.md``).

>>> from pathlib import Path
>>> folders = output_folders([Path("lib/a/x.ngc"), Path("lib/b/x.ngc"), Path("lib/b/x.nc")], Path("out"))
>>> [f.as_posix() for f in folders.values()]
['out/a', 'out/b/x.ngc', 'out/b/x.nc']
>>> exit_code_of([Status.OK, Status.INFEASIBLE, Status.UNREADABLE])
<ExitCode.BAD_INPUT: 2>
"""

from __future__ import annotations

import csv
import glob
import io
import json
import multiprocessing
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path

from .api import convert_files
from .errors import ExitCode, InputError, OrthoglideError
from .io import atomic_write_text
from .machine import Machine
from .run import Settings, Summary

__all__ = [
    "PROGRAM_SUFFIXES", "SUMMARY_CSV", "SUMMARY_JSON", "SUMMARY_COLUMNS", "Status", "ProgramResult",
    "BatchResult", "BatchError", "collect_programs", "output_folders", "run_batch", "exit_code_of",
    "default_jobs", "DASK_CONNECT_TIMEOUT_S",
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
    settings: Settings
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


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _from_summary(job: _Job, summary: Summary) -> ProgramResult:
    peak, of = summary.peak
    first = summary.violations[0] if summary.violations else None
    if summary.feasible:
        line, message = None, ""
    elif first is None:
        line, message = None, f"{summary.violating_samples} violating sample(s)"
    else:
        line, message = first.line, first.text()
    return ProgramResult(
        program=job.program, status=Status.OK if summary.feasible else Status.INFEASIBLE, outdir=job.rel_outdir,
        cycle_time_s=summary.cycle_time_s, peak_ratio=peak, peak_of=of, feed_adherence=summary.feed_adherence,
        line=line, message=message, warnings=tuple(summary.warnings),
    )


def _convert_one(job: _Job) -> ProgramResult:
    """Convert one program as ``convert`` does; every failure becomes a status, none is raised.

    Module level, so that process pools and Dask can send it by reference.
    """
    fail = dict(program=job.program, outdir=job.rel_outdir)
    if _stop_event is not None and _stop_event.is_set():
        return ProgramResult(status=Status.ERROR, message="interrupted", **fail)
    program, outdir = job.paths()
    try:
        written = convert_files(program, outdir, job.machine, job.settings, origin_m=job.origin_m, format=job.fmt,
                                plots=job.plots)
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
    return _from_summary(job, written.summary)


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


def run_batch(programs: Sequence[str | os.PathLike], outdir: str | os.PathLike, machine: Machine, settings: Settings,
              origin: tuple[float, float, float] = (0.0, 0.0, 0.0), fmt: str = "csv", plots: str = "none",
              jobs: int | None = None, dask_address: str | None = None,
              progress: Callable[[ProgramResult], None] | None = None) -> BatchResult:
    """Convert every program as ``convert`` does into its own folder under OUTDIR; summarize.

    programs: paths (:func:`collect_programs` makes them); outputs go where
    :func:`output_folders` says. machine, settings, origin [m], fmt and plots are those of
    ``convert``. jobs: worker processes (default :func:`default_jobs`; 1 converts in this
    process); dask_address: a Dask scheduler (``tcp://host:8786``) to run on instead, where
    ``jobs`` is ignored. progress: called with each program's result as it ends.

    Every program ends with a :class:`Status`; none raises. Writes OUTDIR/batch_summary.csv and
    OUTDIR/batch_summary.json (atomically) and returns the :class:`BatchResult`. Raises
    :class:`BatchError` only if the Dask cluster cannot be used at all.
    """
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

    def done(i: int, res: ProgramResult) -> None:
        results[i] = res
        if progress is not None:
            progress(res)

    workers = min(jobs or default_jobs(), max(1, len(job_list)))
    if remote:
        _run_dask(job_list, dask_address, done)
    elif workers == 1:
        _run_inline(job_list, done)
    else:
        _run_pool(job_list, workers, done)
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


def _summary_json(result: BatchResult, settings: Settings, fmt: str, plots: str) -> str:
    doc = {
        "exit_code": int(result.exit_code),
        "counts": result.counts,
        "format": fmt,
        "plots": plots,
        "settings": asdict(settings),
        "programs": [dict(r.row(), warnings=list(r.warnings)) for r in result.programs],
    }
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"
