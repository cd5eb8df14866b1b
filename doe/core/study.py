"""Loading a study file: parse safely, validate everything, build the objects the runs use.

Everything is checked before any work starts — types and key names (pydantic), then meaning:
levels exist, constraints and analyses name real factors and levels, image folders hold readable
images, SfM options are pycolmap's, the grid is not empty. The first problem found is raised as
one StudyError naming the file, the line and the key path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from . import registry
from .calibration_file import (CALIBRATED_MODELS, CalibrationFileError, camera_prior,
                               read_camera_calibration)
from .cameras import camera_problem
from .checks import check_study
from .errors import StudyError, did_you_mean
from .frame_levels import declares_frames, extract_level_frames
from .image_check import check_images as check_images_in
from .image_check import problems_line, sizes_line
from .images import image_size
from .levels import (ROLES, Factor, LevelError, continuous_levels, level_value, levels_at,
                     parse_levels, split_levels)
from .paths import cache_dir
from .placed import placed_values
from .raw_files import list_raw_files
from .schema import ConstraintSpec, FactorSpec, StudyFile
from .sets import ImageSet, list_images, mask_files, materialize_video
from .stacks import StackError, find_stacks
from .stereo_sets import StereoSetError, check_stereo_study, read_stereo_folder
from .validation import first_error
from .video import VideoError, normalise_selection, open_video
from .yamlio import format_path, line_of, load_yaml


@dataclass
class Study:
    file: Path
    spec: StudyFile
    output: Path
    sets: dict[str, ImageSet]
    factors: dict[str, Factor]
    lines: dict = field(default_factory=dict, repr=False)
    # a space-filling / response-surface design's points: factor -> level name (placed.py)
    design_points: list[dict[str, str]] = field(default_factory=list, repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    def factor_for_role(self, role: str) -> Factor | None:
        return next((f for f in self.factors.values() if f.role == role), None)

    def error(self, path: tuple, message: str) -> StudyError:
        """A StudyError pointing at `path` in this study's file."""
        return StudyError(message, file=str(self.file), line=line_of(self.lines, path),
                          path=format_path(path) or None)


def load_study(path: str | Path, *, check_images: bool = True) -> Study:
    """Read and validate a study file; raise StudyError on the first problem."""
    path = Path(path)
    data, lines = load_yaml(path)
    if not isinstance(data, dict):
        raise StudyError("a study file is a mapping (name:, sets:, factors:, …)", file=str(path))
    try:
        spec = StudyFile.model_validate(data)
    except ValidationError as error:
        key_path, message = first_error(error, data, StudyFile)
        raise StudyError(message, file=str(path), line=line_of(lines, key_path),
                         path=format_path(key_path) or None) from None
    base = path.resolve().parent
    study = Study(file=path, spec=spec, lines=lines, sets={}, factors={},
                  output=(base / (spec.output or f"runs/{spec.name}")).resolve())
    study.sets = {name: _load_set(study, base, name, raw, check_images)
                  for name, raw in spec.sets.items()}
    study.factors = _load_factors(study)
    extract_level_frames(study)
    check_stereo_study(study)
    check_study(study)
    return study


def _load_set(study: Study, base: Path, name: str, raw, check_images: bool) -> ImageSet:
    where = ("sets", name)
    _check_source_keys(study, where, raw)
    camera = _camera(study, where, raw.camera, base)
    common = dict(name=name, camera=camera, reference_image=raw.reference_image,
                  description=raw.description,
                  ground_truth=(base / raw.ground_truth).resolve() if raw.ground_truth else None)
    if common["ground_truth"] is not None and not common["ground_truth"].is_dir():
        raise study.error(where + ("ground_truth",),
                          f"no COLMAP model folder at {common['ground_truth']}")
    if raw.masks is not None and (raw.synthetic is not None or raw.video is not None or
                                  raw.stack or raw.pattern):
        raise study.error(where + ("masks",), "masks belong to a folder set of images (one "
                          "mask per image); this set is generated, a video or focus stacks")
    if raw.stereo is not None:
        return _stereo_set(study, where, base, raw, common)
    if raw.synthetic is not None:
        if raw.stack or raw.pattern:
            raise study.error(where + ("stack" if raw.stack else "pattern",),
                              "`stack`/`pattern` describe a folder; a synthetic macro preset "
                              "(macro_coin, macro_figurine) generates stacks by itself")
        return ImageSet(synthetic=_synthetic_params(study, where, raw.synthetic), **common)
    if raw.video is not None:
        return _video_set(study, where, (base / raw.video).resolve(), raw, common)
    folder = (base / raw.path).resolve()
    if raw.stack or raw.pattern:
        return _stack_set(study, where, folder, raw, check_images, common)
    images = _folder_images(study, where + ("path",), folder, check_images,
                            per_size=bool(camera and camera.get("per_size")))
    _check_calibrated_size(study, where, raw, camera, folder / images[0], base)
    if raw.reference_image and raw.reference_image not in images:
        raise study.error(where + ("reference_image",),
                          f"{raw.reference_image!r} is not an image of {folder}"
                          f"{did_you_mean(raw.reference_image, images)}")
    masks = _masks(study, where + ("masks",), (base / raw.masks).resolve(), folder, images,
                   check_images) if raw.masks is not None else None
    return ImageSet(folder=folder, images=tuple(images), masks=masks, **common)


