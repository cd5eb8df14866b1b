"""Commands that execute a study and read its results: run, status, results."""

from __future__ import annotations

import dataclasses
import signal
import sys
from collections import Counter
from contextlib import contextmanager

import click

from ..core.errors import DoeError
from ..core.grid import expand
from ..core.study import load_study


class Interrupted(DoeError):
    """Ctrl-C during `doe run`: exit code 130, as a shell reports a SIGINT."""

    exit_code = 130
    word = "interrupted"


class Terminated(Interrupted):
    """SIGTERM during `doe run` (a batch scheduler's time limit, `kill`): exit code 143."""

    exit_code = 143
    word = "terminated"


@contextmanager
def _sigterm_stops_like_ctrl_c():
    """While the study runs, SIGTERM raises KeyboardInterrupt in the main thread, so the runner
    stops the runs in flight and the process exits on its own, as after Ctrl-C. Without this
    the default action kills only this process: its run processes then outlive it and go on
    to write results nobody reads. Yields a list that holds the signal once one came."""
    received = []

    def on_sigterm(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, previous)


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
              help="runs at once (default: all cores)")
@click.option("--backend", default=None,
              help="local (default), dask://HOST:PORT for a Dask scheduler, or slurm, pbs, sge, "
                   "lsf: worker jobs on a batch scheduler (the study's `cluster:` section)")
@click.option("--cluster", "cluster_options", multiple=True, metavar="KEY=VALUE",
              help="a `cluster:` setting for this run, e.g. --cluster walltime=02:00:00 "
                   "--cluster jobs=20 (repeatable)")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              help="seconds per run before it is stopped and marked timeout")
@click.option("--retry-failed", is_flag=True, help="run again the runs that failed or timed out")
@click.option("--only", default=None, help='run a subset, e.g. "EN=ACE,SET=s1"')
@click.option("--min-free-gb", type=click.FloatRange(min=0), default=None,
              help="free space (GB) the output's disk must have before runs start (default: "
                   "the study's min_free_gb, and at least what the largest finished run used)")
def run(study, jobs, backend, cluster_options, timeout, retry_failed, only, min_free_gb):
    """Run every dataset of the study through SfM; finished runs are skipped."""
    from runners.study_runner import run_study

    from ..core.cpus import default_jobs
    from .progress import study_progress

    loaded = with_cluster_options(load_study(study), cluster_options)
    backend = backend or loaded.spec.cluster.backend or "local"
    sequential = loaded.spec.design.type == "sequential"
    if sequential and only:
        raise DoeError("--only runs a subset of a fixed design; a sequential design "
                               "chooses its own runs")
    on_terminal = sys.stdout.isatty() and sys.stderr.isatty()
    options = dict(jobs=jobs or default_jobs(), backend=backend, timeout=timeout,
                   retry_failed=retry_failed, only=only, min_free_gb=min_free_gb,
                   notify=lambda line: click.echo(line, err=True))
    with _sigterm_stops_like_ctrl_c() as terminated:
        try:
            if sequential:
                summary = _run_sequential(loaded, on_terminal, options)
            else:
                with study_progress(loaded, enabled=on_terminal) as progress:
                    summary = run_study(loaded, progress=progress, **options)
        except KeyboardInterrupt:
            stopped = Terminated if terminated else Interrupted
            raise stopped(f"{stopped.word}: the runs in flight were stopped and left no result; "
                          f"finished runs are kept. Resume with: doe run {study}") from None
    counts = ", ".join(f"{n} {s}" for s, n in sorted(summary.statuses.items())) or "nothing to do"
    click.echo(f"{summary.total} runs: {summary.skipped} already done, {summary.executed} run "
               f"now ({counts}). Results in {loaded.output / 'results'}")
    for line in failure_summary(summary.failures):
        click.echo(line)
    if summary.failures:
        click.echo(f"Details: doe status {study} --failed; each run's log is "
                   f"{loaded.output / 'runs'}/<run id>/sfm.log")


def with_cluster_options(loaded, pairs: tuple[str, ...]):
    """The study with `--cluster KEY=VALUE` settings over its `cluster:` section (a
    list-valued key takes VALUE as one more item); a bad key or value is a usage error."""
    from pydantic import ValidationError

    from ..core.schema import ClusterSpec

    if not pairs:
        return loaded
    settings = loaded.spec.cluster.model_dump()
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or key not in ClusterSpec.model_fields:
            raise DoeError(f"--cluster {pair}: give KEY=VALUE with KEY one of "
                                   f"{', '.join(ClusterSpec.model_fields)}")
        settings[key] = settings[key] + [value] if isinstance(settings[key], list) else value
        try:
            ClusterSpec.model_validate(settings)
        except ValidationError as error:
            raise DoeError(f"--cluster {pair}: {error.errors()[0]['msg']}") from None
    spec = loaded.spec.model_copy(update={"cluster": ClusterSpec.model_validate(settings)})
    return dataclasses.replace(loaded, spec=spec)


def _run_sequential(loaded, on_terminal: bool, options: dict):
    """Every round of a sequential design (see doe.cli.sequential); returns the runner's
    summary of all its rounds together."""
    from runners.store import study_table
    from runners.study_runner import RunSummary, run_study

    from .progress import study_progress
    from .sequential import run_rounds, stop_text

    summaries = []

    def run_round(current):
        with study_progress(current, enabled=on_terminal) as progress:
            summaries.append(run_study(current, progress=progress, **options))
        return study_table(current, expand(current))

    rounds, reason = run_rounds(loaded, run_round, echo=click.echo)
    click.echo(f"Sequential design stopped after round {rounds[-1].index}: "
               f"{stop_text(loaded, reason)}; {rounds[-1].runs} runs in all "
               f"(rounds in {loaded.output / 'sequential.json'})")
    # each round skips the rounds before it: what this command ran is the sum of the rounds'
    # executed runs, and every other run of the design was done already
    executed = sum(s.executed for s in summaries)
    total = RunSummary(summaries[-1].total, summaries[-1].total - executed, executed)
    for summary in summaries:
        total.statuses.update(summary.statuses)
        total.failures.update(summary.failures)
    return total


