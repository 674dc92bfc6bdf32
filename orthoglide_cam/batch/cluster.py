"""Programs on a Dask distributed cluster.

Before anything is sent, :func:`probe_scheduler` asks the address who it is, within
``timeout_s`` in all (Dask's own connect waits forever for the answer of a port that accepts
and stays silent, and reads a non-Dask server's first bytes as a frame length: ``MemoryError
3.07 EiB``); anything but a Dask scheduler is refused in one line.

A worker lost while converting is Dask's to handle: it runs the program again elsewhere, up to
``distributed.scheduler.allowed-failures`` times, then fails it (``KilledWorker``: the program's
status is error, "worker lost"). The lost attempts' temporaries are removed at the end, as
the scheduler names the tasks whose workers died. An interrupt stops every conversion still
running (a distributed ``Event`` that each checks as it goes) before the client closes.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable, Sequence

from .jobs import Job, Stopped, convert_one, failed_run, remove_leftovers
from .results import BatchError, ProgramResult, one_line

__all__ = ["run_dask", "probe_scheduler", "DASK_CONNECT_TIMEOUT_S"]

#: How long to wait for the Dask scheduler to answer [s].
DASK_CONNECT_TIMEOUT_S = 10
#: How often a running conversion asks whether the batch was interrupted [s].
_STOP_CHECK_S = 0.25
#: How long an interrupted batch waits for the running conversions to stop [s].
_STOP_WAIT_S = 10.0


def probe_scheduler(address: str, timeout_s: float = DASK_CONNECT_TIMEOUT_S) -> dict:
    """Connect to ``address`` and ask its identity, within ``timeout_s`` in all; returns it.

    Raises BatchError: "cannot reach the Dask scheduler at ADDRESS: ..." (refused, no answer
    within the time), "ADDRESS does not answer as a Dask scheduler" (another server), "ADDRESS
    is a Dask Worker, not a scheduler".
    """
    import asyncio  # (here: asyncio and the ssl it loads are 10 MB that no other command needs)

    from distributed.comm import connect
    from distributed.security import Security

    async def ask():
        args = Security().get_connection_args("client")
        # (Dask's connect overruns its own timeout by its last back-off: 0.7 s in 10 s)
        comm = await connect(address, timeout=0.9 * timeout_s, **args)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        reply = asyncio.run(asyncio.wait_for(ask(), timeout_s))
    except (TimeoutError, asyncio.TimeoutError):
        raise BatchError(f"cannot reach the Dask scheduler at {address}: no answer within {timeout_s:g} s") from None
    except OSError as e:
        raise BatchError(one_line(f"cannot reach the Dask scheduler at {address}: {e}")) from None
    except ValueError as e:  # a malformed address
        raise BatchError(one_line(f"not a Dask scheduler address: {address}: {e}")) from None
    except Exception:  # noqa: BLE001 - MemoryError, a decoding error: what another server's bytes give
        raise BatchError(f"{address} does not answer as a Dask scheduler") from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        if isinstance(kind, str) and kind:
            raise BatchError(one_line(f"{address} is a Dask {kind}, not a scheduler"))
        raise BatchError(f"{address} does not answer as a Dask scheduler")
    return reply


def _convert_remote(job: Job, stop: str) -> ProgramResult:
    """A Dask task: :func:`convert_one`, ended early once the batch's Event ``stop`` is set."""
    from distributed import Event

    event = Event(stop)
    if event.is_set():
        return failed_run(job, "interrupted")
    last = [time.monotonic()]

    def check(_share: float) -> None:
        now = time.monotonic()
        if now - last[0] >= _STOP_CHECK_S:
            last[0] = now
            if event.is_set():
                raise Stopped()

    return convert_one(job, progress=check)


def _suspicious(keys, dask_scheduler=None) -> list:
    """(Run on the scheduler.) The keys among ``keys`` whose worker died while running them."""
    tasks = dask_scheduler.tasks
    return [k for k in keys if k in tasks and tasks[k].suspicious > 0]


def _lost_message(e: BaseException) -> str:
    name = type(e).__name__
    text = f"{name}: {e}" if str(e) else name
    return f"worker lost: {text}" if name == "KilledWorker" else text


def run_dask(jobs: Sequence[Job], address: str, done: Callable[[int, ProgramResult], None], *,
             timeout_s: float = DASK_CONNECT_TIMEOUT_S) -> None:
    """Run the jobs on the Dask scheduler at ``address``; ``done(i, result)`` as each ends."""
    try:
        from distributed import Client, Event
        from distributed import as_completed as dask_completed
    except ImportError:
        raise BatchError("--dask needs Dask distributed: pip install 'orthoglide-cam[dask]'") from None
    probe_scheduler(address, timeout_s)
    try:
        client = Client(address, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError) as e:
        raise BatchError(one_line(f"cannot reach the Dask scheduler at {address}: {e}")) from None
    stop = f"orthoglide-cam-stop-{uuid.uuid4().hex}"
    futures = []
    failed: set[int] = set()
    try:
        futures = client.map(_convert_remote, jobs, stop=stop, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in dask_completed(futures):
            i = index[fut.key]
            try:
                res = fut.result()
            except Exception as e:  # noqa: BLE001 - a lost worker (KilledWorker), a task that cannot run
                res = failed_run(jobs[i], _lost_message(e))
                failed.add(i)
            done(i, res)
        _clean_lost(client, futures, index, jobs, failed)
    except BaseException:
        _stop_all(client, Event, stop, futures)
        raise
    finally:
        client.close()


def _clean_lost(client, futures, index, jobs: Sequence[Job], failed: set[int]) -> None:
    """Remove what the attempts of lost workers left; the files of the programs that failed."""
    try:
        lost = client.run_on_scheduler(_suspicious, keys=[f.key for f in futures])
    except Exception:  # noqa: BLE001 - an old scheduler: at least the failed ones
        lost = []
    for i in sorted({index[k] for k in lost if k in index} | failed):
        remove_leftovers(jobs[i], outputs=i in failed)


def _stop_all(client, event_type, stop: str, futures) -> None:
    """Interrupted: have every running conversion stop (its writers clean up), then cancel."""
    try:
        event_type(stop, client=client).set()
        deadline = time.monotonic() + _STOP_WAIT_S
        while any(not f.done() for f in futures) and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        client.cancel(futures)