def _masks(study: Study, where: tuple, masks: Path, folder: Path, images: list[str],
           check_images: bool) -> Path:
    """The mask folder of a folder set: every image has a mask of its own size."""
    if not masks.is_dir():
        raise study.error(where, f"no such folder: {masks}")
    found = dict(zip(images, mask_files(masks, images)))
    missing = [name for name, mask in found.items() if mask is None]
    if missing:
        shown = ", ".join(missing[:3]) + (f" and {len(missing) - 3} more" if len(missing) > 3
                                          else "")
        raise study.error(where, f"{len(missing)} images have no mask in {masks}: {shown}")
    for name in images if check_images else ():
        size, expected = image_size(found[name]), image_size(folder / name)
        if size != expected:
            raise study.error(where, f"mask {found[name].name} is {size[0]}×{size[1]} px but image "
                              f"{name} is {expected[0]}×{expected[1]}")
    return masks


def _check_source_keys(study: Study, where: tuple, raw) -> None:
    """A set has exactly one source — path, synthetic or video — and only the keys it uses."""
    given = [key for key in ("path", "synthetic", "video") if getattr(raw, key) is not None]
    if not given:
        raise study.error(where, "an image set has `path` (a folder), `synthetic` or `video`")
    if "video" in given and len(given) > 1:
        other = next(key for key in given if key != "video")
        raise study.error(where + ("video",), f"a set has one source: `video` (a clip) or "
                          f"`{other}`, not both")
    if len(given) > 1:
        raise study.error(where, "an image set has either `path` (a folder) or `synthetic`")
    if raw.frames is not None and raw.video is None:
        raise study.error(where + ("frames",), "`frames` chooses the frames of a `video`; "
                          "this set has none")
    if raw.video is not None and (raw.stack or raw.pattern):
        raise study.error(where + ("stack" if raw.stack else "pattern",),
                          "`stack`/`pattern` describe a folder of focus stacks, not a video")


def _video_set(study: Study, where: tuple, video: Path, raw, common: dict) -> ImageSet:
    """The clip's chosen frames, extracted into the study's cache once (and read from it after:
    like the image checks, loading a study reads what its runs will use, so a clip that does
    not decode or a selection that keeps too few frames is found before any run starts).
    Under a FRAMES factor the levels choose the frames (doe.core.frame_levels) instead."""
    if declares_frames(study.spec):
        if raw.frames is not None:
            raise study.error(where + ("frames",), "the FRAMES factor chooses the frames of "
                              "every video set: make this selection one of its levels")
        try:
            open_video(video).release()
        except VideoError as error:
            raise study.error(where + ("video",), str(error)) from None
        return ImageSet(video=video, **common)
    try:
        selection = normalise_selection(raw.frames.model_dump() if raw.frames else None)
        open_video(video).release()
        folder, names = materialize_video(study.output, video, selection)
    except VideoError as error:
        key = tuple(error.key.split("."))
        if key[0] == "frames" and raw.frames is None:
            key = ("video",)
        raise study.error(where + key, str(error)) from None
    if raw.reference_image and raw.reference_image not in names:
        raise study.error(where + ("reference_image",),
                          f"{raw.reference_image!r} is not one of the frames kept from {video}"
                          f"{did_you_mean(raw.reference_image, names)}")
    return ImageSet(folder=folder, images=tuple(names), video=video, frames=selection, **common)


def _stereo_set(study: Study, where: tuple, base: Path, raw, common: dict) -> ImageSet:
    """A folder holding a stereo rig's capture (doe.core.stereo_sets); a synthetic tank set
    is a stereo set by its preset and takes no `stereo:`."""
    if raw.path is None:
        raise study.error(where + ("stereo",), "`stereo:` describes a folder's capture: give "
                          "its `path` (a synthetic tank set is `synthetic: {preset: tank_*}`)")
    clash = next((key for key in ("masks", "stack", "pattern", "camera", "ground_truth",
                                  "reference_image") if getattr(raw, key)), None)
    if clash:
        raise study.error(where + (clash,), f"`{clash}` belongs to an SfM image set; a stereo "
                          f"set gives its calibration and mask under `stereo:`")
    folder = (base / raw.path).resolve()
    try:
        capture = read_stereo_folder(folder, raw.stereo, base)
    except StereoSetError as error:
        key = ("path",) if error.key == "path" else ("stereo", error.key)
        raise study.error(where + key, str(error)) from None
    return ImageSet(folder=folder, stereo=capture, **common)


