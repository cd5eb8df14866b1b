"""Where runs execute: a local pool of per-run processes, a Dask cluster, or Dask workers
started as batch jobs (runners.processes.cluster).

All take payloads and yield result rows as runs finish; none schedules anything itself — the
local one is a thread pool whose threads each wait on one run's process, the others are
dask.distributed's own scheduler.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterable, Iterator

from doe.core.errors import DoeError

from ..steps.execute import failed_row
from .cluster import LOST_TWICE, batch_backends
from .isolation import run_isolated

BACKENDS = ("local",) + batch_backends()


def run_local(payloads: list[dict], jobs: int, timeout: float | None) -> Iterator[dict]:
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = [pool.submit(run_isolated, payload, timeout) for payload in payloads]
        for future in as_completed(futures):
            yield future.result()


def _client_for(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise DoeError("the dask backend needs the `dask` extra: pip install 'sfm-doe[dask]'") \
            from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError) as error:
        raise DoeError(f"cannot reach the Dask scheduler at {address}: {error}") from None


def _run_on(client, payloads: list[dict], timeout: float | None,
            watch=None) -> Iterator[dict]:
    """Submit every run to `client`'s scheduler and yield the rows as they finish; a run whose
    workers died more often than the scheduler allows is a failed row saying so. The runs
    take the locks of their shared work from that scheduler. `watch`: a context manager
    factory given a function that counts the runs not finished yet."""
    from contextlib import nullcontext

    address = client.scheduler.address
    futures, finished = {}, False
    try:
        futures = {client.submit(run_isolated, replace(payload, lock_scheduler=address),
                                 timeout, pure=False, key=f"sfm-run-{payload.run_id}"): payload
                   for payload in payloads}
        with (watch or (lambda remaining: nullcontext()))(
                lambda: sum(not future.done() for future in list(futures))):
            yield from _rows_of(futures)
        finished = True
    finally:
        if not finished:  # stopped early: the scheduler drops the queued and running tasks
            client.cancel(list(futures), force=True)


def _rows_of(futures: dict) -> Iterator[dict]:
    """The rows of `futures` (future -> payload) as they finish."""
    from distributed import as_completed as dask_completed
    from distributed.scheduler import KilledWorker

    for future in dask_completed(futures):
        try:
            yield future.result()
        except KilledWorker:
            yield failed_row(futures[future], "failed", LOST_TWICE)


def run_dask(payloads: list[dict], address: str, timeout: float | None) -> Iterator[dict]:
    client = _client_for(address)
    try:
        yield from _run_on(client, payloads, timeout)
    finally:
        client.close()


@dataclass(frozen=True)
class BatchJobs:
    """Worker jobs on a batch scheduler: `backend` (slurm, pbs, sge, lsf), `settings` (a
    ClusterSpec), the folder of the jobs' logs, and where to report the jobs."""

    backend: str
    settings: object
    log_dir: Path
    notify: Callable[[str], None] = lambda line: None


def run_batch(payloads: list[dict], jobs: BatchJobs, timeout: float | None) -> Iterator[dict]:
    """The runs on worker jobs that dask-jobqueue submits; every job is cancelled at the end,
    also when the study stops early."""
    from distributed import Client

    from .cluster import STATE_FILE, JobReporter, job_ids, start_cluster

    cluster = start_cluster(jobs.backend, jobs.settings, jobs.log_dir)
    try:
        client = Client(cluster)

        def watch(remaining):
            return JobReporter(cluster, client, jobs.notify, jobs.log_dir.parent / STATE_FILE,
                               remaining)
        try:
            yield from _run_on(client, payloads, timeout, watch)
        finally:
            client.close()
    finally:
        submitted = job_ids(cluster)
        cluster.close()  # cancels the worker jobs (scancel / qdel / bkill)
        if submitted:
            jobs.notify(f"worker jobs {', '.join(submitted)} finished or cancelled; their logs "
                        f"are in {jobs.log_dir}")


def execute_all(payloads: list[dict], backend: str, jobs: int, timeout: float | None,
                batch: BatchJobs | None = None) -> Iterable[dict]:
    if batch is not None:
        return run_batch(payloads, batch, timeout)
    if backend == "local":
        return run_local(payloads, jobs, timeout)
    if backend.startswith("dask://"):
        return run_dask(payloads, "tcp://" + backend[len("dask://"):], timeout)
    raise DoeError(f"unknown backend {backend!r} (use {', '.join(BACKENDS)} or dask://HOST:PORT)")
