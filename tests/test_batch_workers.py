"""The local worker processes of ``batch`` under attack: a worker killed mid-program (a real
SIGKILL), ``--timeout``, SIGTERM/SIGHUP/Ctrl-C to the command (a real subprocess), the
``--jobs`` note and bounds, ``--max-rows``.

How the tests find the worker to kill, without any hook in the code: a worker converting a
program holds its table's temporary (``.STEM.csv.XXXXXXXX.tmp``) open, so the process whose
``/proc/PID/fd`` points at a temporary in the test's output folder is the worker converting
that program, caught in the middle of writing it. Linux only (``/proc``), as the tests skip.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from orthoglide_cam.batch import Status, default_jobs, run_batch
from orthoglide_cam.cli import cli, main
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Settings

pytestmark = pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs Linux /proc")

#: A small program (about 30 ms to convert).
SMALL = "G21 G90\nG01 X0 Y0 Z-100 F3000\nG01 X{x} Y20 Z-100\nM30\n"
#: 1 mm at a creeping feed: a long table (F1: about 1 s and 30 MB of csv; F0.3: 3 s, 90 MB).
CREEP = "G21 G90\nG01 X0 Y0 Z-100 F3000\nG01 X1 Y0 Z-100 F{f}\nM30\n"


def _library(root: Path, creep_feed: float, small: int = 3) -> Path:
    lib = root / "lib"
    lib.mkdir()
    (lib / "creep.ngc").write_text(CREEP.format(f=creep_feed))
    for i in range(small):
        (lib / f"p{i}.ngc").write_text(SMALL.format(x=10 * (i + 1)))
    return lib


def _holders(folder: Path) -> dict[int, str]:
    """{pid: name} of the processes holding a temporary of ``folder`` open."""
    found = {}
    for pid in (p for p in os.listdir("/proc") if p.isdigit()):
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith(str(folder)) and target.endswith(".tmp"):
                    found[int(pid)] = os.path.basename(target)
        except OSError:
            continue
    return found


def _wait_for_holder(folder: Path, prefix: str, timeout_s: float = 30.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for pid, name in _holders(folder).items():
            if name.startswith(prefix):
                return pid
        time.sleep(0.01)
    raise AssertionError(f"no process wrote {prefix}* in {folder} within {timeout_s} s")


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"  # (a zombie is dead)
    except OSError:
        return False


def _children(pid: int) -> list[int]:
    kids = []
    for p in (p for p in os.listdir("/proc") if p.isdigit()):
        try:
            with open(f"/proc/{p}/stat") as f:
                if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                    kids.append(int(p))
        except (OSError, ValueError, IndexError):
            continue
    return [k for k in kids if _alive(k)]


def _temporaries(root: Path) -> list[str]:
    return sorted(p.name for p in root.rglob("*.tmp"))


def test_a_killed_worker_fails_only_its_program_and_leaves_nothing(tmp_path):
    before = set(_children(os.getpid()))  # (processes other tests left, e.g. a Dask cluster's)
    lib = _library(tmp_path, creep_feed=0.5, small=4)
    out = tmp_path / "out"
    out.mkdir()
    (out / "creep.csv").write_text("a table of an earlier run\n")  # stale: must not stay beside "error"
    killed = []

    def killer():
        pid = _wait_for_holder(out, ".creep.csv.")
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    t = threading.Thread(target=killer, daemon=True)
    t.start()
    res = run_batch(sorted(lib.glob("*.ngc")), out, default_machine(), Settings(), jobs=2)
    t.join(5)
    assert killed, "the worker was not found"
    by = {Path(r.program).name: r for r in res.programs}
    assert by["creep.ngc"].status is Status.ERROR and by["creep.ngc"].message == "worker killed by SIGKILL"
    assert {n: r.status for n, r in by.items() if n != "creep.ngc"} == {f"p{i}.ngc": Status.OK for i in range(4)}
    assert res.counts == {"ok": 4, "infeasible": 0, "unreadable": 0, "error": 1}
    assert _temporaries(tmp_path) == []
    assert not (out / "creep.csv").exists() and not (out / "creep.summary.json").exists()
    assert "worker killed by SIGKILL" in res.summary_csv.read_text()
    assert set(_children(os.getpid())) <= before  # every worker of this batch is gone


def test_timeout_fails_the_slow_program_and_the_others_go_on(tmp_path):
    before = set(_children(os.getpid()))  # (processes other tests left, e.g. a Dask cluster's)
    lib = _library(tmp_path, creep_feed=0.1, small=3)  # creep: over 20 s without the timeout
    out = tmp_path / "out"
    t0 = time.monotonic()
    res = run_batch(sorted(lib.glob("*.ngc")), out, default_machine(), Settings(), jobs=2, timeout_s=1.5)
    assert time.monotonic() - t0 < 15
    by = {Path(r.program).name: r for r in res.programs}
    assert by["creep.ngc"].status is Status.ERROR and by["creep.ngc"].message == "timed out after 1.5 s"
    assert all(by[f"p{i}.ngc"].status is Status.OK for i in range(3))
    assert _temporaries(tmp_path) == [] and not (out / "creep.csv").exists()
    assert set(_children(os.getpid())) <= before  # every worker of this batch is gone
    # -j 1 with a timeout: one worker process all the same (the batch's own process cannot be stopped)
    one = run_batch([lib / "creep.ngc", lib / "p0.ngc"], tmp_path / "one", default_machine(), Settings(), jobs=1,
                    timeout_s=1)
    assert [r.message for r in one.programs] == ["timed out after 1 s", ""]


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "1e300", "x"])
def test_timeout_bounds(tmp_path, capsys, value):
    lib = _library(tmp_path, creep_feed=1, small=0)
    with pytest.raises(SystemExit) as e:
        main(["batch", str(lib), "-o", str(tmp_path / "o"), "--timeout", value])
    err = capsys.readouterr().err
    assert e.value.code == 2 and len(err.splitlines()) == 1 and "'--timeout'" in err, err
    assert not (tmp_path / "o").exists()


def test_timeout_with_dask_is_refused(tmp_path):
    lib = _library(tmp_path, creep_feed=1, small=0)
    r = CliRunner().invoke(cli, ["batch", str(lib), "-o", str(tmp_path / "o"), "--timeout", "5",
                                 "--dask", "tcp://127.0.0.1:1"])
    assert r.exit_code == 2
    assert r.stderr == ("orthoglide-cam: --timeout works on local worker processes only, not with --dask "
                        "(bound the tasks on the cluster instead)\n")


def test_jobs_above_the_cores_print_a_note(tmp_path):
    cores = default_jobs()
    lib = _library(tmp_path, creep_feed=1, small=cores + 1)
    (lib / "creep.ngc").unlink()
    runner = CliRunner()
    r = runner.invoke(cli, ["batch", str(lib), "-o", str(tmp_path / "a"), "-j", str(cores + 1), "-q"])
    assert r.exit_code == 0, r.stderr
    assert r.stderr == (f"orthoglide-cam: note: --jobs {cores + 1} is more than the {cores} core(s) this process may "
                        f"use: the conversions are CPU-bound, so the workers beyond {cores} add memory (over 100 MB "
                        "each), not speed\n")
    r = runner.invoke(cli, ["batch", str(lib), "-o", str(tmp_path / "b"), "-j", str(cores), "-q"])
    assert r.exit_code == 0 and r.stderr == ""
    few = runner.invoke(cli, ["batch", str(lib / "p0.ngc"), "-o", str(tmp_path / "f"), "-j", str(cores + 1), "-q"])
    assert few.exit_code == 0 and few.stderr == ""  # one program: one worker, whatever -j says
    r = runner.invoke(cli, ["batch", str(lib), "-o", str(tmp_path / "c"), "-j", "257"])
    assert r.exit_code == 2 and "'-j' / '--jobs': 257 is not in the range 1<=x<=256" in r.stderr


def test_max_rows_reaches_every_program(tmp_path):
    lib = _library(tmp_path, creep_feed=1, small=1)
    r = CliRunner().invoke(cli, ["batch", str(lib), "-o", str(tmp_path / "o"), "--max-rows", "5000", "-j", "1"])
    assert r.exit_code == 2, r.output
    rows = {Path(x.split()[0]).name: x for x in r.stdout.splitlines()[1:-1]}
    assert " unreadable " in rows["creep.ngc"] and "--max-rows is 5,000" in rows["creep.ngc"]
    assert " ok " in rows["p0.ngc"]


# --- signals to the command -----------------------------------------------------------------


# (SIGHUP takes SIGTERM's way out, cli.app.SIGNALS: its exit code and message are tested on convert,
# tests/cli/test_signals.py, and on the entry point, tests/cli/test_app.py)
@pytest.mark.parametrize("signame, to_group", [("SIGTERM", False), ("SIGINT", True)])
def test_a_signal_stops_every_worker_and_leaves_nothing(tmp_path, signame, to_group):
    """SIGTERM to the command; SIGINT to its process group, as a terminal's Ctrl-C."""
    lib = _library(tmp_path, creep_feed=0.3, small=0)
    (lib / "creep2.ngc").write_text(CREEP.format(f=0.3))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orthoglide_cam", "batch", str(lib), "-o", str(out), "-j", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        _wait_for_holder(out, ".creep")
        workers = _children(proc.pid)
        assert workers, "no worker process"
        signum = getattr(signal, signame)
        if to_group:
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signum
    by = "" if signame == "SIGINT" else f" by {signame}"
    assert stderr.splitlines() == [f"orthoglide-cam: interrupted{by}; the batch summary was not written"]
    assert stdout == ""
    deadline = time.monotonic() + 5
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not [w for w in workers if _alive(w)], "a worker outlived the batch"
    assert _temporaries(tmp_path) == []
    assert not (out / "batch_summary.csv").exists() and not (out / "creep.csv").exists()


