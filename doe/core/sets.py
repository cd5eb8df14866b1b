"""Image sets of a study: a folder of images, a folder of focus stacks (`stacks`), a synthetic
scene generated once and cached (the macro presets generate focus stacks), or frames chosen from
a video clip and written once into the cache (`video`; then `folder` and `images` are those
frames, so the set is used like a folder set).

A set's fingerprint goes into every run id: for a folder, the names and content hashes of its
images (of a stack set: every view's frames, ``stacks:…``); for a synthetic set, its normalised generator parameters and the generator's version
(the images are a pure function of those); for a video set, the clip's content hash, the
normalised frame selection and the frame chooser's version (``video:…``; the frames are a pure
function of those, so neither the clip's file name nor the set's name moves a run id).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import registry
from .paths import frames_cache, sets_dir
from .raw_files import is_raw_name
from .stacks import ViewStack, stacks_from_subfolders

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")


@dataclass(frozen=True)
class ImageSet:
    name: str
    folder: Path | None = None          # a folder of images
    synthetic: dict | None = None       # normalised generator parameters
    camera: dict | None = None
    ground_truth: Path | None = None
    reference_image: str | None = None
    description: str | None = None
    images: tuple[str, ...] = field(default=())  # file names, for folder sets
    stacks: tuple[ViewStack, ...] = field(default=())  # views of a folder stack set
    video: Path | None = None           # the clip of a video set (folder: its chosen frames)
    frames: dict | None = None          # a video set's normalised frame selection
    masks: Path | None = None           # a folder set's masks (mask_files), white = keep
    stereo: Any = None                  # a folder stereo set's StereoCapture (stereo_sets)

    @property
    def is_stereo(self) -> bool:
        """A stereo rig's capture: TECH runs on it instead of SfM (doe.core.stereo_sets)."""
        if self.is_synthetic:
            return registry.set_source("synthetic").stereo(self.synthetic)
        return self.stereo is not None

    @property
    def is_video(self) -> bool:
        return self.video is not None

    @property
    def sfm_defaults(self) -> dict:
        """SfM options this set's runs use unless the study says otherwise: a video's frames
        overlap their neighbours in time order, so matching each with the next ones
        (sequential) finds the pairs that exhaustive matching would at a fraction of the cost."""
        return {"matcher": "sequential"} if self.is_video else {}

    @property
    def is_raw(self) -> bool:
        """A folder of camera RAW files (doe.core.raw_files): a RAW level develops them."""
        return bool(self.images) and all(is_raw_name(name) for name in self.images)

    @property
    def is_synthetic(self) -> bool:
        return self.synthetic is not None

    @property
    def is_stack(self) -> bool:
        """Its views are focus stacks (a FUSION level turns each into one image)."""
        if self.is_synthetic:
            return registry.set_source("synthetic").stacks(self.synthetic)
        return bool(self.stacks)


def list_images(folder: Path) -> list[str]:
    """Image file names in a folder, sorted (the order SfM sees them in)."""
    return sorted(p.name for p in Path(folder).iterdir()
                  if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)


_HASH_CACHE: dict[tuple, str] = {}


def file_digest(path: Path) -> str:
    """sha256 of a file's bytes, cached per (path, size, mtime) within the process."""
    stat = path.stat()
    key = (str(path), stat.st_size, stat.st_mtime_ns)
    if key not in _HASH_CACHE:
        digest = hashlib.sha256()
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        _HASH_CACHE[key] = digest.hexdigest()
    return _HASH_CACHE[key]


