"""The only module that runs pycolmap (4.2.1) for a study run: extract → match → map.

A run is made reproducible by seeding all three places pycolmap draws random numbers (the global
generator, RANSAC in two-view verification, the mapper) and by one thread per stage; a study
gets its parallelism from running many runs at once instead.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pycolmap

from doe.core.atomic import atomic_file
from doe.core.images import image_size
from doe.core.sfm_options import GROUPS, build_options

from .shared_work import Seconds, entry_lock

PAIRING = {
    "exhaustive": pycolmap.match_exhaustive,
    "sequential": pycolmap.match_sequential,
    "spatial": pycolmap.match_spatial,
}


@dataclass(frozen=True)
class Caps:
    """What bounded the run: SIFT detections per image, raw matches per pair, and the size
    (px, longest side) images were extracted at."""

    features: int
    matches: int
    image_size: int


@dataclass
class SfmOutcome:
    models: dict                      # index → pycolmap.Reconstruction
    database: Path
    stage_seconds: dict = field(default_factory=dict)
    stage_cpu_seconds: dict = field(default_factory=dict)
    # (wall, CPU) seconds that reusing another run's features saved, None when it extracted:
    # the run's cost on its own is its elapsed time plus these, so a configuration's measured
    # cost does not depend on the sharing
    saved_seconds: tuple[float, float] | None = None
    caps: Caps | None = None

    @property
    def features_reused(self) -> bool:
        return self.saved_seconds is not None

    def largest(self):
        """The model with the most registered images (None when nothing was reconstructed)."""
        if not self.models:
            return None
        return max(self.models.values(), key=lambda m: (m.num_reg_images(), m.num_points3D()))


@dataclass(frozen=True)
class CameraPrior:
    """One camera for the whole set, in the pixels of the images SfM sees."""

    model: str
    params: tuple[float, ...] | None  # None: let pycolmap guess (focal 1.2 × max side)


def _timed(stages: dict, cpu: dict, name: str, func, *args, **kwargs):
    """Call func, adding its wall and CPU seconds to the stage (a stage may be called twice)."""
    wall, proc = time.perf_counter(), time.process_time()
    result = func(*args, **kwargs)
    stages[name] = stages.get(name, 0.0) + time.perf_counter() - wall
    cpu[name] = cpu.get(name, 0.0) + time.process_time() - proc
    return result


def _options(sfm: dict, group: str, seed: int, num_threads: int = 1):
    options = build_options(GROUPS[group](sfm), sfm.get(group))
    if hasattr(options, "num_threads"):
        options.num_threads = num_threads
    if group == "verification":
        options.ransac.random_seed = seed
    if group == "mapping":
        options.random_seed = seed
        if hasattr(options, "mapper") and hasattr(options.mapper, "random_seed"):
            options.mapper.random_seed = seed
            options.mapper.num_threads = num_threads
    return options


# SIFT detections kept per image when the study does not say (pycolmap's own default is 8192).
# Measured on the real 1280x720 underwater frames: 14 300-14 500 detections per frame (18 700
# keypoints with their second orientations); 8192 kept 9 900 of them (keypoints -31 %), so the
# response measured the cap. 16384 keeps them all; it is also where exhaustive matching on the
# CPU stays affordable (its cost grows with the square of the features). Larger images can
# reach it: the run row's `features_capped` says when they do, and the report warns.
DEFAULT_MAX_FEATURES = 16384
# what features kept for other runs were extracted under (runners.features keys them by it)
EXTRACTION_DEFAULTS = f"prepared-size,max_num_features={DEFAULT_MAX_FEATURES}"


def extraction_options(sfm: dict, seed: int, num_threads: int, largest: int):
    """The extraction options of a run whose largest prepared image is `largest` px wide or
    high: the study's, with the detection cap's default above, and — unless the study sets
    `max_image_size` — extraction at the prepared size. pycolmap's default (-1) silently
    downscales anything over 3200 px, so PYR 0 of a large photograph would be extracted at
    about PYR 1's size and the PYR factor would measure the resize."""
    options = _options(sfm, "extraction", seed, num_threads)
    chosen = sfm.get("extraction") or {}
    if "max_num_features" not in (chosen.get("sift") or {}):
        options.sift.max_num_features = DEFAULT_MAX_FEATURES
    if "max_image_size" not in chosen:
        options.max_image_size = max(int(largest), 1)
    options.use_gpu = False
    return options


