"""What one run computes, as typed data: the contract between the grid and everything that runs.

A `RunSpec` is everything that determines a run's result; its `identity()` (everything but the
set's display name and the seed) is what the cell id hashes, and with the seed, the runner's and
pycolmap's versions, the run id. `to_dict` / `from_dict` give the plain-JSON form written to a
run's config.json and sent to a worker in another interpreter; the keys of that form are part
of every run id, so they never change.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any


@dataclass(frozen=True)
class MethodSpec:
    """The enhancement method of a run: EN level name of the method, its code version, every
    parameter (defaults filled in), and the set's reference image name for methods that use
    one (HIST), else None."""

    name: str
    version: str
    params: dict[str, Any] = field(default_factory=dict)
    reference_image: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "version": self.version, "params": dict(self.params),
                "reference_image": self.reference_image}


@dataclass(frozen=True)
class RunSpec:
    """One dataset's pre-processing and SfM settings.

    `images` is the set's content fingerprint (``images:…`` or ``synthetic:…``); `synthetic`
    the generator parameters of a synthetic set with the levels' overrides merged in (None for
    a folder set); `camera` the study's camera prior of a folder set; `sfm` pycolmap options by
    group; `seed` is None for a cell (before replicates give it one). `fusion` is the focus-stack
    fusion of a stack set (applied before the enhancement), None for a set of single images —
    and then absent from `to_dict`, so run ids of studies without stacks stay what they were.
    `raw` is the development of a RAW set's files (applied first), None for any other set and
    then absent from `to_dict` too. `frames` is a FRAMES level's selection of a video set's
    frames (normalised, doe.core.video), None without one and then absent from `to_dict`; it
    says where the run's frames are, and is left out of `identity()` because the `images`
    fingerprint holds it already (a level choosing the frames a set's own `frames:` chose
    gives the same runs). `stereo` is the TECH level's technique of a run on a stereo set
    (doe.core.stereo_sets), None for an SfM run and then absent from `to_dict`; a stereo run
    reads `channel` and `pyramid` as the channel and level it matches in, and its `method`
    is OR (no enhancement).
    """

    method: MethodSpec
    channel: str
    pyramid: int
    set: str
    synthetic: dict[str, Any] | None
    images: str
    camera: dict[str, Any] | None
    sfm: dict[str, Any]
    seed: int | None = None
    fusion: MethodSpec | None = None
    raw: MethodSpec | None = None
    frames: dict[str, Any] | None = None
    stereo: MethodSpec | None = None

    def to_dict(self) -> dict[str, Any]:
        data = {"method": self.method.to_dict(), "channel": self.channel,
                "pyramid": self.pyramid, "set": self.set, "synthetic": self.synthetic,
                "images": self.images, "camera": self.camera, "sfm": self.sfm}
        if self.fusion is not None:
            data["fusion"] = self.fusion.to_dict()
        if self.raw is not None:
            data["raw"] = self.raw.to_dict()
        if self.frames is not None:
            data["frames"] = dict(self.frames)
        if self.stereo is not None:
            data["stereo"] = self.stereo.to_dict()
        return data if self.seed is None else {**data, "seed": self.seed}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunSpec:
        return cls(method=MethodSpec(**data["method"]), channel=data["channel"],
                   pyramid=int(data["pyramid"]), set=data["set"], synthetic=data["synthetic"],
                   images=data["images"], camera=data["camera"], sfm=data["sfm"],
                   seed=data.get("seed"),
                   fusion=MethodSpec(**data["fusion"]) if data.get("fusion") else None,
                   raw=MethodSpec(**data["raw"]) if data.get("raw") else None,
                   frames=data.get("frames"),
                   stereo=MethodSpec(**data["stereo"]) if data.get("stereo") else None)

    def identity(self) -> dict[str, Any]:
        """What decides the result: everything but the set's name (a label), the seed and the
        frame selection (in `images` already); of a stereo run, neither the SfM options nor
        the camera prior either, which it does not read."""
        data = self.to_dict()
        data.pop("set")
        data.pop("seed", None)
        data.pop("frames", None)
        if self.stereo is not None:
            data.pop("sfm")
            data.pop("camera")
        return data

    def with_seed(self, seed: int) -> RunSpec:
        return replace(self, seed=seed)
