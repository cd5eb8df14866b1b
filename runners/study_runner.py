"""`doe run`: every run of a study that is not done yet, in parallel, resumable."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field, replace

import doe.design.sequential  # noqa: F401  (registers the chooser of a design's cells)
from doe.core.disk import check_free_space, largest_folder_bytes
from doe.core.errors import DoeError, did_you_mean
from doe.core.grid import expand, matches
from doe.core.labels import split_pairs
from doe.core.paths import run_dir

from .features import kept_features, sharing_order
from .plan import kept_developed, kept_enhancements, materialize_sets, payload
from .processes.backends import BACKENDS, BatchJobs, execute_all
from .processes.cluster import batch_backends, check_cluster
from .processes.isolation import allow_runs, stop_all
from .steps.payload import RunPayload
from .store import remove_stale_temp, stored_state, stored_statuses, write_result

RETRYABLE = ("failed", "timeout")


@dataclass
class RunSummary:
    total: int
    skipped: int
    executed: int
    statuses: Counter = field(default_factory=Counter)
    # (status, first line of the error) → runs, for the runs that did not give a model
    failures: Counter = field(default_factory=Counter)


def first_line(error) -> str:
    """The first non-empty line of a run's error text ('' when there is none)."""
    lines = [line.strip() for line in str(error or "").splitlines() if line.strip()]
    return lines[0] if lines else ""


def parse_only(text: str | None, study) -> dict[str, list[str]]:
    """'EN=ACE,SET=s1' → {EN: [ACE], SET: [s1]} (a factor may repeat to allow several levels)."""
    selected: dict[str, list[str]] = {}
    for name, level in split_pairs(text):
        if level is None or name not in study.factors:
            raise DoeError(f"--only: unknown factor {name!r}{did_you_mean(name, study.factors)}")
        if level not in study.factors[name].level_names:
            names = study.factors[name].level_names
            raise DoeError(f"--only: {name} has no level {level!r}{did_you_mean(level, names)}")
        selected.setdefault(name, []).append(level)
    return selected


def pending_runs(study, runs, *, retry_failed: bool):
    """Runs with no stored result (or a failed one, with retry_failed, or one the old
    extraction defaults bounded: runners.store.stale_results), one per run id."""
    statuses, stale = stored_state(study.output)
    todo, seen = [], set()
    for run in runs:
        status = statuses.get(run.run_id)
        if run.run_id in seen or (status is not None and run.run_id not in stale and not (
                retry_failed and status in RETRYABLE)):
            continue
        seen.add(run.run_id)
        todo.append(run)
    return todo


def run_study(study, *, jobs: int, backend: str = "local", timeout: float | None = None,
              retry_failed: bool = False, only: str | None = None, progress=None,
              share_features: bool = True, min_free_gb: float | None = None,
              notify=None) -> RunSummary:
    """Run every pending run; `share_features=False` extracts for every run (for benchmarks).

    `backend`: local, dask://HOST:PORT, or a batch scheduler (slurm, pbs, sge, lsf) whose
    worker jobs the study's `cluster:` settings describe; `notify(line)` hears of those jobs.
    Refuses to start (DoeError) when the output's file system has less free space than the
    largest finished run used, or than `min_free_gb` (default: the study's `min_free_gb`), and
    when the backend or its settings are wrong, before anything is submitted."""
    batch = batch_jobs(study, backend, notify)
    runs = expand(study)
    remove_stale_temp(study.output)
    selected = parse_only(only, study)
    runs = [run for run in runs if matches(run.levels, selected)]
    todo = pending_runs(study, runs, retry_failed=retry_failed)
    unique = len({run.run_id for run in runs})
    summary = RunSummary(total=unique, skipped=unique - len(todo), executed=len(todo))
    # work shared between runs lives on disk only while a pending run can use it
    features = kept_features(study.output) if share_features else None
    kept = [work for work in (kept_enhancements(study.output), kept_developed(study.output),
                              features) if work is not None]
    for work in kept:
        work.plan(todo)
    if not todo:
        return summary
    _check_disk(study, min_free_gb)
    materialize_sets(study, todo, jobs=jobs)
    todo = sharing_order(todo)  # longest first, and each shared extraction early
    payloads = [_payload(study, run, features) for run in todo]
    specs = {run.run_id: run.spec for run in todo}
    if progress is not None:
        progress.start(len(payloads))
    allow_runs()
    rows = iter(execute_all(payloads, backend, jobs, timeout or study.spec.timeout_s, batch))
    try:
        for row in rows:
            _finished(study, row, kept, specs, summary, progress)
    except BaseException:  # Ctrl-C or an error storing a row: stop the runs in flight first
        stop_all()
        rows.close()
        remove_stale_temp(study.output)  # what the stopped runs were writing
        raise
    return summary


def batch_jobs(study, backend: str, notify=None) -> BatchJobs | None:
    """The worker jobs of a batch-scheduler backend (None for local and dask://), checked."""
    if backend == "local" or backend.startswith("dask://"):
        return None
    if backend not in batch_backends():
        raise DoeError(f"unknown backend {backend!r}{did_you_mean(backend, BACKENDS)} (use "
                       f"{', '.join(BACKENDS)} or dask://HOST:PORT)")

    def where(key: str) -> str:
        return study.error(("cluster", key), "").format().rstrip(": ")
    check_cluster(backend, study.spec.cluster, where)
    return BatchJobs(backend, study.spec.cluster, study.output / "cluster-logs",
                     notify or (lambda line: None))


def _check_disk(study, min_free_gb: float | None) -> None:
    finished = stored_statuses(study.output)
    largest = largest_folder_bytes(run_dir(study.output, run_id) for run_id in finished)
    floor = study.spec.min_free_gb if min_free_gb is None else min_free_gb
    check_free_space(study.output, largest, floor)


def _finished(study, row: dict, kept, specs, summary: RunSummary, progress) -> None:
    write_result(study.output, row)  # one file per run, as soon as it finishes
    for work in kept:
        work.finished(specs[row["run_id"]])
    summary.statuses[row["status"]] += 1
    if row["status"] != "ok":
        summary.failures[(row["status"], first_line(row.get("error")))] += 1
    if progress is not None:
        progress.advance(row)


def _payload(study, run, features) -> RunPayload:
    data = payload(study, run)
    folder = features.folder(run.spec) if features is not None else None
    if folder is not None:
        data = replace(data, shared_features=str(folder / "database.db"))
    return data
