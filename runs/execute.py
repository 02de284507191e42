"""Where independent jobs run: local worker processes or an existing Dask cluster, behind one
call. No scheduler, queue or RPC of our own: concurrent.futures' process pool and
dask.distributed do that.

    for index, outcome in Execution(workers=2).map_unordered(fn, items): ...

`outcome` is fn(items[index]) or the exception it raised (or the pool's, when a worker process
died). A `Stop` passed to map_unordered (set from a signal handler) ends the map early: queued
jobs are cancelled, running ones get GRACE_S to finish, then local workers are killed (Dask
cannot stop a running task: it finishes on its worker). On Dask, a cluster without a worker
for worker_timeout_s ends the map with a NoWorkers outcome for every pending job. Every worker
process runs one job at a time with cores // workers threads for numba
and BLAS, so jobs on different workers do not compete for cores (and CPU times stay honest).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from urllib.parse import urlsplit

from ..models.errors import PathlifeError

THREAD_VARIABLES = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: How long running jobs may take to finish after a stop before their workers are killed [s].
GRACE_S = 3.0
#: How often the waits wake to look at the stop request and the cluster [s].
POLL_S = 0.2
#: The schemes of a Dask scheduler address pathlife connects to.
DASK_SCHEMES = ("tcp", "tls")
#: How long connecting to a scheduler may take before it is called unreachable [s].
CONNECT_TIMEOUT_S = 5.0
#: How long fetching a finished Dask task's result may take before the task counts as pending
#: again (its worker died holding the result, and the scheduler runs it again) [s].
FETCH_TIMEOUT_S = 5.0


class Stop(threading.Event):
    """A request to end a map early; `signum` is the signal that asked for it (0: none)."""

    signum: int = 0

    def request(self, signum: int) -> None:
        self.signum = signum
        self.set()


class NoWorkers(PathlifeError):
    """The Dask cluster had no worker for longer than the execution's worker timeout."""