def _stack_set(study: Study, where: tuple, folder: Path, raw, check_images: bool,
               common: dict) -> ImageSet:
    if not raw.stack:
        raise study.error(where + ("pattern",), "`pattern` names the frames of a stack set: "
                          "add `stack: true`")
    if not folder.is_dir():
        raise study.error(where + ("path",), f"no such folder: {folder}")
    try:
        stacks = find_stacks(folder, raw.pattern, read_sizes=check_images)
    except StackError as error:
        raise study.error(where + ("pattern" if raw.pattern else "path",),
                          f"stack set {folder}: {error}") from None
    return ImageSet(folder=folder, stacks=tuple(stacks), **common)


def _synthetic_params(study: Study, where: tuple, raw) -> dict:
    params = {k: v for k, v in raw.model_dump().items() if v is not None}
    try:
        return registry.set_source("synthetic").validate(params)
    except ValueError as error:
        key = str(error).split(":", 1)[0]
        sub = (key,) if key in params else ()
        raise study.error(where + ("synthetic",) + sub, str(error)) from None


def _camera(study: Study, where: tuple, raw, base: Path) -> dict | None:
    if raw is None:
        return None
    if raw.calibration is not None:
        return _calibrated_camera(study, where + ("camera",), raw, base)
    camera = raw.model_dump()
    del camera["calibration"]  # the camera goes into run ids: unchanged for existing studies
    if not camera["per_size"]:
        del camera["per_size"]
    problem = camera_problem(camera)
    if problem:
        raise study.error(where + ("camera", problem[0]), problem[1])
    return camera


def _calibrated_camera(study: Study, where: tuple, raw, base: Path) -> dict:
    """The prior a calibration file gives: its numbers, not its path, go into run ids, so
    moving the file changes nothing and recalibrating runs again."""
    for key in ("focal_length_px", "principal_point", "per_size"):
        if getattr(raw, key):
            raise study.error(where + (key,), f"`calibration` gives the camera; leave `{key}` "
                              f"out")
    model = raw.model if "model" in raw.model_fields_set else "OPENCV"
    problem = camera_problem({"model": model})
    if problem:
        raise study.error(where + problem[:1], problem[1])
    if model not in CALIBRATED_MODELS:
        raise study.error(where + ("model",), f"a calibration fills "
                          f"{', '.join(CALIBRATED_MODELS)}, not {model}")
    try:
        return camera_prior(read_camera_calibration(base / raw.calibration), model)
    except CalibrationFileError as error:
        raise study.error(where + ("calibration",), str(error)) from None


def _check_calibrated_size(study: Study, where: tuple, raw, camera: dict | None,
                           image: Path, base: Path) -> None:
    """A calibration holds for the image size it was made at; a PYR level scales the prior
    from there, so only the set's own (full-resolution) images must match it."""
    if not camera or "image_size" not in camera:
        return
    width, height = image_size(image)
    if [width, height] != camera["image_size"]:
        calibrated = "x".join(map(str, camera["image_size"]))
        raise study.error(where + ("camera", "calibration"),
                          f"{(base / raw.camera.calibration).resolve()} was calibrated on "
                          f"{calibrated} images, the set's images are {width}x{height} "
                          f"({image})")


def _folder_images(study: Study, where: tuple, folder: Path, check_images: bool,
                   per_size: bool = False) -> list[str]:
    if not folder.is_dir():
        raise study.error(where, f"no such folder: {folder}")
    images = list_images(folder)
    raw = not images  # a folder of camera RAW files only (doe.core.raw_files)
    if raw:
        images = list_raw_files(folder)
    if not images:
        raise study.error(where, f"no images (.jpg, .png, .tif, or camera RAW files) in {folder}")
    if len(images) < 2:
        raise study.error(where, f"only one image ({images[0]}) in {folder}; SfM needs two or more")
    if check_images:
        infos = check_images_in(folder, images, cache_dir(study.output), raw=raw)
        problem = problems_line(infos)
        if problem:
            raise study.error(where, f"{problem} in {folder}")
        sizes = sizes_line(infos)
        if sizes and not per_size:
            raise study.error(where, f"{sizes} in {folder}; one camera per set needs one size "
                              f"(or set `camera: {{per_size: true}}` for one camera per size)")
    return images


