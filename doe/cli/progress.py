"""Progress of `doe run`: a rich bar on a terminal, one log line per finished run elsewhere
(under nohup, in a batch job or a CI log, through `| tee`)."""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from contextlib import contextmanager

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeRemainingColumn,
)


def duration(seconds: float) -> str:
    """38.2 s, 4 min 10 s, 1 h 12 min."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes = round(seconds / 60) if seconds >= 3600 else int(seconds // 60)
    if seconds < 3600:
        return f"{minutes} min {int(seconds % 60)} s"
    return f"{minutes // 60} h {minutes % 60} min"


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not math.isnan(value)


def run_line(done: int, total: int, row: dict, factors, elapsed: float) -> str:
    """`[17/273] ok EN=HIST PYR=2 14/14 images 38.2 s · ETA 1 h 12 min` for one finished run.

    The ETA assumes the remaining runs finish at the rate seen so far (runs per second of the
    study's wall time, so parallel runs count as they should).
    """
    levels = " ".join(f"{name}={row[name]}" for name in factors if name in row)
    images = row.get("num_images")
    registered = row.get("num_registered")
    registered = int(registered) if _number(registered) else 0  # a failed run has none
    seen = f" {registered}/{images} images" if images else ""
    if "coverage_pct" in row:  # a stereo run: its cloud, not images
        covered = row["coverage_pct"]
        seen = f" {int(row.get('kept') or 0)} points" + \
            (f", {covered:.0f} % covered" if _number(covered) else "")
    wall = row.get("wall_time_s")
    took = f" {duration(wall)}" if _number(wall) else ""
    eta = duration(elapsed / done * (total - done)) if done < total else "done"
    return f"[{done}/{total}] {row['status']} {levels}{seen}{took} · ETA {eta}"


class LineTracker:
    """One line per finished run on `stream`, flushed at once (logs are read while it runs)."""

    def __init__(self, factors, stream=None):
        self.factors, self.stream = list(factors), stream or sys.stdout
        self.total, self.done, self.started = 0, 0, time.monotonic()

    def start(self, total: int) -> None:
        self.total, self.started = total, time.monotonic()

    def advance(self, row: dict) -> None:
        self.done += 1
        line = run_line(self.done, self.total, row, self.factors, time.monotonic() - self.started)
        print(line, file=self.stream, flush=True)


@contextmanager
def study_progress(study, enabled: bool = True):
    """Yield a tracker (start(total), advance(row)): a bar when `enabled` (a terminal), else
    a LineTracker writing to stdout."""
    if not enabled:
        yield LineTracker(study.factors)
        return
    counts = Counter()
    columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[detail]}"), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(study.name, total=None, detail="")

        class Tracker:
            def start(self, total: int) -> None:
                bar.update(task, total=total)

            def advance(self, row: dict) -> None:
                counts[row["status"]] += 1
                failed = counts["failed"] + counts["timeout"]
                bar.update(task, advance=1, detail=f"ok {counts['ok']} · no model "
                           f"{counts['no-model']} · failed {failed}")

        yield Tracker()
