"""Where independent jobs run: local worker processes or an existing Dask cluster, behind one
call. No scheduler, queue or RPC of our own: concurrent.futures' process pool and
dask.distributed do that.

    for index, outcome in Execution(workers=2).map_unordered(fn, items): ...

`outcome` is fn(items[index]) or the exception it raised (or the pool's, when a worker process
died). Every worker process runs one job at a time with cores // workers threads for numba
and BLAS, so jobs on different workers do not compete for cores (and CPU times stay honest).
"""

from __future__ import annotations

import multiprocessing
import os
import socket
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

from ..models.errors import PathlifeError

THREAD_VARIABLES = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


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
    running Dask scheduler, e.g. tcp://10.0.0.5:8786 (then workers is ignored)."""

    workers: int | None = None
    scheduler: str | None = None

    def __post_init__(self):
        if self.workers is not None and (not isinstance(self.workers, int) or self.workers < 1):
            raise PathlifeError(f"--workers must be a whole number >= 1, got {self.workers!r}")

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

    def map_unordered(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, object]]:
        """(index, fn(items[index]) or the exception) as each job finishes."""
        if self.scheduler:
            yield from self._dask(fn, items)
        else:
            yield from self._local(fn, items)

    def _local(self, fn, items):
        context = multiprocessing.get_context("spawn")   # no fork of a process that holds numba threads
        with ProcessPoolExecutor(max_workers=self.n_workers, mp_context=context) as pool:
            with _child_thread_limits(self.threads_per_worker):   # the pool spawns its workers on submit
                futures = {pool.submit(fn, item): index for index, item in enumerate(items)}
            for future in as_completed(futures):
                try:
                    yield futures[future], future.result()
                except Exception as exc:  # noqa: BLE001 - the job's own error, or BrokenProcessPool
                    yield futures[future], exc

    def _dask(self, fn, items):
        try:
            from distributed import Client, as_completed as dask_completed
        except ImportError:
            raise PathlifeError("--scheduler needs the 'distributed' package: pip install 'pathlife[dask]'") from None
        try:
            client = Client(self.scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise PathlifeError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}") from None
        with client:
            hosts = client.run(socket.gethostname)           # worker address -> host
            if not hosts:
                raise PathlifeError(f"the Dask cluster at {self.scheduler} has no workers")
            per_host = Counter(hosts.values())
            client.run(_share_dask_worker_cores, dict(per_host))
            futures = {client.submit(fn, item, pure=False): index for index, item in enumerate(items)}
            for future in dask_completed(futures):
                try:
                    yield futures[future], future.result()
                except Exception as exc:  # noqa: BLE001 - the job's own error, or a worker lost too often
                    yield futures[future], exc
