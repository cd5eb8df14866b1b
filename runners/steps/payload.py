"""What a run needs to execute, as one typed object: the contract between the study runner and
the process (forked child, fresh interpreter or Dask worker) that executes the run.

Everything in it is plain data, so it pickles to a forked child or a Dask worker as it is, and
`to_json` / `from_json` give the JSON form written to the run's config.json and to the request
file of a run in a fresh interpreter.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from doe.core.runspec import RunSpec


@dataclass(frozen=True)
class GroundTruth:
    """A set's known camera poses: a COLMAP model folder, and the scene's size in metres
    (the bounding-box diagonal), which relative errors are divided by."""

    model: str
    extent: float


@dataclass(frozen=True)
class RunPayload:
    """One run: its ids and levels, its spec, its source images (full resolution, in the order
    SfM sees them), the set's camera at full resolution as (model, width, height, params or
    None), where it writes, and a shared feature database when other runs extract the same.

    `fail_for_test` / `sleep_for_test` stand in for a crash / a hung run in the failure tests.
    """

    run_id: str
    cell_id: str
    replicate: int
    levels: dict[str, str]
    spec: RunSpec
    sources: tuple[str, ...]
    camera: tuple
    ground_truth: GroundTruth | None
    run_dir: str
    cache_dir: str
    shared_features: str | None = None
    # where a RAW set's developed images are cached (None: not a RAW set)
    developed_dir: str | None = None
    # a cluster's Dask scheduler, which then holds the locks of shared work (shared_work.py)
    lock_scheduler: str | None = None
    # one mask per source (white = keep), for a set with `masks:`
    masks: tuple[str, ...] | None = None
    # a stereo run's capture (doe.core.stereo_sets.StereoCapture.to_dict), its set's folder
    # first in `sources`; None for an SfM run
    stereo: dict | None = None
    fail_for_test: bool = field(default=False, repr=False)
    sleep_for_test: float = field(default=0.0, repr=False)

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["spec"] = self.spec.to_dict()
        data["sources"], data["camera"] = list(self.sources), list(self.camera)
        for key, default in (("shared_features", None), ("developed_dir", None),
                             ("lock_scheduler", None), ("stereo", None),
                             ("fail_for_test", False),
                             ("sleep_for_test", 0.0)):
            if data[key] == default:
                del data[key]
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunPayload:
        truth = data.get("ground_truth")
        masks = tuple(data["masks"]) if data.get("masks") else None
        return cls(**{**data, "spec": RunSpec.from_dict(data["spec"]), "masks": masks,
                      "sources": tuple(data["sources"]), "camera": tuple(data["camera"]),
                      "ground_truth": GroundTruth(**truth) if truth else None})
