"""Sharing SIFT features between runs that see the same images with the same extraction options.

Replicates (same dataset, another seed) and levels that change only matching or mapping options
extract exactly the same features: SIFT draws no random numbers, and a run extracts with one
thread. So the first such run keeps a copy of its database as it is right after extraction
(keypoints, descriptors, cameras, image ids) and the others start from that copy: identical
inputs to matching, identical results, one extraction instead of one per run. A run that
starts while another is extracting the same key waits on the key's lock and copies
(runners.steps.sfm), so the extraction is done once even by users that start together.

A copy is only kept for keys that more than one pending run uses, and deleted once the last of
them has finished (runners.kept), so a study's disk use does not grow by one database per dataset.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from doe.core.grid import RUNNER_VERSION, content_hash
from doe.core.paths import features_cache
from doe.core.runspec import RunSpec

from .kept import KeptWork
from .steps.dataset import SFM_IMAGE_SUFFIX
from .steps.sfm import EXTRACTION_DEFAULTS

# the parts of a run spec that decide the features: not the seed, matching or mapping options
_IMAGE_KEYS = ("method", "channel", "pyramid", "synthetic", "images", "camera", "fusion", "raw")
_EXTRACTION_SFM_KEYS = ("extraction", "camera_model")


def features_dir(output: Path) -> Path:
    return features_cache(output)


def feature_key(spec: RunSpec) -> str:
    import pycolmap

    data = spec.to_dict()
    sfm = {k: spec.sfm[k] for k in _EXTRACTION_SFM_KEYS if k in spec.sfm}
    # the database names the images, suffix included: features kept when runs wrote another
    # format do not match this version's image files; `fusion` is only in the data of stack
    # sets and `raw` in that of RAW sets, so other keys stay what they were
    return content_hash({**{k: data[k] for k in _IMAGE_KEYS if k in data}, "sfm": sfm,
                         "runner": RUNNER_VERSION, "pycolmap": pycolmap.__version__,
                         "image_suffix": SFM_IMAGE_SUFFIX,
                         "extraction_defaults": EXTRACTION_DEFAULTS}, 24)


def kept_features(output: Path):
    """Features kept for the runs that share them (keys with two users or more)."""
    return KeptWork(features_dir(output), feature_key, min_users=2)


def sharing_order(runs) -> list:
    """The runs with, for each feature key, its first user before any key's second user.

    Sorted by pyramid level first (lowest level = most pixels = longest, so no core idles at
    the end), then by how many runs of the same key come before: the first users extract and
    keep the features while the other keys' first users run, so later users find them ready.
    """
    seen: Counter = Counter()
    ranked = []
    for index, run in enumerate(runs):
        key = feature_key(run.spec)
        ranked.append((run.spec.pyramid, seen[key], index, run))
        seen[key] += 1
    return [run for *_, run in sorted(ranked, key=lambda item: item[:3])]