def test_workers_die_with_a_batch_killed_outright(tmp_path):
    """SIGKILL to the command (nothing it can catch): its workers end with it (PR_SET_PDEATHSIG)."""
    lib = _library(tmp_path, creep_feed=0.3, small=0)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orthoglide_cam", "batch", str(lib), "-o", str(out), "-j", "2",
                             "--timeout", "60"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for_holder(out, ".creep")
        workers = _children(proc.pid)
        assert workers
        proc.kill()
        proc.wait(10)
        deadline = time.monotonic() + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not [w for w in workers if _alive(w)], "a worker outlived the batch"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_the_machine_file_is_never_overwritten(tmp_path):
    """A machine file that is also an output of the batch (here OUTDIR/p0.csv) is refused for
    that program (unreadable), and stays as it was."""
    lib = _library(tmp_path, creep_feed=1, small=2)
    (lib / "creep.ngc").unlink()
    out = tmp_path / "out"
    out.mkdir()
    r = CliRunner().invoke(cli, ["machine"])
    machine = out / "p0.csv"
    machine.write_text(r.stdout)
    r = CliRunner().invoke(cli, ["batch", str(lib), "-o", str(out), "--machine", str(machine), "-j", "1"])
    assert r.exit_code == 2, r.output
    rows = {Path(x.split()[0]).name: x for x in r.stdout.splitlines()[1:-1]}
    assert " unreadable " in rows["p0.ngc"] and "the machine file is also an output of this run" in rows["p0.ngc"]
    assert " ok " in rows["p1.ngc"]
    assert machine.read_text() == CliRunner().invoke(cli, ["machine"]).stdout
