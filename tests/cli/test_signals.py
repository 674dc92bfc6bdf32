"""Real signals sent to a real `convert`/`check` subprocess at moments spread over its work
(reading, planning in compiled kernels, writing the table, drawing): every one exits 128 + the
signal (130 for SIGINT) with one line on stderr, and leaves in the output folder nothing but
whole output files (no `.STEM.csv.*.tmp`, no npz spool).

The signal is sent only once the child has installed its handlers (read from /proc: before
that, the interpreter is still importing the package, where Python's defaults apply; see
docs/cli.md, "Signals and pipes")."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import pytest
from test_fuzz import KERNEL_NOTICE

pytestmark = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux /proc")

SAMPLES = Path(str(resources.files("orthoglide_cam").joinpath("samples")))
PROGRAM = SAMPLES / "finishing_5axis.ngc"
ENTRY = [sys.executable, "-c", "import sys; from orthoglide_cam.cli import main; sys.argv[0] = 'orthoglide-cam'; main()"]
TIMEOUT_S = 120
STEM = PROGRAM.stem
#: Every name a finished convert may leave (the table in any format, the summary, the figures).
FINAL = {f"{STEM}.{ext}" for ext in ("csv", "npz", "mat", "summary.json", "pdf")} | {
    f"{STEM}.{fig}.png" for fig in ("tip", "joints", "limits", "path")}


def _handlers_installed(pid: int) -> bool:
    """Whether the process catches SIGTERM (main() has installed its handlers)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for row in f:
                if row.startswith("SigCgt:"):
                    return bool(int(row.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    except OSError:
        pass
    return False


def _start(args, cwd):
    p = subprocess.Popen(ENTRY + [str(a) for a in args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd)
    t0 = time.monotonic()
    while not _handlers_installed(p.pid):
        if p.poll() is not None or time.monotonic() - t0 > TIMEOUT_S:
            p.kill()
            raise AssertionError(f"never got ready: {p.communicate()}")
        time.sleep(0.002)
    return p


def _args(cmd, outdir, fmt):
    return [cmd, PROGRAM] + (["-o", outdir, "--format", fmt] if cmd == "convert" else [])


def _interrupt(tmp_path, cmd, fmt, signum, delay_s):
    """Start the command, send it `signum` after `delay_s` of its work; return its exit code,
    stderr, the names it left, its stdout and whether the signal reached it alive (a run that
    had already ended before the signal was sent is one the signal never met)."""
    out = tmp_path / f"{cmd}-{fmt}-{signum}-{delay_s:.3f}"
    out.mkdir()
    p = _start(_args(cmd, out, fmt), out)
    time.sleep(delay_s)
    delivered = p.poll() is None
    if delivered:
        p.send_signal(signum)
    try:
        stdout, err = p.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    left = {f.name for f in out.iterdir()}
    return p.returncode, err.decode(), left, stdout.decode(), delivered


def _message(signum):
    return "orthoglide-cam: interrupted\n" if signum == signal.SIGINT else \
        f"orthoglide-cam: interrupted by {signal.Signals(signum).name}\n"


def _stderr(err: str) -> str:
    """A run's stderr without the kernels' notice (printed when loading them from numba's cache
    takes over a second, as on a loaded machine: not an error)."""
    return "".join(ln for ln in err.splitlines(keepends=True) if not KERNEL_NOTICE.fullmatch(ln.rstrip("\n")))


def _assert_interrupted(res, signum, what):
    code, err, left, _, _ = res
    assert code == 128 + signum, (what, code, err)
    assert _stderr(err) == _message(signum), (what, err)
    assert left <= FINAL, (what, sorted(left - FINAL))


@pytest.mark.parametrize("cmd, fmt, signum, delay_s", [
    ("convert", "csv", signal.SIGTERM, 0.4),
    ("convert", "npz", signal.SIGHUP, 0.9),
    ("convert", "csv", signal.SIGINT, 0.2),
    ("check", "-", signal.SIGTERM, 0.3),
])
def test_a_signal_during_the_work_exits_128_plus_it_leaving_nothing(tmp_path, cmd, fmt, signum, delay_s):
    _assert_interrupted(_interrupt(tmp_path, cmd, fmt, signum, delay_s), signum, (cmd, fmt, delay_s))


def _work_time_s(tmp_path, cmd, fmt):
    """How long the command works once its handlers are in place, undisturbed (the shorter of
    two runs: the first of a series is slower)."""
    times = []
    for k in range(2):
        out = tmp_path / f"ref-{cmd}-{fmt}-{k}"
        out.mkdir()
        p = _start(_args(cmd, out, fmt), out)
        t0 = time.monotonic()
        p.communicate(timeout=TIMEOUT_S)
        assert p.returncode == 0
        times.append(time.monotonic() - t0)
    return min(times)


def _finished(res, cmd, fmt):
    """Whether a run the signal came too late for ended as an undisturbed one does."""
    code, err, left, stdout, _ = res
    err = _stderr(err)
    if cmd == "check":
        return code == 0 and err == "" and "FEASIBLE" in stdout
    return code == 0 and err == "" and {f"{STEM}.{fmt}", f"{STEM}.summary.json"} <= left <= FINAL


@pytest.mark.slow
@pytest.mark.parametrize("cmd, fmt", [("convert", "csv"), ("convert", "npz"), ("check", "-")])
def test_signals_at_random_moments_always_exit_interrupted_leaving_nothing(tmp_path, cmd, fmt):
    """12 signals per command (SIGINT, SIGTERM, SIGHUP at random) at random moments of its work
    (up to 80 % of an undisturbed run's): each one that meets the process alive is an interrupt
    leaving no temporary, or (the signal met it in its last instants) a complete run: at most 2.

    The machine's speed varies under the other tests' load, so a run may end before its signal
    is sent: that draw is not counted, and the next delays are drawn from the shorter work time
    seen, a run that finished although the signal met it too (up to 36 draws for 12 signals
    that met a live process)."""
    work = _work_time_s(tmp_path, cmd, fmt)
    rng = random.Random(f"{cmd}-{fmt}")
    met = late = 0
    for _ in range(36):
        signum = rng.choice([signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
        delay = rng.uniform(0.0, 0.8 * work)
        res = _interrupt(tmp_path, cmd, fmt, signum, delay)
        if not res[4]:
            assert _finished(res, cmd, fmt), (cmd, fmt, delay, res[:2])
            work = min(work, delay)
            continue
        met += 1
        if _finished(res, cmd, fmt):
            late += 1
            work = min(work, delay)  # (its work ended about then: the machine ran faster than measured)
        else:
            _assert_interrupted(res, signum, (cmd, fmt, delay))
        if met == 12:
            break
    assert met == 12
    assert late <= 2
