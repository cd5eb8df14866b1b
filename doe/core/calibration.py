"""Camera calibration from checkerboard views with OpenCV: one camera, or a two-camera rig.

The corners are found by cv2.findChessboardCorners and refined by cv2.cornerSubPix; the
intrinsics come from cv2.calibrateCameraExtended, a rig's extrinsics from
cv2.stereoCalibrateExtended, whose per-view RMS errors are what the command prints. Only the
bookkeeping is ours: which images gave a board, parsing `9x6` and `8mm`, the outlier rule.
The distortion is OpenCV's (k1, k2, p1, p2, k3) with k3 held at 0 — it is what COLMAP's
OPENCV model holds, and over a dozen views of a small board k3 trades off against the focal
length instead of being measured.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .errors import DoeError
from .sets import list_images

MIN_VIEWS = 3
OUTLIER_FACTOR = 3.0      # a view is an outlier above this many times the median view error…
OUTLIER_FLOOR_PX = 0.25   # …and above this: at noise level a 3× ratio says nothing
CHANNELS = {"B": 0, "G": 1, "R": 2}   # OpenCV images are BGR
FLAGS = cv2.CALIB_FIX_K3
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-9)
LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


class CalibrationError(DoeError):
    """Bad calibration input: the message names the folder, file or option."""


@dataclass(frozen=True)
class BoardSpec:
    inner_corners: tuple[int, int]   # (columns, rows) of inner corners, OpenCV's pattern size
    square_m: float

    def object_points(self) -> np.ndarray:
        cols, rows = self.inner_corners
        grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * self.square_m
        return np.hstack([grid, np.zeros((len(grid), 1))]).astype(np.float32)


@dataclass
class Detection:
    """The corners found in one folder: by image name, the ones without a board apart."""

    folder: Path
    image_size: tuple[int, int]
    corners: dict[str, np.ndarray]
    missing: list[str] = field(default_factory=list)


@dataclass
class CameraResult:
    image_size: tuple[int, int]
    matrix: np.ndarray
    distortion: np.ndarray
    rms_px: float
    view_errors: dict[str, float]

    @property
    def outliers(self) -> list[str]:
        return outlier_views(self.view_errors)


@dataclass
class StereoResult:
    left: CameraResult
    right: CameraResult
    rotation: np.ndarray
    translation: np.ndarray
    rms_px: float
    view_errors: dict[str, tuple[float, float]]

    @property
    def baseline_m(self) -> float:
        return float(np.linalg.norm(self.translation))

    @property
    def outliers(self) -> list[str]:
        return outlier_views({name: max(pair) for name, pair in self.view_errors.items()})


def parse_board(text: str) -> tuple[int, int]:
    """'9x6' → (9, 6): inner corners per row and per column."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", str(text))
    if not match or min(int(match[1]), int(match[2])) < 2:
        raise CalibrationError(f"--board {text!r}: give the inner corners as COLSxROWS, e.g. 9x6")
    return int(match[1]), int(match[2])


def parse_length(text: str) -> float:
    """'8mm', '0.8cm', '0.008m' → metres."""
    match = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*(mm|cm|m)\s*", str(text))
    if not match or float(match[1]) <= 0:
        raise CalibrationError(f"--square {text!r}: give a length with its unit, e.g. 8mm, "
                               f"2.5cm or 0.025m")
    return float(match[1]) * LENGTH_UNITS[match[2]]


def outlier_views(errors: dict[str, float]) -> list[str]:
    """Views whose error is over OUTLIER_FACTOR × the median and over OUTLIER_FLOOR_PX."""
    if not errors:
        return []
    limit = max(OUTLIER_FACTOR * float(np.median(list(errors.values()))), OUTLIER_FLOOR_PX)
    return [name for name, error in errors.items() if error > limit]


def read_view(path: Path, channel: str | None) -> np.ndarray:
    """One 8-bit grey image to find corners in: one colour channel, or the luminance."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise CalibrationError(f"cannot read image {path}")
    if channel:
        return image[..., CHANNELS[channel.upper()]]
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)


def find_corners(grey: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """The board's inner corners to sub-pixel accuracy (N×1×2 float32), or None."""
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(grey, pattern, flags=flags)
    if not found:
        return None
    # cornerSubPix's window must stay inside the squares next to a corner: take a third of the
    # smallest corner spacing (the board's squares as seen), between 2 and 11 pixels
    spacing = np.linalg.norm(np.diff(corners.reshape(pattern[1], pattern[0], 2), axis=1), axis=-1)
    half = int(np.clip(spacing.min() / 3, 2, 11))
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    return cv2.cornerSubPix(grey, corners, (half, half), (-1, -1), criteria)


