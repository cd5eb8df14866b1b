"""The calibration file `doe calibrate` writes and a set's `camera: {calibration: FILE}` reads.

YAML (a JSON file reads too), in OpenCV's conventions — pixel centres at integer coordinates,
distortion (k1, k2, p1, p2, k3), X_right = R · X_left + T in metres:

    format: sfm-doe-calibration/1
    board: {inner_corners: [9, 6], square_m: 0.008}
                                    # a ChArUco board: {type: charuco, squares: [5, 7],
                                    #   square_m: 0.03, marker_m: 0.022, dictionary: DICT_4X4_50}
    channel: G                      # or null: the luminance
    cameras:
      camera:                       # a rig has `left` and `right`
        image_size: [640, 480]
        camera_matrix: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]
        distortion: [k1, k2, p1, p2, k3]
        rms_px: 0.07
        view_errors_px: {view_00.png: 0.06, …}
        outliers: []
    stereo: {R: …, T: […], baseline_m: 0.06, rms_px: …, view_errors_px: {name: [l, r]}}

A camera prior from it is in COLMAP's conventions instead: COLMAP puts the origin at the
corner of the first pixel, so the principal point moves by half a pixel.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from .atomic import write_bytes_atomic
from .errors import DoeError

FORMAT = "sfm-doe-calibration/1"
# how many of OpenCV's (k1, k2, p1, p2) each COLMAP model holds, after its focal length(s)
# and principal point; the models with one focal length take the mean of fx and fy
MODEL_DISTORTION = {"SIMPLE_PINHOLE": 0, "SIMPLE_RADIAL": 1, "RADIAL": 2, "PINHOLE": 0,
                    "OPENCV": 4}
ONE_FOCAL = ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL")
CALIBRATED_MODELS = tuple(MODEL_DISTORTION)


class CalibrationFileError(DoeError):
    """A calibration file that cannot be used; the message names the file and the key."""


def calibration_record(result, board, channel: str | None) -> dict:
    """The file's content for a CameraResult or a StereoResult (doe.core.calibration) on a
    board of doe.core.calibration_boards."""
    record = {"format": FORMAT, "board": board.record(), "channel": channel}
    if hasattr(result, "baseline_m"):
        record["cameras"] = {"left": _camera_record(result.left),
                             "right": _camera_record(result.right)}
        record["stereo"] = {"R": _rounded(result.rotation), "T": _rounded(result.translation),
                            "baseline_m": _rounded(result.baseline_m),
                            "rms_px": _rounded(result.rms_px),
                            "view_errors_px": {n: _rounded(list(e))
                                               for n, e in result.view_errors.items()},
                            "outliers": result.outliers}
    else:
        record["cameras"] = {"camera": _camera_record(result)}
    return record


def write_calibration(path: Path, record: dict) -> Path:
    """Write the record as YAML, atomically: the file is there complete or not at all."""
    path = Path(path)
    if path.is_dir():
        raise CalibrationFileError(f"--out {path} is a folder; name the file to write")
    yaml = YAML(typ="safe")
    yaml.default_flow_style = None   # short lists on one line, mappings as blocks
    yaml.width = 4096                # a matrix row or a view's error is one line
    yaml.representer.sort_base_mapping_type_on_output = False   # format: first, as written
    text = io.StringIO()
    yaml.dump(record, text)
    return write_bytes_atomic(path, text.getvalue().encode())


def read_camera_calibration(path: Path, camera: str | None = None) -> dict:
    """{'image_size': (w, h), 'matrix': 3×3, 'distortion': 5} of one camera of the file: its
    only one, or a rig's left camera unless `camera` names the other."""
    path = Path(path)
    return _camera_of(path, _load(path), camera)


def read_rig_calibration(path: Path) -> tuple[dict, dict, np.ndarray, np.ndarray]:
    """(left camera, right camera, R, T) of a rig's file, read once: each camera as
    read_camera_calibration gives it, X_right = R · X_left + T in metres."""
    path = Path(path)
    data = _load(path)
    return (_camera_of(path, data, "left"), _camera_of(path, data, "right"),
            *_extrinsics(path, data))


def _camera_of(path: Path, data: dict, camera: str | None) -> dict:
    cameras = data.get("cameras")
    if not isinstance(cameras, dict) or not cameras:
        raise CalibrationFileError(f"{path}: cameras: missing")
    name = camera or ("left" if "left" in cameras else next(iter(cameras)))
    if name not in cameras:
        raise CalibrationFileError(f"{path}: no camera {name!r} (it has {', '.join(cameras)})")
    return _parse_camera(path, f"cameras.{name}", cameras[name])