def failure_summary(failures: Counter, width: int = 100) -> list[str]:
    """'  3 failed: RuntimeError: no images registered' lines, most frequent first."""
    lines = []
    for (status, reason), count in failures.most_common():
        text = f"  {count} {status}" + (f": {reason}" if reason else "")
        lines.append(text if len(text) <= width else text[: width - 1] + "…")
    return lines


NOT_OK = ("failed", "timeout", "no-model")


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--failed", "show_failed", is_flag=True,
              help="also list each failed, timed-out or no-model run: levels, first error line")
def status(study, show_failed):
    """Print how many runs are done, failed, timed out or still to do."""
    from runners.store import study_table

    loaded = load_study(study)
    table = study_table(loaded, expand(loaded)).drop_duplicates("run_id")
    counts = Counter(table["status"])
    click.echo(f"{loaded.name}: {len(table)} runs — " + ", ".join(
        f"{counts[s]} {s}" for s in ("ok", "no-model", "failed", "timeout", "pending")))
    for line in stale_lines(loaded.output, set(table["run_id"])) + \
            cluster_lines(loaded.output) + sequence_lines(loaded):
        click.echo(line)
    if show_failed:
        for line in failed_lines(table, list(loaded.factors)):
            click.echo(line)


def stale_lines(output, run_ids: set) -> list[str]:
    """How many stored results `doe run` will make again (runners.store.stale_results)."""
    from runners.store import stale_results

    stale = len(stale_results(output) & run_ids)
    return [f"{stale} stored results were computed under pycolmap's old extraction defaults "
            f"(3200 px resize, 8192 detections) that could have bounded them: doe run makes "
            f"them again."] if stale else []


def sequence_lines(loaded) -> list[str]:
    """Where a sequential design stands: its rounds so far, the last answer, why it stopped."""
    if loaded.spec.design.type != "sequential":
        return []
    from doe.design.sequential import read_record

    from .sequential import answer_text, stop_text

    rounds, stopped = read_record(loaded)
    if not rounds:
        return ["Sequential design: no round has run yet."]
    last = rounds[-1]
    state = f"stopped: {stop_text(loaded, stopped)}" if stopped else \
        "not stopped yet (doe run goes on from here)"
    return [f"Sequential design: {len(rounds)} rounds, {last.runs} runs; after round "
            f"{last.index}: {answer_text(last)}; {state}"]


def cluster_lines(output) -> list[str]:
    """What a `doe run` on a batch scheduler going on now reports of its jobs and runs."""
    from runners.processes.cluster import STATE_FILE, job_line, read_cluster_state

    state = read_cluster_state(output / STATE_FILE)
    if state is None:
        return []
    return [f"On the cluster ({state['age']:.0f} s ago): {job_line(state)}; runs: "
            f"{state['runs_running']} running, {state['runs_queued']} queued "
            f"(workers' logs: {output / 'cluster-logs'})"]


def failed_lines(table, factors: list[str]) -> list[str]:
    """One line per run that gave no model: status, levels, run id, first line of its error."""
    from runners.study_runner import first_line

    bad = table[table["status"].isin(NOT_OK)]
    lines = []
    for row in bad.to_dict(orient="records"):
        levels = " ".join(f"{name}={row[name]}" for name in factors)
        error = first_line(row.get("error")) if isinstance(row.get("error"), str) else ""
        if not error and row["status"] == "no-model":
            error = "SfM registered no model"
        lines.append(f"{row['status']:<8} {levels} ({row['run_id'][:12]}): {error}".rstrip(": "))
    return lines


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(["parquet", "csv", "json"]),
              default="parquet", show_default=True,
              help="json: one JSON record per line, one line per run")
@click.option("--out", type=click.Path(dir_okay=False, allow_dash=True), default=None,
              help="file to write, - for standard output (default: OUTPUT/results.<format>; "
                   "csv and json go to standard output when it is not a terminal)")
def results(study, fmt, out):
    """Assemble the per-run results into one table (one row per run of the grid)."""
    from runners.store import study_table

    from ..core.paths import user_target

    loaded = load_study(study)
    table = study_table(loaded, expand(loaded))
    if out is None and fmt != "parquet" and not sys.stdout.isatty():
        out = "-"  # `doe results S --format csv | duckdb …`
    if out == "-":
        _to_stdout(table, fmt)
        click.echo(f"{len(table)} rows → standard output", err=True)
        return
    target = user_target(loaded.output, out, f"results.{fmt}")
    if fmt == "parquet":
        table.to_parquet(target, index=False)
    else:
        from ..core.atomic import write_bytes_atomic

        write_bytes_atomic(target, _as_text(table, fmt).encode())
    click.echo(f"{len(table)} rows → {target}")


def _as_text(table, fmt: str) -> str:
    """CSV, or JSON lines (one record per run)."""
    if fmt == "csv":
        return table.to_csv(index=False)
    text = table.to_json(orient="records", lines=True)
    return text if not text or text.endswith("\n") else text + "\n"


def _to_stdout(table, fmt: str) -> None:
    if fmt == "parquet":
        table.to_parquet(sys.stdout.buffer, index=False)
        sys.stdout.buffer.flush()
    else:
        sys.stdout.write(_as_text(table, fmt))
        sys.stdout.flush()


COMMANDS = [run, status, results]