def reader_options(camera: CameraPrior, sfm: dict, mask_dir: Path | None = None):
    options = pycolmap.ImageReaderOptions()
    if mask_dir is not None:  # IMAGE.png per image; black pixels give no features
        options.mask_path = str(mask_dir)
    options.camera_model = sfm.get("camera_model", camera.model)
    if camera.params is not None:
        options.camera_params = ",".join(f"{p:.10g}" for p in camera.params)
    return options


def run_sfm(image_dir: Path, work_dir: Path, *, image_names: list[str], camera: CameraPrior,
            sfm: dict, seed: int, camera_groups: list[tuple[list[str], CameraPrior]] | None = None,
            num_threads: int = 1, shared_features: Path | None = None,
            mask_dir: Path | None = None) -> SfmOutcome:
    """Extract SIFT, match, map. Returns every model found (possibly none).

    One camera for all images, or with `camera_groups` one camera per group of image names
    (sets shot with different cameras in one dataset). `num_threads` > 1 suits a single large
    job (the final reconstruction); study runs keep 1 so that they reproduce exactly.
    `shared_features`: a database file other runs with the same images share (runners.features):
    copied in instead of extracting when it exists, kept there after extracting when not.
    `mask_dir`: one mask per image, named as COLMAP reads them (IMAGE_NAME.png).
    """
    pycolmap.set_random_seed(seed)
    database = work_dir / "database.db"
    database.unlink(missing_ok=True)  # a half-written database from a killed run is discarded
    stages, cpu = {}, {}

    largest = max(max(image_size(image_dir / name)) for name in image_names)
    extraction = extraction_options(sfm, seed, num_threads, largest)

    def extract():
        for names, prior in camera_groups or [(image_names, camera)]:
            # each call adds one camera shared by the images it extracts (CameraMode.SINGLE)
            _timed(stages, cpu, "extract", pycolmap.extract_features, database, image_dir,
                   image_names=names, camera_mode=pycolmap.CameraMode.SINGLE,
                   reader_options=reader_options(prior, sfm, mask_dir),
                   extraction_options=extraction,
                   device=pycolmap.Device.cpu)

    reused = None
    if shared_features is None:
        extract()
    else:
        reused = _shared_extraction(shared_features, database, stages, cpu, extract)
    matching = _options(sfm, "matching", seed, num_threads)
    matching.use_gpu = False
    matcher = sfm.get("matcher", "exhaustive")
    _timed(stages, cpu, "match", PAIRING[matcher], database, matching_options=matching,
           pairing_options=_options(sfm, "pairing", seed, num_threads),
           verification_options=_options(sfm, "verification", seed, num_threads),
           device=pycolmap.Device.cpu)
    sparse = work_dir / "sparse_all"
    sparse.mkdir(parents=True, exist_ok=True)
    mapping = _options(sfm, "mapping", seed, num_threads)
    if sfm.get("mapper", "incremental") == "global":
        models = _timed(stages, cpu, "map", pycolmap.global_mapping, database, image_dir, sparse,
                        options=mapping)
    else:
        models = _timed(stages, cpu, "map", pycolmap.incremental_mapping, database, image_dir,
                        sparse, options=mapping)
    return SfmOutcome(models=dict(models or {}), database=database, stage_seconds=stages,
                      stage_cpu_seconds=cpu, saved_seconds=reused,
                      caps=Caps(extraction.sift.max_num_features, matching.max_num_matches,
                                extraction.max_image_size))


def _shared_extraction(shared: Path, database: Path, stages: dict, cpu: dict, extract):
    """Features of a key shared between runs, extracted once even by runs that start together.

    The first user takes the key's lock, extracts and keeps a copy; a user that comes while it
    extracts waits on the lock and then copies (extraction is the smaller part of a run, and
    `runners.features.sharing_order` starts second users late, so the wait is rare and short).
    Returns the (wall, CPU) seconds reuse saved this run, waiting counted against it, or None
    when this run extracted.
    """
    before = Seconds.now()
    with entry_lock(shared.with_name(shared.name + ".lock"), wait=True):
        waited = Seconds.now() - before
        reused = _reuse_features(shared, database, stages, cpu)
        if reused is None:
            extract()
            _keep_features(database, shared, stages, cpu)
            return None
    return reused[0] - waited.wall, reused[1] - waited.cpu