def _extrinsics(path: Path, data: dict) -> tuple[np.ndarray, np.ndarray]:
    """(R 3×3, T 3) of a rig's file: X_right = R · X_left + T, metres."""
    stereo = data.get("stereo")
    if not isinstance(stereo, dict):
        raise CalibrationFileError(f"{path}: stereo: missing (not a rig's calibration; "
                                   f"doe calibrate --stereo LEFT RIGHT writes one)")
    try:
        rotation = np.array(stereo["R"], dtype=float)
        translation = np.array(stereo["T"], dtype=float).ravel()
    except (KeyError, TypeError, ValueError) as error:
        missing = error.args[0] if isinstance(error, KeyError) else "R and T"
        raise CalibrationFileError(f"{path}: stereo.{missing}: missing or not numbers") from None
    if rotation.shape != (3, 3) or translation.shape != (3,):
        raise CalibrationFileError(f"{path}: stereo: R must be 3×3 and T hold 3 numbers")
    return rotation, translation


def _load(path: Path) -> dict:
    if not path.is_file():
        raise CalibrationFileError(f"no calibration file {path}")
    try:
        data = YAML(typ="safe").load(path.read_text())
    except (YAMLError, UnicodeDecodeError) as error:
        first = str(error).strip().splitlines()[0]
        raise CalibrationFileError(f"{path}: not a YAML or JSON file ({first})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CalibrationFileError(f"{path}: not a calibration file written by doe calibrate "
                                   f"(format: {FORMAT})")
    return data


def camera_prior(calibration: dict, model: str) -> dict:
    """A study's camera prior (model, focal_length_px, principal_point, and `params`: the
    model's full parameter list at the calibrated size, COLMAP's order) from a calibration,
    for a model of CALIBRATED_MODELS."""
    matrix = calibration["matrix"]
    fx, fy = float(matrix[0, 0]), float(matrix[1, 1])
    cx, cy = float(matrix[0, 2]) + 0.5, float(matrix[1, 2]) + 0.5   # OpenCV → COLMAP origin
    focals = [(fx + fy) / 2] if model in ONE_FOCAL else [fx, fy]
    distortion = [float(k) for k in calibration["distortion"][:MODEL_DISTORTION[model]]]
    return {"model": model, "focal_length_px": focals[0], "principal_point": [cx, cy],
            "params": focals + [cx, cy] + distortion,
            "image_size": list(calibration["image_size"])}


def _parse_camera(path: Path, key: str, entry) -> dict:
    try:
        size = tuple(int(v) for v in entry["image_size"])
        matrix = np.array(entry["camera_matrix"], dtype=float)
        distortion = np.array(entry["distortion"], dtype=float).ravel()
    except (KeyError, TypeError, ValueError) as error:
        missing = error.args[0] if isinstance(error, KeyError) else None
        detail = f"{missing}: missing" if missing else "image_size, camera_matrix and " \
                                                       "distortion must be numbers"
        raise CalibrationFileError(f"{path}: {key}: {detail}") from None
    if len(size) != 2 or min(size) <= 0:
        raise CalibrationFileError(f"{path}: {key}.image_size: give [width, height]")
    if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)) or min(matrix[0, 0],
                                                                         matrix[1, 1]) <= 0:
        raise CalibrationFileError(f"{path}: {key}.camera_matrix: a 3×3 matrix with positive "
                                   f"focal lengths")
    if len(distortion) < 4 or not np.all(np.isfinite(distortion)):
        raise CalibrationFileError(f"{path}: {key}.distortion: (k1, k2, p1, p2[, k3]) numbers")
    return {"image_size": size, "matrix": matrix, "distortion": distortion}


def _camera_record(camera) -> dict:
    return {"image_size": list(camera.image_size), "camera_matrix": _rounded(camera.matrix),
            "distortion": _rounded(camera.distortion), "rms_px": _rounded(camera.rms_px),
            "view_errors_px": {n: _rounded(e) for n, e in camera.view_errors.items()},
            "outliers": camera.outliers}


def _rounded(value):
    """Plain floats with 10 significant digits (far below any calibration's uncertainty)."""
    array = np.asarray(value, dtype=float)
    rounded = [float(f"{v:.10g}") for v in array.ravel()]
    return rounded[0] if array.ndim == 0 else np.reshape(rounded, array.shape).tolist()
