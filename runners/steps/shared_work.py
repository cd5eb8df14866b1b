"""Work shared between runs (an enhanced image, a set's reference choice): done once, even by
runs that start together, and charged in full to every run that uses it. (`entry_lock` also
guards the SIFT features runs share: runners.steps.sfm.)

Each entry is a file in a cache folder, with its cost beside it (`NAME.cost.json`: the wall and
CPU seconds it took to make, written once it is complete). A run that needs entries goes
through them twice:

1. for each missing entry it tries a per-entry lock (fcntl.flock on `NAME.lock`) without
   waiting; when it gets it, it makes the entry; when another run holds it, it moves on;
2. it then waits on the locks it skipped, and finds those entries made by the other run (or
   makes one itself if that run died).

So two runs of one method × image set that start together split its images between them
instead of each enhancing all of them, and neither waits while there is still an image nobody
is enhancing: the cores stay busy. (A first phase that enhances every method × set before any
run starts would do each once too, but leaves cores idle at its end while the last, largest
images finish, and delays every run's SfM until all enhancement is done.) flock is advisory,
per open file, and works across processes and, on Linux NFS clients, across hosts.

Every run that uses an entry adds its recorded cost to its own (`SharedLedger.recorded`) in
place of what obtaining it cost this run (`SharedLedger.spent`: making it, or waiting for it),
so a configuration's cost does not depend on which run happened to make the entry.
Written by hand: no library does per-entry once-only work with cost records across processes.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from doe.core.atomic import atomic_file

# how a result row's `wall_time_s` / `cpu_time_s` were measured: own work plus the recorded cost
# of all shared work used (runners.store marks rows stored before this column "legacy")
COST_BASIS = "own+shared"


@dataclass(frozen=True)
class Seconds:
    """Wall-clock and CPU seconds (CPU: this process's user + system time)."""

    wall: float = 0.0
    cpu: float = 0.0

    @classmethod
    def now(cls) -> Seconds:
        return cls(time.perf_counter(), time.process_time())

    def __add__(self, other: Seconds) -> Seconds:
        return Seconds(self.wall + other.wall, self.cpu + other.cpu)

    def __sub__(self, other: Seconds) -> Seconds:
        return Seconds(self.wall - other.wall, self.cpu - other.cpu)


@dataclass
class SharedLedger:
    """What one run's shared entries cost: `recorded`, the full recorded cost of every entry it
    used, whoever made it; `spent`, what obtaining them cost this run itself (making some,
    waiting for others, reading the cost records); `made` / `used`, how many entries it made
    itself / used in all."""

    recorded: Seconds = field(default_factory=Seconds)
    spent: Seconds = field(default_factory=Seconds)
    made: int = 0
    used: int = 0

    def charged(self, own: Seconds) -> Seconds:
        """A run's `own` seconds with the shared entries counted at their recorded cost in
        place of what obtaining them cost this run."""
        return own - self.spent + self.recorded


Maker = Callable[[Path], None]  # writes the entry at the given path (atomically)


def cost_path(entry: Path) -> Path:
    return entry.with_name(entry.name + ".cost.json")


def obtain_all(entries: Iterable[tuple[Path, Maker]], ledger: SharedLedger) -> None:
    """Make sure every entry exists, each made once across concurrent runs (see the module
    docstring); adds their recorded costs and this run's own cost of obtaining them to
    `ledger`."""
    start = Seconds.now()
    skipped = [(entry, make) for entry, make in entries
               if not _obtain(entry, make, ledger, wait=False)]
    for entry, make in skipped:
        _obtain(entry, make, ledger, wait=True)
    ledger.spent = ledger.spent + (Seconds.now() - start)


def _obtain(entry: Path, make: Maker, ledger: SharedLedger, *, wait: bool) -> bool:
    """True once the entry exists and is charged; False when another run holds its lock and
    `wait` is False."""
    cost = recorded_cost(entry)
    if cost is None:
        with entry_lock(entry.with_name(entry.name + ".lock"), wait) as held:
            if not held:
                return False
            cost = recorded_cost(entry)  # made by the holder we may have waited for
            if cost is None:
                cost = _make(entry, make)
                ledger.made += 1
    ledger.recorded = ledger.recorded + cost
    ledger.used += 1
    return True


def recorded_cost(entry: Path) -> Seconds | None:
    """The entry's recorded cost; None when it is not complete (no entry, or no record: a run
    killed between the two, or a cache made before costs were recorded)."""
    record = cost_path(entry)
    if not (entry.exists() and record.exists()):
        return None
    try:
        data = json.loads(record.read_text())
        return Seconds(float(data["wall_s"]), float(data["cpu_s"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _make(entry: Path, make: Maker) -> Seconds:
    start = Seconds.now()
    make(entry)
    cost = Seconds.now() - start
    with atomic_file(cost_path(entry)) as temp:  # last: its presence marks the entry complete
        temp.write_text(json.dumps({"wall_s": cost.wall, "cpu_s": cost.cpu, "pid": os.getpid()}))
    return cost


# Where the locks live. On one machine: flock on the entry's lock file. On a cluster (Dask
# workers on several nodes, the cache on NFS or Lustre, whose file locks do not reliably hold
# across nodes): the Dask scheduler of the study, as a distributed.Lock named by the lock
# file's path. A run that dies holding one loses it when its lease times out (distributed's
# `locks.lease-timeout`, 30 s), as a dead process's flock goes with its file descriptor.
_SCHEDULER: dict = {}


def lock_through_scheduler(address: str | None) -> None:
    """Make this process's entry locks the Dask scheduler's at `address` (None: flock)."""
    _SCHEDULER.clear()
    if address:
        _SCHEDULER["address"] = address


@contextmanager
def entry_lock(path: Path, wait: bool):
    """Hold an exclusive lock on `path` (yields True), or yield False when another process
    holds it and `wait` is False: a flock, which goes with the file descriptor, so a run that
    dies releases it; or the scheduler's lock (see above)."""
    if "address" in _SCHEDULER:
        with _scheduler_lock(str(path), wait) as held:
            yield held
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(descriptor, fcntl.LOCK_UN)
    finally:
        os.close(descriptor)


@contextmanager
def _scheduler_lock(name: str, wait: bool):
    from distributed import Client, Lock

    if "client" not in _SCHEDULER:  # one connection per run process, made when first needed
        _SCHEDULER["client"] = Client(_SCHEDULER["address"], timeout="30s")
    lock = Lock(name)
    held = bool(lock.acquire(blocking=wait))
    try:
        yield held
    finally:
        if held:
            lock.release()
