"""From a study's runs to payloads: plain data that says everything a run needs to execute."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from doe.core.grid import content_hash
from doe.core.images import image_size, read_grey
from doe.core.paths import developed_cache, enhanced_cache, run_dir
from doe.core.runspec import RunSpec
from doe.core.sets import (is_generated, list_images, mask_files, materialize_synthetic,
                           materialize_video, set_images, synthetic_folder, synthetic_stacks)
from doe.core.stacks import ViewStack
from doe.core.stereo_sets import StereoCapture, find_capture
from runners.steps.dataset import camera_params_from_spec, raw_camera
from runners.steps.payload import GroundTruth, RunPayload
from runners.steps.sfm import cam_from_world_poses, exif_camera, load_model, read_camera

from .fused import fuse_set, fused_folder, fused_key
from .kept import KeptWork


def cache_root(output: Path) -> Path:
    return enhanced_cache(output)


def enhancement_key(spec: RunSpec) -> str:
    """One cache folder per method (with its parameters) × image set: what its entries share."""
    key = {"method": spec.method.to_dict(), "images": spec.images, "synthetic": spec.synthetic}
    if spec.fusion is not None:       # stack sets only: other keys stay what they were
        key["fusion"] = spec.fusion.to_dict()
    if spec.raw is not None:          # RAW sets only, likewise
        key["raw"] = spec.raw.to_dict()
    return content_hash(key, 24)


def developed_key(spec: RunSpec) -> str:
    """One cache folder per RAW level × RAW set, shared by its EN, CH and PYR variants ("-"
    for a run of any other set, which never makes that folder)."""
    if spec.raw is None:
        return "-"
    return content_hash({"raw": spec.raw.to_dict(), "images": spec.images}, 24)


def developed_dir(output: Path, spec: RunSpec) -> Path | None:
    """Where a RAW run spec's developed images are cached (None for any other set)."""
    return developed_cache(output) / developed_key(spec) if spec.raw is not None else None


def kept_developed(output: Path):
    """Developed RAW images kept for every pending run of the same RAW level × set."""
    return KeptWork(developed_cache(output), developed_key)


def cache_dir(output: Path, spec: RunSpec) -> Path:
    return cache_root(output) / enhancement_key(spec)


def kept_enhancements(output: Path):
    """Enhanced images kept for every pending run of the same method × image set."""
    return KeptWork(cache_root(output), enhancement_key)


def materialize_sets(study, runs, *, jobs: int = 1) -> None:
    """Generate every synthetic set, fuse every stack set and extract every video set's frames
    the runs need, once, before any run starts (`jobs` views fused in parallel). Loading the
    study extracted the frames already; this puts them back if the cache lost them since.
    Synthetic sets are generated first, `jobs` at a time (a tank study renders one set per
    object and water)."""
    _generate_synthetic(study.output, runs, jobs)
    seen = set()
    for run in runs:
        image_set = study.sets[run.spec.set]
        if image_set.is_video and run.spec.images not in seen:
            seen.add(run.spec.images)
            materialize_video(study.output, image_set.video,
                              run.spec.frames or image_set.frames)
        if run.spec.fusion is not None and fused_key(run.spec) not in seen:
            seen.add(fused_key(run.spec))
            fused_images(study, run.spec, jobs=jobs)


def _generate_synthetic(output: Path, runs, jobs: int) -> None:
    todo = {}   # one per folder: sets that differ only in how runs read them share one
    for run in runs:
        params = run.spec.synthetic
        if params is not None and not is_generated(output, params):
            todo.setdefault(synthetic_folder(output, params), params)
    if jobs > 1 and len(todo) > 1:
        from joblib import Parallel, delayed

        Parallel(n_jobs=min(jobs, len(todo)))(
            delayed(materialize_synthetic)(output, params) for params in todo.values())
        return
    for params in todo.values():
        materialize_synthetic(output, params)


def _synthetic_folder(study, spec: RunSpec) -> Path:
    return materialize_synthetic(study.output, spec.synthetic)


def spec_stacks(study, spec: RunSpec) -> list[ViewStack]:
    """The view stacks of a stack set (generated first when synthetic)."""
    if spec.synthetic is not None:
        return synthetic_stacks(_synthetic_folder(study, spec))
    return list(study.sets[spec.set].stacks)


def fused_images(study, spec: RunSpec, *, jobs: int = 1) -> list[Path]:
    """The fused `<view>.png` of every view of a stack set under the spec's fusion (made once)."""
    return fuse_set(spec_stacks(study, spec), spec.fusion, fused_folder(study.output, spec),
                    jobs=jobs)