def _keep_features(database: Path, shared: Path, stages: dict, cpu: dict) -> None:
    """Copy the just-extracted database to `shared`, with the extraction's times beside it."""
    times = {"extract_s": stages["extract"], "extract_cpu_s": cpu["extract"]}
    with atomic_file(shared.with_suffix(".json")) as temp:  # first: the .db marks it complete
        temp.write_text(json.dumps(times))
    with atomic_file(shared) as temp:
        shutil.copyfile(database, temp)


def _reuse_features(shared: Path | None, database: Path, stages: dict, cpu: dict):
    """Copy kept features into `database`; (wall, CPU) seconds saved, or None when none kept.

    The run's extract stage reports the seconds the extraction took when it was done.
    """
    if shared is None or not shared.exists():
        return None
    try:
        times = json.loads(shared.with_suffix(".json").read_text())
        wall, proc = time.perf_counter(), time.process_time()
        shutil.copyfile(shared, database)
        copied_wall, copied_cpu = time.perf_counter() - wall, time.process_time() - proc
    except (OSError, ValueError):  # deleted meanwhile, or unreadable: extract instead
        database.unlink(missing_ok=True)
        return None
    stages["extract"], cpu["extract"] = times["extract_s"], times["extract_cpu_s"]
    return times["extract_s"] - copied_wall, times["extract_cpu_s"] - copied_cpu


def capped_shares(database: Path, caps: Caps) -> dict:
    """The share of images whose SIFT detections reached the cap, and of matched pairs whose
    raw matches reached theirs. A detection with two orientations is stored as two keypoints
    at one location, so detections are counted as distinct keypoint locations; pycolmap keeps
    whole scale levels until the cap is reached, so a capped image holds at least that many."""
    db = pycolmap.Database.open(database)
    try:
        images = db.read_all_images()
        detections = [len(np.unique(db.read_keypoints(image.image_id)[:, :2], axis=0))
                      for image in images]
        _, matches = db.read_all_matches()  # (pair ids, one (n, 2) array per pair)
        counts = [len(pair) for pair in matches]
    finally:
        db.close()
    return {"features_capped": _share(detections, caps.features),
            "matches_capped": _share(counts, caps.matches),
            "extraction_max_image_size": caps.image_size}


def _share(counts: list[int], cap: int) -> float:
    return float(np.mean([n >= cap for n in counts])) if counts else 0.0


def database_counts(database: Path) -> dict:
    """Keypoints, matches and verified pairs as stored in the run's database."""
    db = pycolmap.Database.open(database)
    try:
        return {"num_images_db": db.num_images(), "total_keypoints": db.num_keypoints(),
                "num_matches": db.num_matches(), "num_inlier_matches": db.num_inlier_matches(),
                "num_matched_pairs": db.num_matched_image_pairs(),
                "num_verified_pairs": db.num_verified_image_pairs()}
    finally:
        db.close()


def read_camera(model_dir: Path):
    """(model name, width, height, params) of the first camera of a COLMAP model folder."""
    reconstruction = pycolmap.Reconstruction(model_dir)
    camera = next(iter(reconstruction.cameras.values()))
    return camera.model.name, camera.width, camera.height, tuple(camera.params)


def exif_camera(image_path: Path):
    """(model, width, height, params) guessed by pycolmap from an original image's EXIF."""
    camera = pycolmap.infer_camera_from_image(image_path)
    return camera.model.name, camera.width, camera.height, tuple(camera.params), \
        camera.has_prior_focal_length


def load_model(path: Path):
    return pycolmap.Reconstruction(path)


def cam_from_world_poses(reconstruction) -> dict:
    """image name → (rotation matrix 3×3, camera centre 3) for registered images."""
    import numpy as np

    poses = {}
    for image in reconstruction.images.values():
        if not image.has_pose:
            continue
        pose = image.cam_from_world()
        rotation = np.asarray(pose.rotation.matrix())
        centre = -rotation.T @ np.asarray(pose.translation)
        poses[image.name] = (rotation, centre)
    return poses