def detect_folder(folder: Path, pattern: tuple[int, int], channel: str | None = None,
                  names: list[str] | None = None) -> Detection:
    """Corners of every image of a folder (or of `names` in it); all must have one size."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CalibrationError(f"no such folder: {folder}")
    names = list_images(folder) if names is None else names
    if not names:
        raise CalibrationError(f"no images (.jpg, .png, .tif) in {folder}")
    size, corners, missing = None, {}, []
    for name in names:
        grey = read_view(folder / name, channel)
        here = (grey.shape[1], grey.shape[0])
        if size is not None and here != size:
            raise CalibrationError(f"{folder / name} is {here[0]}x{here[1]}, the other images "
                                   f"of {folder} {size[0]}x{size[1]}: one camera has one size")
        size = here
        found = find_corners(grey, pattern)
        if found is None:
            missing.append(name)
        else:
            corners[name] = found
    return Detection(folder=folder, image_size=size, corners=corners, missing=missing)


def calibrate_camera(detection: Detection, board: BoardSpec) -> CameraResult:
    names = sorted(detection.corners)
    _enough_views(names, str(detection.folder), board)
    objects = [board.object_points()] * len(names)
    images = [detection.corners[name] for name in names]
    rms, matrix, distortion, _, _, _, _, errors = cv2.calibrateCameraExtended(
        objects, images, detection.image_size, None, None, flags=FLAGS, criteria=CRITERIA)
    return CameraResult(image_size=detection.image_size, matrix=matrix,
                        distortion=distortion.ravel()[:5], rms_px=float(rms),
                        view_errors=dict(zip(names, map(float, np.ravel(errors)))))


def calibrate_rig(left: Detection, right: Detection, board: BoardSpec) -> StereoResult:
    """Each camera on all its own views, then the rig on the views both saw, refining the
    intrinsics from those starting values (cv2.CALIB_USE_INTRINSIC_GUESS)."""
    if left.image_size != right.image_size:
        raise CalibrationError(f"the images of {left.folder} are {_size(left.image_size)}, "
                               f"those of {right.folder} {_size(right.image_size)}")
    left_camera = calibrate_camera(left, board)
    right_camera = calibrate_camera(right, board)
    names = sorted(set(left.corners) & set(right.corners))
    _enough_views(names, f"both {left.folder} and {right.folder}", board)
    result = cv2.stereoCalibrateExtended(
        [board.object_points()] * len(names), [left.corners[n] for n in names],
        [right.corners[n] for n in names], left_camera.matrix, left_camera.distortion,
        right_camera.matrix, right_camera.distortion, left.image_size, None, None,
        flags=FLAGS | cv2.CALIB_USE_INTRINSIC_GUESS, criteria=CRITERIA)
    rms, matrix_l, dist_l, matrix_r, dist_r, rotation, translation, *_, errors = result
    refined_left = CameraResult(left.image_size, matrix_l, dist_l.ravel()[:5],
                                left_camera.rms_px, left_camera.view_errors)
    refined_right = CameraResult(right.image_size, matrix_r, dist_r.ravel()[:5],
                                 right_camera.rms_px, right_camera.view_errors)
    return StereoResult(left=refined_left, right=refined_right, rotation=rotation,
                        translation=translation.ravel(), rms_px=float(rms),
                        view_errors={n: (float(a), float(b)) for n, (a, b) in zip(names, errors)})


def _enough_views(names: list[str], where: str, board: BoardSpec) -> None:
    if len(names) < MIN_VIEWS:
        cols, rows = board.inner_corners
        raise CalibrationError(f"a {cols}x{rows} checkerboard was found in {len(names)} "
                               f"image(s) of {where}; calibration needs at least {MIN_VIEWS}")


def _size(size: tuple[int, int]) -> str:
    return f"{size[0]}x{size[1]}"
