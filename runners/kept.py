"""Work a study invocation keeps on disk for its later runs, dropped once no pending run needs it.

Two kinds: enhanced images (one folder per method × image set, shared by the CH × PYR variants
and by every replicate) and extracted features (one folder per dataset × extraction options,
shared by replicates and by levels that change only matching or mapping). Both are large — a
24 MP image enhanced is 144 MB as uint16, a database of a few hundred photographs some hundred
MB — so each folder lives only while a pending run can use it: deleted when its last user has
finished, and, when a study starts, everything no pending run needs (left by a killed study,
an earlier grid or `doe reconstruct`) is deleted first.
"""

from __future__ import annotations

import shutil
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable


@dataclass
class KeptWork:
    root: Path
    key: Callable[[dict], str]  # run spec → the key of the work it can share
    min_users: int = 1          # keys used by fewer pending runs are not kept at all
    pending: Counter = field(default_factory=Counter)

    def plan(self, runs) -> None:
        """Count the pending users of each key; delete what none of them needs."""
        counts = Counter(self.key(run.spec) for run in runs)
        self.pending = Counter({k: n for k, n in counts.items() if n >= self.min_users})
        if self.root.is_dir():
            for path in self.root.iterdir():
                if path.name not in self.pending:
                    _remove(path)

    def folder(self, spec: dict) -> Path | None:
        """Where a run keeps or finds this work; None when it is not kept for this run."""
        key = self.key(spec)
        return self.root / key if key in self.pending else None

    def finished(self, spec: dict) -> None:
        """A run is done (whatever its status): the last user of a key deletes its folder."""
        key = self.key(spec)
        if key in self.pending:
            self.pending[key] -= 1
            if self.pending[key] == 0:
                _remove(self.root / key)


def _remove(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)
