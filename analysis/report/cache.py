"""Reusing the report's fits between runs of `doe report`: a researcher edits one analysis and
reports again, and only that analysis is fitted anew.

Each cached job (one response of one analysis, the best-configuration search) is stored under a
key made of everything its result depends on: the job's own definition (the analysis' spec, the
response), the parts of the study the report reads (factor levels and roles, the selection),
the result rows the job reads, and a fingerprint of the code and of the numerical libraries.
Change any of them and the key changes; nothing is ever invalidated by hand.

The entries are pickles, so they live in the user's own cache folder (`$DOE_CACHE_DIR`, else
`$XDG_CACHE_HOME/sfm-doe/report`, else `~/.cache/sfm-doe/report`), never in a study's output
folder: a study folder someone else sends you cannot make `doe report` run its code. Entries are
written atomically; the least recently used ones go when the folder passes `MAX_BYTES`.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
import tempfile
from importlib import metadata
from pathlib import Path

import pandas as pd

MAX_BYTES = 1 << 30
LIBRARIES = ("numpy", "scipy", "pandas", "statsmodels", "matplotlib", "reportlab")
CODE_PACKAGES = ("analysis", "doe")  # the code a cached result comes from
MISSING = object()


def default_folder() -> Path:
    if os.environ.get("DOE_CACHE_DIR"):
        return Path(os.environ["DOE_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "sfm-doe" / "report"


@functools.cache
def code_fingerprint() -> str:
    """A digest of the product's analysis and report code and the libraries' versions: a result
    computed by other code is never reused."""
    digest = hashlib.sha256()
    root = Path(__file__).resolve().parents[2]
    for package in CODE_PACKAGES:
        for path in sorted((root / package).rglob("*")):
            if path.suffix in (".py", ".j2", ".css"):
                digest.update(str(path.relative_to(root)).encode())
                digest.update(path.read_bytes())
    for name in LIBRARIES:
        try:
            digest.update(f"{name}={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name}=none".encode())
    return digest.hexdigest()


def frame_digest(frame: pd.DataFrame) -> str:
    """A digest of a table's content, column names and types included."""
    digest = hashlib.sha256(json.dumps([list(map(str, frame.columns)),
                                        list(map(str, frame.dtypes))]).encode())
    try:
        digest.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    except TypeError:  # unhashable cells (lists): their text stands for them
        digest.update(frame.to_csv(index=False).encode())
    return digest.hexdigest()


def job_key(*parts) -> str:
    """The key of a job from JSON-able parts (objects that are not are taken by their text)."""
    text = json.dumps([code_fingerprint(), *parts], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class ResultCache:
    """Results by key in one folder; a folder that cannot be written makes a cache that only
    misses (the report is still written, just without reuse)."""

    def __init__(self, folder: Path | None = None):
        self.folder = Path(folder) if folder is not None else default_folder()
        self.hits = self.misses = 0

    def _path(self, key: str) -> Path:
        return self.folder / f"{key}.pickle"

    def get(self, key: str):
        path = self._path(key)
        try:
            with path.open("rb") as handle:
                value = pickle.load(handle)
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            self.misses += 1
            return MISSING
        path.touch()  # recently used: kept by `prune`
        self.hits += 1
        return value

    def put(self, key: str, value) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            handle, temp = tempfile.mkstemp(dir=self.folder, prefix=".entry-")
            with os.fdopen(handle, "wb") as stream:
                pickle.dump(value, stream, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(temp, self._path(key))
        except (OSError, pickle.PicklingError):
            return

    def prune(self, max_bytes: int = MAX_BYTES) -> None:
        """Delete the least recently used entries until the folder holds at most `max_bytes`."""
        try:
            entries = sorted((stat.st_mtime, stat.st_size, path) for path, stat in
                             ((p, p.stat()) for p in self.folder.glob("*.pickle")))
        except OSError:
            return
        total = sum(size for _, size, _ in entries)
        for _, size, path in entries:
            if total <= max_bytes:
                break
            path.unlink(missing_ok=True)
            total -= size