def _ignore_interrupts() -> None:
    """Worker processes leave Ctrl-C (sent to the whole process group) to the parent, which
    stops the batch in order; SIGTERM still ends them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _child_thread_limits(threads: int):
    """The thread variables set while worker processes are spawned (they inherit the
    environment, and read it when numpy and numba load), restored afterwards."""
    saved = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    os.environ.update({v: str(threads) for v in THREAD_VARIABLES})
    try:
        yield
    finally:
        for variable, value in saved.items():
            if value is None:
                os.environ.pop(variable, None)
            else:
                os.environ[variable] = value


def _share_dask_worker_cores(workers_per_host: dict[str, int]) -> int:
    """Run on every Dask worker: numba threads = the host's cores / its number of workers
    (numba's thread count can change at run time; returns the share)."""
    import numba
    share = max(1, (os.cpu_count() or 1) // workers_per_host.get(socket.gethostname(), 1))
    numba.set_num_threads(min(share, numba.config.NUMBA_NUM_THREADS))
    return share


def worker_identity() -> dict:
    """Where this code runs: host and process id (recorded in every row)."""
    return {"host": socket.gethostname(), "pid": os.getpid()}


@dataclass(frozen=True)
class Execution:
    """workers: local processes (default: the number of cores); scheduler: the address of a
    running Dask scheduler, e.g. tcp://10.0.0.5:8786 (then workers is ignored);
    worker_timeout_s: how long a Dask batch waits with no worker in the cluster."""

    workers: int | None = None
    scheduler: str | None = None
    worker_timeout_s: float = 60.0

    def __post_init__(self):
        if self.workers is not None and (isinstance(self.workers, bool) or not isinstance(self.workers, int)
                                         or self.workers < 1):
            raise PathlifeError(f"--workers must be a whole number >= 1, got {self.workers!r}")
        if not (isinstance(self.worker_timeout_s, (int, float)) and self.worker_timeout_s > 0):
            raise PathlifeError(f"--worker-timeout must be a positive number of seconds, got {self.worker_timeout_s!r}")
        if self.scheduler is not None:
            _check_scheduler_address(self.scheduler)

    @property
    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def describe(self) -> str:
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        return f"{self.n_workers} local worker process(es), {self.threads_per_worker} thread(s) each"

    @property
    def threads_per_worker(self) -> int:
        return max(1, (os.cpu_count() or 1) // self.n_workers)

    def map_unordered(self, fn: Callable, items: Sequence, stop: Stop | None = None) -> Iterator[tuple[int, object]]:
        """(index, fn(items[index]) or the exception) as each job finishes; items never started
        because of `stop` are not yielded."""
        stop = stop or Stop()
        if not items:
            return
        if self.scheduler:
            yield from self._dask(fn, items, stop)
        else:
            yield from self._local(fn, items, stop)

    def _local(self, fn, items, stop: Stop):
        context = multiprocessing.get_context("spawn")   # no fork of a process that holds numba threads
        before = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(max_workers=self.n_workers, mp_context=context, initializer=_ignore_interrupts)
        try:
            with _child_thread_limits(self.threads_per_worker):   # the pool spawns its workers on submit
                futures = {pool.submit(fn, item): index for index, item in enumerate(items)}
            workers = set(multiprocessing.active_children()) - before
            pending = set(futures)
            while pending and not stop.is_set():
                done, pending = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                yield from ((futures[f], _outcome(f)) for f in done)
            if pending:                              # stopped: cancel the queue, give the running a grace
                pool.shutdown(wait=False, cancel_futures=True)
                running = {f for f in pending if not f.cancelled()}
                done, _ = wait(running, timeout=GRACE_S)
                yield from ((futures[f], _outcome(f)) for f in done)
                for process in workers:
                    process.terminate()
                for process in workers:
                    process.join(timeout=2.0)
                    if process.is_alive():
                        process.kill()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def _dask(self, fn, items, stop: Stop):
        try:
            from distributed import Client
            from distributed import wait as dask_wait
        except ImportError:
            raise PathlifeError("--scheduler needs the 'distributed' package: pip install 'pathlife[dask]'") from None
        with _connected(Client, self.scheduler) as client:
            self._wait_for_a_worker(client)
            hosts = client.run(socket.gethostname)           # worker address -> host
            client.run(_share_dask_worker_cores, dict(Counter(hosts.values())))
            futures = {client.submit(fn, item, pure=False): index for index, item in enumerate(items)}
            pending, alone_since = set(futures), None
            while pending and not stop.is_set():
                try:
                    done, pending = dask_wait(list(pending), timeout=POLL_S, return_when="FIRST_COMPLETED")
                    pending = set(pending)
                except TimeoutError:
                    done = set()
                for future in done:
                    try:   # a finished task whose worker died before its result was fetched runs again
                        outcome = future.result(timeout=FETCH_TIMEOUT_S)
                    except TimeoutError:
                        pending.add(future)
                        continue
                    except Exception as exc:  # noqa: BLE001 - the job's own error, or KilledWorker
                        outcome = exc
                    yield futures[future], outcome
                if pending and not client.scheduler_info()["workers"]:
                    alone_since = alone_since or time.monotonic()
                    if time.monotonic() - alone_since > self.worker_timeout_s:
                        finished = len(futures) - len(pending)
                        lost = NoWorkers(f"the Dask cluster at {self.scheduler} has had no worker for "
                                         f"{self.worker_timeout_s:g} s ({finished} of {len(futures)} jobs finished); "
                                         f"start workers and run the batch again to finish it")
                        client.cancel(list(pending))
                        yield from ((futures[f], lost) for f in pending)
                        return
                else:
                    alone_since = None
            if pending:
                client.cancel(list(pending))

    def _wait_for_a_worker(self, client) -> None:
        try:
            client.wait_for_workers(1, timeout=self.worker_timeout_s)
        except TimeoutError:
            raise NoWorkers(f"the Dask cluster at {self.scheduler} has no worker (waited "
                            f"{self.worker_timeout_s:g} s); start workers or use local ones (--workers)") from None


@contextmanager
def _connected(client_class, address: str):
    """A Dask client of the scheduler at address, made in a daemon thread that is given up
    after CONNECT_TIMEOUT_S: the client's own timeout does not cover a server that accepts the
    connection but never speaks Dask's protocol (a dashboard or any HTTP port), where the
    handshake waits for ever; a daemon thread left waiting does not hold up the exit."""
    made: dict = {}

    def connect():
        try:
            made["client"] = client_class(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except Exception as exc:  # noqa: BLE001 - reported below, whatever it is
            made["error"] = exc
    thread = threading.Thread(target=connect, name="dask-connect", daemon=True)
    thread.start()
    thread.join(CONNECT_TIMEOUT_S + 1.0)
    if "client" not in made:
        why = made.get("error")
        why = f"{type(why).__name__}: {why}" if why else "no answer in the Dask protocol"
        raise PathlifeError(f"--scheduler {address}: no Dask scheduler answered there within "
                            f"{CONNECT_TIMEOUT_S:g} s ({why}); check the address and port (the scheduler's, "
                            f"not its dashboard's)")
    with made["client"] as client:
        yield client


def _outcome(future):
    """A finished future's result, or the exception it ended with."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - the job's own error, BrokenProcessPool, KilledWorker
        return exc


def _check_scheduler_address(address: str) -> None:
    """Refuse at once what cannot be a Dask scheduler address: empty, a scheme other than
    DASK_SCHEMES, no host or port. (A server there that is not a Dask scheduler is found when
    connecting, within CONNECT_TIMEOUT_S.)"""
    if not isinstance(address, str) or not address.strip():
        raise PathlifeError("--scheduler is empty; give the scheduler's address, e.g. tcp://10.0.0.5:8786")
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme not in DASK_SCHEMES:
        raise PathlifeError(f"--scheduler {address!r}: the scheme must be one of {', '.join(DASK_SCHEMES)} "
                            f"(e.g. tcp://10.0.0.5:8786), got {parts.scheme!r}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None:
        raise PathlifeError(f"--scheduler {address!r}: give a host and a port, e.g. tcp://10.0.0.5:8786")