def spec_images(study, spec: RunSpec) -> list[Path]:
    """The image files a run spec uses: the fused views of a stack set, its synthetic set (with
    the levels' overrides already merged into spec.synthetic by the grid), the set's folder or
    the frames of a video set that the spec's FRAMES level chose."""
    if spec.fusion is not None:
        return fused_images(study, spec)
    if spec.synthetic is None:
        return set_images(study, spec.set, frames=spec.frames)
    folder = _synthetic_folder(study, spec) / "images"
    return [folder / name for name in list_images(folder)]


def set_camera(study, spec: RunSpec, sources: list[Path]):
    """(model, width, height, params or None) of a run spec's set at full resolution."""
    image_set = study.sets[spec.set]
    if image_set.is_synthetic:
        return read_camera(_synthetic_folder(study, spec) / "ground_truth")
    if spec.raw is not None:
        return raw_camera(sources[0], image_set.camera)
    if spec.fusion is not None:       # fused PNGs carry no EXIF: the stack's first frame does
        sources = [spec_stacks(study, spec)[0].frames[0]]
    read_grey(sources[0], reduce=2)  # names the file when it does not decode
    if image_set.camera and image_set.camera.get("params"):   # from a calibration file
        width, height = image_size(sources[0])
        return image_set.camera["model"], width, height, tuple(image_set.camera["params"])
    if image_set.camera and image_set.camera.get("focal_length_px"):
        width, height = image_size(sources[0])
        model, params = camera_params_from_spec(image_set.camera, width, height)
        return model, width, height, params
    model, width, height, params, has_prior = exif_camera(sources[0])
    return model, width, height, (params if has_prior else None)


def ground_truth(study, spec: RunSpec) -> GroundTruth | None:
    """The set's ground-truth model and scene extent, when it has one."""
    image_set = study.sets[spec.set]
    if image_set.is_synthetic:
        folder = _synthetic_folder(study, spec)
        scene = json.loads((folder / "scene.json").read_text())
        return GroundTruth(model=str(folder / "ground_truth"), extent=scene_extent(scene))
    if image_set.ground_truth is None:
        return None
    return GroundTruth(model=str(image_set.ground_truth),
                       extent=model_extent(image_set.ground_truth))


def scene_extent(scene: dict) -> float:
    """The diagonal of the synthetic scene's bounding box, in metres (from scene.json)."""
    extent = scene["extent"]
    if "diagonal_m" in extent:
        return float(extent["diagonal_m"])
    return float(np.linalg.norm(np.subtract(extent["max"], extent["min"])))


def model_extent(model_dir: Path) -> float:
    """Bounding-box diagonal of a model's points (or camera centres when it has no points)."""
    model = load_model(model_dir)
    points = np.array([p.xyz for p in model.points3D.values()]) if model.num_points3D() else \
        np.array([c for _, c in cam_from_world_poses(model).values()])
    return float(np.linalg.norm(points.max(0) - points.min(0)))


def source_masks(study, spec: RunSpec, sources: list[Path]) -> tuple[str, ...] | None:
    """The mask of every source of a folder set with `masks:` (None for other sets)."""
    image_set = study.sets.get(spec.set)
    if image_set is None or image_set.masks is None or spec.synthetic is not None \
            or spec.fusion is not None:
        return None
    return tuple(str(mask) for mask in
                 mask_files(image_set.masks, [source.name for source in sources]))


def stereo_capture(study, spec: RunSpec) -> tuple[Path, StereoCapture]:
    """(folder, capture) of a stereo run's set: a folder set's own, or the files of its
    generated tank set (whose truth.json stands in for the calibration file)."""
    image_set = study.sets[spec.set]
    if spec.synthetic is None:
        return image_set.folder, image_set.stereo
    folder = _synthetic_folder(study, spec)
    passive, active = find_capture(folder)
    return folder, StereoCapture(passive, active, calibration=None)


def stereo_payload(study, run) -> RunPayload:
    folder, capture = stereo_capture(study, run.spec)
    return RunPayload(run_id=run.run_id, cell_id=run.cell_id, replicate=run.replicate,
                      levels=run.levels, spec=run.spec, sources=(str(folder),), camera=(),
                      ground_truth=None, run_dir=str(run_dir(study.output, run.run_id)),
                      cache_dir=str(cache_dir(study.output, run.spec)),
                      stereo=capture.to_dict())


def payload(study, run) -> RunPayload:
    if run.spec.stereo is not None:
        return stereo_payload(study, run)
    sources = spec_images(study, run.spec)
    return RunPayload(run_id=run.run_id, cell_id=run.cell_id, replicate=run.replicate,
                      levels=run.levels, spec=run.spec, sources=tuple(str(p) for p in sources),
                      camera=tuple(set_camera(study, run.spec, sources)),
                      ground_truth=ground_truth(study, run.spec),
                      run_dir=str(run_dir(study.output, run.run_id)),
                      cache_dir=str(cache_dir(study.output, run.spec)),
                      developed_dir=str(developed_dir(study.output, run.spec))
                      if run.spec.raw is not None else None,
                      masks=source_masks(study, run.spec, sources))
