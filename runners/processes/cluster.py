"""Runs on a batch scheduler's nodes: dask-jobqueue submits Dask workers as batch jobs (Slurm,
PBS, SGE, LSF) and scales them between the study's minimum and maximum number of jobs; the
Dask scheduler runs inside `doe run` and hands runs to the workers as they arrive.

What a killed worker job costs. Slurm's time limit and preemption send SIGTERM, then SIGKILL,
to the job; its worker vanishes with the runs it was making. The Dask scheduler then gives
those runs to another worker; `ALLOWED_FAILURES` makes that happen once, so a run whose worker
dies a second time comes back as `KilledWorker` and is recorded as failed, with the reason.
A run's result is stored by `doe run` itself (atomically, in the results folder) only when its
row arrives, so a lost run leaves no result and no finished run is lost or stored twice.

dask-jobqueue does the batch scripts, submission, cancellation and scaling; this module only
checks the settings before anything is submitted and reports the jobs while the study waits.
"""

from __future__ import annotations

import json
import shutil
import sys
import threading
import time
from pathlib import Path
from typing import Callable

from doe.core.atomic import write_bytes_atomic
from doe.core.errors import DoeError

STATE_FILE = "cluster-state.json"

# backend -> (dask_jobqueue class, the command that submits a job, what its account is called)
SCHEDULERS = {"slurm": ("SLURMCluster", "sbatch", "account"),
              "pbs": ("PBSCluster", "qsub", "account"),
              "sge": ("SGECluster", "qsub", "project"),
              "lsf": ("LSFCluster", "bsub", "project")}
# Settings without which a job is refused or killed at once. Slurm has a default partition,
# the others no default queue; a job without a time limit gets the queue's maximum, which on a
# shared cluster is rarely what one wants and cannot be reasoned about for preemption.
NEEDED = {"slurm": ("walltime",), "pbs": ("queue", "walltime"), "sge": ("queue", "walltime"),
          "lsf": ("queue", "walltime")}
# times a run may be on a worker that dies before it is failed: re-queued once, then failed
ALLOWED_FAILURES = 1
LOST_TWICE = ("the run was lost twice with the worker job making it (the job reached its "
              "walltime, was preempted or cancelled): give the jobs a longer `cluster.walltime`")


def batch_backends() -> tuple[str, ...]:
    return tuple(SCHEDULERS)


def check_cluster(backend: str, settings, where: Callable[[str], str]) -> None:
    """Raise DoeError, before anything is submitted, when the settings lack what `backend`
    needs or its submit command is not on PATH. `where(key)` names a setting for a message
    (its place in the study file)."""
    for key in NEEDED[backend]:
        if getattr(settings, key) is None:
            raise DoeError(f"{where(key)}: the {backend} backend needs `{key}` (set it in the "
                           f"study's `cluster:` section or with --cluster {key}=…)")
    if settings.minimum_jobs > settings.jobs:
        raise DoeError(f"{where('minimum_jobs')}: {settings.minimum_jobs} is more than "
                       f"`jobs` ({settings.jobs})")
    command = SCHEDULERS[backend][1]
    if shutil.which(command) is None:
        raise DoeError(f"{command} not found on PATH: the {backend} backend submits its worker "
                       f"jobs with it (run doe on a login node of the cluster)")


def start_cluster(backend: str, settings, log_dir: Path):
    """A dask-jobqueue cluster for `settings` (a ClusterSpec), scaling adaptively; its
    workers' logs go to `log_dir`."""
    import dask
    import dask_jobqueue

    dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES})
    name, _, account_key = SCHEDULERS[backend]
    log_dir.mkdir(parents=True, exist_ok=True)
    options = {"cores": settings.cores, "processes": 1, "memory": settings.memory,
               "walltime": settings.walltime, "queue": settings.queue,
               account_key: settings.account,
               "job_extra_directives": list(settings.job_extra),
               "job_script_prologue": list(settings.prologue),
               "log_directory": str(log_dir), "python": settings.python or sys.executable,
               "job_name": "sfm-doe", "scheduler_options": {"dashboard_address": None},
               # no nanny: the worker is then the job's main process, not a daemonic child,
               # so its runs fork from a server that has pycolmap and OpenCV loaded (as on one
               # machine) instead of starting an interpreter each; a run that crashes still
               # takes only its own process down
               "nanny": False}
    cluster = getattr(dask_jobqueue, name)(**{k: v for k, v in options.items()
                                               if v is not None})
    cluster.adapt(minimum_jobs=settings.minimum_jobs, maximum_jobs=settings.jobs)
    return cluster


def job_ids(cluster) -> list[str]:
    """The scheduler's ids of the worker jobs submitted so far (in submission order)."""
    return [str(job.job_id) for job in list(cluster.workers.values())
            if getattr(job, "job_id", None)]


class JobReporter:
    """While the study waits: one line whenever the worker jobs change (submitted ids, and
    how many of them have a worker connected; the rest wait in the queue or start), and the
    same, with the runs running and queued, in `state_file` for `doe status` (removed when
    the study's runs are over)."""

    def __init__(self, cluster, client, notify: Callable[[str], None], state_file: Path,
                 remaining: Callable[[], int], every: float = 2.0):
        self.cluster, self.client, self.notify, self.every = cluster, client, notify, every
        self.state_file, self.remaining = state_file, remaining
        self.stopped = threading.Event()
        self.last = None
        self.thread = threading.Thread(target=self._loop, daemon=True)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stopped.set()
        self.thread.join(5)
        self.state_file.unlink(missing_ok=True)

    def state(self) -> dict:
        workers = self.client.scheduler_info().get("workers", {})
        running = sum(len(keys) for keys in self.client.processing().values())
        remaining = self.remaining()
        return {"jobs": job_ids(self.cluster), "workers": len(workers),
                "runs_running": running, "runs_queued": max(0, remaining - running)}

    def _loop(self) -> None:
        while not self.stopped.wait(self.every):
            try:
                state = self.state()
            except Exception:  # a closing client: the study is over
                return
            write_bytes_atomic(self.state_file, json.dumps({**state, "at": time.time()})
                               .encode())
            jobs = (tuple(state["jobs"]), state["workers"])
            if jobs != self.last:
                self.last = jobs
                self.notify(job_line(state))


def job_line(state: dict) -> str:
    """'worker jobs: 12, 13 — 1 running, 1 queued or starting'."""
    queued = max(0, len(state["jobs"]) - state["workers"])
    return (f"worker jobs: {', '.join(state['jobs']) or 'none yet'} — {state['workers']} "
            f"running, {queued} queued or starting")


def read_cluster_state(state_file: Path, stale_after: float = 30.0) -> dict | None:
    """What the `doe run` on a batch scheduler last wrote, with its age in seconds; None when
    no such run is going on (no file, or one not refreshed for `stale_after` seconds: the
    `doe run` that wrote it was killed)."""
    try:
        state = json.loads(state_file.read_text())
    except (OSError, ValueError):
        return None
    age = time.time() - float(state.get("at", 0))
    return {**state, "age": age} if age <= stale_after else None