def synthetic_fingerprint(params: dict) -> str:
    version = registry.set_source("synthetic").version_of(params)
    blob = json.dumps({"params": params, "generator": version}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def video_fingerprint(video: Path, selection: dict) -> str:
    from .video import FRAMES_VERSION

    blob = json.dumps({"video": file_digest(Path(video)), "frames": selection,
                       "chooser": FRAMES_VERSION}, sort_keys=True)
    return "video:" + hashlib.sha256(blob.encode()).hexdigest()[:20]


def video_frames_folder(output: Path, video: Path, selection: dict) -> Path:
    """Where a clip's frames under a selection are (or will be) written."""
    return frames_cache(output) / video_fingerprint(video, selection).split(":", 1)[1]


def materialize_video(output: Path, video: Path, selection: dict) -> tuple[Path, list[str]]:
    """(folder, frame names) of a clip's chosen frames, extracted on first use (VideoError when
    the clip does not decode or the selection keeps fewer than two frames)."""
    from .video import extract_frames

    folder = video_frames_folder(output, video, selection)
    return folder, extract_frames(Path(video), selection, folder)


def with_set_defaults(sfm: dict, image_set: ImageSet) -> dict:
    """`sfm` with the set's defaults for what it leaves open. A `pairing:` group without a
    `matcher` was checked as the exhaustive matcher's options, so it keeps exhaustive."""
    defaults = image_set.sfm_defaults
    if "matcher" in defaults and ("matcher" in sfm or "pairing" in sfm):
        defaults = {k: v for k, v in defaults.items() if k != "matcher"}
    return {**defaults, **sfm}


def set_fingerprint(image_set: ImageSet, synthetic_overrides: dict | None = None) -> str:
    if image_set.is_video:
        return video_fingerprint(image_set.video, image_set.frames)
    if image_set.is_synthetic:
        return "synthetic:" + synthetic_fingerprint(synthetic_params(image_set, synthetic_overrides))
    digest = hashlib.sha256()
    if image_set.stereo is not None:
        for path in image_set.stereo.files():
            relative = Path(path).relative_to(image_set.folder) if Path(path).is_relative_to(
                image_set.folder) else Path(path).name
            digest.update(f"{relative}\0{file_digest(Path(path))}\n".encode())
        if image_set.stereo.sample:
            digest.update(f"sample:{image_set.stereo.sample}".encode())
        return "stereo:" + digest.hexdigest()[:20]
    if image_set.stacks:
        for stack in image_set.stacks:
            for frame in stack.frames:
                digest.update(f"{stack.name}/{frame.name}\0{file_digest(frame)}\n".encode())
        return "stacks:" + digest.hexdigest()[:20]
    for name in image_set.images:
        digest.update(f"{name}\0{file_digest(image_set.folder / name)}\n".encode())
    if image_set.masks is not None:  # only then: the sets without masks keep their run ids
        for name, mask in zip(image_set.images, mask_files(image_set.masks, image_set.images)):
            digest.update(f"mask:{name}\0{file_digest(mask)}\n".encode())
    return "images:" + digest.hexdigest()[:20]


def mask_files(folder: Path, image_names) -> list[Path | None]:
    """The mask of each image in a mask folder: the file with the image's stem and any image
    suffix (img_01.jpg → img_01.png; the first in name order), None where there is none. The
    folder is listed once for all the images."""
    by_stem: dict[str, Path] = {}
    for name in list_images(folder):
        by_stem.setdefault(Path(name).stem, Path(folder) / name)
    return [by_stem.get(Path(name).stem) for name in image_names]



def synthetic_params(image_set: ImageSet, overrides: dict | None = None) -> dict:
    """The set's generator parameters with a factor level's overrides (e.g. turbidity) applied."""
    if not overrides:
        return image_set.synthetic
    return registry.set_source("synthetic").validate({**image_set.synthetic, **overrides})


def synthetic_folder(output: Path, params: dict) -> Path:
    """Where a synthetic set with these parameters is (or will be) generated: named by the
    parameters its images depend on, so sets that differ only in how runs read them share it."""
    rendered = registry.set_source("synthetic").rendered(params)
    return sets_dir(output) / synthetic_fingerprint(rendered)


def is_generated(output: Path, params: dict) -> bool:
    """True when the synthetic set with these parameters is in the cache, complete."""
    folder = synthetic_folder(output, params)
    # an underwater or macro set is complete with its scene.json, a tank set with its
    # truth.json (each generator writes its folder atomically, that file inside)
    return any((folder / name).exists() for name in ("scene.json", "truth.json"))


def materialize_synthetic(output: Path, params: dict) -> Path:
    """Generate the set once; later calls return the cached folder."""
    folder = synthetic_folder(output, params)
    if not is_generated(output, params):
        registry.set_source("synthetic").generate(folder, **params)
    return folder


def synthetic_stacks(folder: Path) -> list[ViewStack]:
    """The view stacks of a generated stack set (folder/stacks/<view>/)."""
    return stacks_from_subfolders(folder / "stacks")


def set_stacks(study, set_name: str) -> list[ViewStack]:
    """The view stacks of a stack set (generating a synthetic one on first use)."""
    image_set = study.sets[set_name]
    if image_set.is_synthetic:
        return synthetic_stacks(materialize_synthetic(study.output, image_set.synthetic))
    return list(image_set.stacks)


def set_images(study, set_name: str, synthetic_overrides: dict | None = None,
               frames: dict | None = None) -> list[Path]:
    """The image files of a set (generating a synthetic set on first use); of a video set
    under a FRAMES level, the frames of that level's selection `frames` (extracted when the
    cache lost them)."""
    image_set = study.sets[set_name]
    if frames is not None and image_set.is_video:
        folder, names = materialize_video(study.output, image_set.video, frames)
        return [folder / name for name in names]
    if image_set.is_synthetic:
        folder = materialize_synthetic(study.output,
                                       synthetic_params(image_set, synthetic_overrides))
        return [folder / "images" / name for name in list_images(folder / "images")]
    return [image_set.folder / name for name in image_set.images]