def _load_factors(study: Study) -> dict[str, Factor]:
    factors, roles = {}, {}
    if not study.spec.factors:
        raise study.error(("factors",), "a study needs at least one factor")
    _check_continuous_roles(study)
    placed = placed_values(study)
    for name, raw in study.spec.factors.items():
        where = ("factors", name)
        if isinstance(raw, FactorSpec) and raw.range is not None:
            factors[name] = _continuous_factor(study, name, raw, placed.get(name))
            continue
        if isinstance(raw, FactorSpec):
            if raw.levels is None:
                raise study.error(where, "a factor has `levels`, or `range` (continuous)")
            role, levels, level_path = raw.role or _role_of(name), raw.levels, where + ("levels",)
        else:
            role, levels, level_path = _role_of(name), raw, where
        if role in roles:
            raise study.error(where, f"two factors play the role {role}: {roles[role]} and {name}")
        if role != "other":
            roles[role] = name
        try:
            factors[name] = Factor(name=name, role=role,
                                   levels=parse_levels(role, levels, set_names=list(study.sets)))
        except LevelError as error:
            raise study.error(level_path + error.path, str(error)) from None
    return factors


def _check_continuous_roles(study: Study) -> None:
    """A continuous factor has role other, a range and no levels, and sets one thing."""
    for name, raw in study.spec.factors.items():
        if not isinstance(raw, FactorSpec) or raw.range is None:
            continue
        where = ("factors", name)
        role = raw.role or _role_of(name)
        if role != "other":
            raise study.error(where + ("role",), f"a continuous factor (range) has role other, "
                              f"not the categorical role {role}")
        if raw.levels is not None:
            raise study.error(where, "a continuous factor has `range` or `levels`, not both")
        if (raw.sfm is None) == (raw.applies_to is None):
            raise study.error(where, "a continuous factor sets an SfM option (`sfm: "
                              "group.option`) or a method parameter (`applies_to: {EN: ACE, "
                              "param: alpha}`)")


def _continuous_factor(study: Study, name: str, raw: FactorSpec, placed=None) -> Factor:
    """A factor with `range: [low, high]`: levels setting an SfM option (`sfm:`) or a method
    parameter (`applies_to: {EN: METHOD, param: NAME}`) — `steps` equally spaced values, or
    the distinct values a space-filling / response-surface design `placed` (ascending). A
    method parameter acts only on that method's runs, so the other methods run at the middle
    level only (a constraint says so): otherwise their runs would differ in name only."""
    where = ("factors", name)
    method, param = None, None
    if raw.applies_to is not None:
        method, param = _applies_to(study, where + ("applies_to",), raw.applies_to)
    low, high = raw.range
    try:
        if placed is None:
            levels = continuous_levels(low, high, raw.steps, sfm=raw.sfm, param=param,
                                       method=method)
        else:
            levels = levels_at(np.unique([level_value(v) for v in placed]), sfm=raw.sfm,
                               param=param, method=method)
    except LevelError as error:
        raise study.error(where + ("range",), str(error)) from None
    factor = Factor(name=name, role="other", levels=levels, range=(float(low), float(high)))
    if method is not None:
        _centre_elsewhere(study, name, factor, method)
    return factor


def _applies_to(study: Study, where: tuple, target: dict) -> tuple[str, str]:
    roles = [key for key in target if key != "param"]
    if roles != ["EN"] or "param" not in target:
        raise study.error(where, "applies_to names the method and its parameter: "
                          "{EN: ACE, param: alpha}")
    return str(target["EN"]), str(target["param"])


def _centre_elsewhere(study: Study, name: str, factor: Factor, method: str) -> None:
    """Add the constraint: runs of other EN levels use the middle level of `factor` only (the
    range's centre for equally spaced or response-surface levels; the median value of a
    space-filling design's)."""
    en = next((n for n, raw in study.spec.factors.items() if _role_of(n) == "EN" or (
        isinstance(raw, FactorSpec) and raw.role == "EN")), None)
    if en is None:
        raise study.error(("factors", name, "applies_to"), "applies_to names EN, but the study "
                          "has no EN factor")
    raw = study.spec.factors[en]
    names = [label for _, label, _ in split_levels(raw.levels if isinstance(raw, FactorSpec)
                                                   else raw)]
    if method not in names:
        raise study.error(("factors", name, "applies_to", "EN"), f"{en} has no level {method!r}"
                          f"{did_you_mean(method, names)} (levels: {', '.join(names)})")
    others = [label for label in names if label != method]
    if others:
        centre = factor.levels[len(factor.levels) // 2].name
        study.spec.constraints.append(ConstraintSpec(
            when={en: others}, then={name: [centre]},
            reason=f"{name} acts on {en}={method} only"))


def _role_of(name: str) -> str:
    return name if name in ROLES else "other"

