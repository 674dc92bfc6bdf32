"""``batch --dask`` against hostile and failing peers, all on 127.0.0.1: a port that accepts and
stays silent (refused within the connect timeout, not a hang), a server that is not Dask (one
line, not ``MemoryError 3.07 EiB``), and a ``LocalCluster`` of worker processes one of which is
killed (SIGKILL) in the middle of a program: the batch ends, every program ends ok (Dask runs the
lost one again elsewhere), and the lost attempt's temporaries are removed.

The test extra installs ``dask[distributed]``, so these run in CI.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import pytest

from orthoglide_cam.batch import BatchError, Status, probe_scheduler, run_batch
from orthoglide_cam.cli import main
from orthoglide_cam.machine import default_machine
from orthoglide_cam.run import Settings

distributed = pytest.importorskip("distributed")

from test_batch_workers import CREEP, SMALL, _temporaries, _wait_for_holder  # noqa: E402


class _Server:
    """A TCP server on 127.0.0.1 that accepts and then stays silent, or answers like HTTP."""

    def __init__(self, mode: str):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.mode, self.conns, self.stop = mode, [], threading.Event()
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while not self.stop.is_set():
            try:
                c, _ = self.sock.accept()
            except OSError:
                continue
            self.conns.append(c)
            if self.mode == "http":
                c.settimeout(1)
                try:
                    c.recv(1024)
                    c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n" * 4)
                except OSError:
                    pass

    def close(self):
        self.stop.set()
        self.thread.join(2)
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.fixture()
def server(request):
    s = _Server(request.param)
    yield s
    s.close()


@pytest.fixture()
def lib(tmp_path) -> Path:
    d = tmp_path / "lib"
    d.mkdir()
    for i in range(3):
        (d / f"p{i}.ngc").write_text(SMALL.format(x=10 * (i + 1)))
    return d


@pytest.mark.parametrize("server", ["silent"], indirect=True)
def test_a_silent_port_times_out(server, lib, tmp_path):
    t0 = time.monotonic()
    with pytest.raises(BatchError) as e:
        run_batch(sorted(lib.glob("*.ngc")), tmp_path / "o", default_machine(), Settings(), dask_address=server.address,
                  dask_timeout_s=1.0)
    assert time.monotonic() - t0 < 5
    assert str(e.value) == f"cannot reach the Dask scheduler at {server.address}: no answer within 1 s"
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize("server", ["silent"], indirect=True)
def test_a_silent_port_times_out_within_the_documented_10_s(server, lib, tmp_path, capsys):
    t0 = time.monotonic()
    with pytest.raises(SystemExit) as e:
        main(["batch", str(lib), "-o", str(tmp_path / "o"), "--dask", server.address])
    assert e.value.code == 2 and time.monotonic() - t0 < 12
    assert capsys.readouterr().err == (f"orthoglide-cam: cannot reach the Dask scheduler at {server.address}: "
                                       "no answer within 10 s\n")


@pytest.mark.parametrize("server", ["http"], indirect=True)
def test_a_server_that_is_not_dask_is_refused_in_one_line(server, lib, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["batch", str(lib), "-o", str(tmp_path / "o"), "--dask", server.address])
    assert e.value.code == 2
    assert capsys.readouterr().err == f"orthoglide-cam: {server.address} does not answer as a Dask scheduler\n"


def test_a_worker_address_is_not_a_scheduler():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:
        assert probe_scheduler(cluster.scheduler_address, 5)["type"] == "Scheduler"
        worker = next(iter(cluster.scheduler_info["workers"]))
        with pytest.raises(BatchError) as e:
            probe_scheduler(worker, 5)
    assert str(e.value) == f"{worker} is a Dask Worker, not a scheduler"


@pytest.mark.slow  # a Dask cluster and a worker killed (about 8 s)
def test_a_worker_lost_mid_program(lib, tmp_path):
    """Two worker processes; the one converting creep.ngc is killed while it writes the table."""
    (lib / "creep.ngc").write_text(CREEP.format(f=1))
    progs = sorted(lib.glob("*.ngc"))
    local = run_batch(progs, tmp_path / "local", default_machine(), Settings(), jobs=1)
    out = tmp_path / "dask"
    killed = []

    def killer():
        pid = _wait_for_holder(out, ".creep.csv.", timeout_s=60)
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:
        t = threading.Thread(target=killer, daemon=True)
        t.start()
        res = run_batch(progs, out, default_machine(), Settings(), dask_address=cluster.scheduler_address)
        t.join(5)
    assert killed, "the worker was not found"
    assert [r.status for r in res.programs] == [Status.OK] * 4
    assert res.programs == local.programs
    assert _temporaries(tmp_path) == []
    assert (out / "creep.csv").read_bytes() == (tmp_path / "local" / "creep.csv").read_bytes()


if sys.platform != "linux":  # pragma: no cover
    pytestmark = pytest.mark.skip(reason="needs Linux /proc")


def test_sigterm_stops_the_running_dask_tasks(lib, tmp_path):
    """SIGTERM to ``batch --dask`` while a worker converts: the task stops (its temporaries
    removed), nothing is written after the command ended, exit 143."""
    import subprocess

    (lib / "creep.ngc").write_text(CREEP.format(f=0.3))  # about 3 s of writing
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:
        proc = subprocess.Popen([sys.executable, "-m", "orthoglide_cam", "batch", str(lib), "-o", str(out),
                                 "--dask", cluster.scheduler_address], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        try:
            _wait_for_holder(out, ".creep.csv.", timeout_s=60)
            proc.send_signal(signal.SIGTERM)
            _, stderr = proc.communicate(timeout=20)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert proc.returncode == 143
        assert stderr.splitlines() == ["orthoglide-cam: interrupted by SIGTERM; the batch summary was not written"]
        time.sleep(1.0)  # (a task still running would go on writing)
        assert _holders_in(out) == {} and _temporaries(tmp_path) == []
    assert not (out / "creep.csv").exists() and not (out / "batch_summary.csv").exists()


def _holders_in(folder: Path) -> dict:
    from test_batch_workers import _holders

    return _holders(folder)
