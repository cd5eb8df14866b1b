"""One stereo run: a rig's capture → the TECH level's technique → a cleaned cloud → a result row.

The capture is read as the payload lists it (doe.core.stereo_sets.StereoCapture): the passive
pair for a passive technique, each camera's pattern sequence for an active one. The rig comes
from the set's calibration file, or for a synthetic tank set from its truth.json (the true
rig: what a perfect calibration in the set's medium gives). The responses (stereo.responses)
are measured against the true surface of a tank set (a folder holding a tank's truth.json, as
`doe synth --preset tank_*` writes, is measured against it too); a folder without one has no
reference surface, so its errors are missing, and its density and coverage count the pixels of
its mask (all the left image without one). The kept cloud is written as cloud.ply: what
`doe reconstruct` meshes.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from doe.core.images import read_image
from doe.core.stereo_sets import StereoCapture
from stereo.graycode import FIRST_BIT_FRAME
from stereo.responses import FITS, measured
from stereo.rig import StereoCalibration, rectify
from stereo.techniques import TECHNIQUES

from .payload import RunPayload
from .shared_work import COST_BASIS, Seconds

CLOUD_FILE = "cloud.ply"


def failed_stereo_columns() -> dict:
    """What a failed stereo run scores: no points, no coverage (the rest stays missing)."""
    return {"points_per_100px": 0.0, "coverage_pct": 0.0, "points": 0, "kept": 0}


def execute_stereo(payload: RunPayload, base: dict) -> dict:
    """The result row of a stereo run (`base`: the columns every row has)."""
    own_start, started_at = Seconds.now(), time.time()
    spec, folder = payload.spec, Path(payload.sources[0])
    capture = StereoCapture.from_dict(payload.stereo)
    truth = _truth(folder, capture)
    calibration = _calibration(capture, truth, (spec.synthetic or {}).get("calibration"))
    technique = TECHNIQUES[spec.stereo.name]
    params = technique.parameters(spec.stereo.params, channel=spec.channel, level=spec.pyramid)
    left, right = _images(capture, technique.needs)
    columns = truth["projector_columns"] if truth else _columns(len(left))
    rect = rectify(calibration)
    matched = Seconds.now()
    points = technique.run(left, right, rect, columns, params)
    match_time = Seconds.now() - matched
    mask = _object_mask(folder, capture, truth, calibration.size)
    surface = _surface(truth)
    sample = capture.sample or (truth["object"]["name"] if truth else None)
    sample = sample if sample in FITS else None
    responses, kept = measured(points, surface, mask, calibration.K1, sample=sample,
                               distortion=calibration.D1)
    _write_cloud(Path(payload.run_dir) / CLOUD_FILE, kept)
    own = Seconds.now() - own_start
    read = 2 if technique.needs == "passive" else 2 * len(capture.active[0])
    return {**base, "num_images": read, "status": "ok", "error": "", **responses.as_dict(),
            "width": int(calibration.size[0]), "height": int(calibration.size[1]),
            "match_s": match_time.wall, "match_cpu_s": match_time.cpu,
            "elapsed_s": own.wall, "elapsed_cpu_s": own.cpu, "wall_time_s": own.wall,
            "cpu_time_s": own.cpu, "cost_basis": COST_BASIS,
            "started_at": started_at, "finished_at": time.time()}


def _truth(folder: Path, capture: StereoCapture) -> dict | None:
    """A tank's truth: a synthetic set's own, or the one a folder set found beside its images
    (and fingerprinted)."""
    path = folder / "truth.json"
    known = capture.calibration is None or str(path) in capture.truth
    return json.loads(path.read_text()) if known and path.is_file() else None


def _calibration(capture: StereoCapture, truth: dict | None,
                 made_in: str | None) -> StereoCalibration:
    """The set's calibration file; a tank set's true rig in its medium, or in air when the
    set says it was calibrated there (`calibration: air`, scenes.tank_source)."""
    if capture.calibration is not None:
        return StereoCalibration.from_file(capture.calibration)
    if made_in == "air":
        from dataclasses import replace

        from scenes.tank import rig_of
        from scenes.tank_files import tank_spec_from_truth

        rig = rig_of(replace(tank_spec_from_truth(truth), clay_mg_l=None))
        devices = {side: {"K": d.K, "R": d.R, "t": d.t, "size": d.size}
                   for side, d in (("left", rig.left), ("right", rig.right))}
    else:
        devices = truth["devices"]
    left, right = devices["left"], devices["right"]
    # the left camera is the rig's origin, so the right camera's pose is the rig's R, T
    return StereoCalibration(np.array(left["K"]), np.zeros(5), np.array(right["K"]),
                             np.zeros(5), np.array(right["R"]), np.array(right["t"]),
                             tuple(left["size"]))


def _images(capture: StereoCapture, needs: str):
    """(left, right): the passive pair's images, or the two active sequences (lists)."""
    if needs == "passive":
        return _bgr(capture.passive[0]), _bgr(capture.passive[1])
    return tuple([_bgr(path) for path in frames] for frames in capture.active)


def _bgr(path) -> np.ndarray:
    """The stereo techniques take OpenCV's channel order (stereo.images)."""
    return read_image(path)[..., ::-1]


def _columns(frames: int) -> int:
    """The projector's columns a folder set's gray-code sequence codes: frame_count(2^bits)
    frames (white, black, then each bit and its inverse; the set's checks made it even)."""
    return 2 ** ((frames - FIRST_BIT_FRAME) // 2)


def _object_mask(folder: Path, capture: StereoCapture, truth, size) -> np.ndarray:
    """The set's own mask, else a tank set's true one, else every pixel."""
    if capture.mask is not None:
        return read_image(capture.mask)[..., 0] > 127
    if truth is not None:
        return np.isfinite(np.load(folder / "depth_left.npy"))
    return np.ones(size[::-1], bool)


def _surface(truth: dict | None):
    """The tank object's exact surface, rebuilt from the spec its truth.json holds (nothing is
    rendered), or None for a folder set."""
    if truth is None:
        return None
    from scenes.tank import tank_surface
    from scenes.tank_files import tank_spec_from_truth

    return tank_surface(tank_spec_from_truth(truth), painted=False)


def _write_cloud(path: Path, points: np.ndarray) -> None:
    """cloud.ply of the kept points; none when there are none (Open3D writes no empty cloud,
    and the final model reads a missing cloud as an empty one)."""
    import open3d as o3d

    if len(points) == 0:
        return
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, float)))
    o3d.io.write_point_cloud(str(path), cloud)
