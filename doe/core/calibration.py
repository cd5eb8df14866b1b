"""Camera calibration from views of a board with OpenCV: one camera, or a two-camera rig.

The board is a checkerboard or a ChArUco board (doe.core.calibration_boards finds its corners);
the intrinsics come from cv2.calibrateCameraExtended, a rig's extrinsics from
cv2.stereoCalibrateExtended on the corners both cameras saw in a pair of views (matched by
their ids), whose per-view RMS errors are what the command prints. Only the bookkeeping is
ours: which images gave a board, which corners a pair shares, the outlier rule.
The distortion is OpenCV's (k1, k2, p1, p2, k3) with k3 held at 0 — it is what COLMAP's
OPENCV model holds, and over a dozen views of a small board k3 trades off against the focal
length instead of being measured.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from .calibration_boards import (MIN_CHARUCO_CORNERS, BoardCorners, CalibrationError,
                                 CharucoBoard, Checkerboard)
from .sets import list_images

Board = Checkerboard | CharucoBoard
MIN_VIEWS = 3
MIN_SHARED_CORNERS = MIN_CHARUCO_CORNERS   # corners both cameras saw, for a pair to count
OUTLIER_FACTOR = 3.0      # a view is an outlier above this many times the median view error…
OUTLIER_FLOOR_PX = 0.25   # …and above this: at noise level a 3× ratio says nothing
CHANNELS = {"B": 0, "G": 1, "R": 2}   # OpenCV images are BGR
FLAGS = cv2.CALIB_FIX_K3
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-9)


@dataclass
class Detection:
    """The corners found in one folder: by image name, the ones without a board apart."""

    folder: Path
    image_size: tuple[int, int]
    corners: dict[str, BoardCorners]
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
    # pairs in which both cameras found the board but share fewer than MIN_SHARED_CORNERS
    # corners (a ChArUco board seen in part): left out of the rig's calibration
    unshared: list[str] = field(default_factory=list)

    @property
    def baseline_m(self) -> float:
        return float(np.linalg.norm(self.translation))

    @property
    def outliers(self) -> list[str]:
        return outlier_views({name: max(pair) for name, pair in self.view_errors.items()})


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


def detect_folder(folder: Path, board: Board, channel: str | None = None,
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
        found = board.find(grey)
        if found is None:
            missing.append(name)
        else:
            corners[name] = found
    return Detection(folder=folder, image_size=size, corners=corners, missing=missing)


def calibrate_camera(detection: Detection, board: Board) -> CameraResult:
    names = sorted(detection.corners)
    _enough_views(names, str(detection.folder), board)
    objects = [detection.corners[name].object_points for name in names]
    images = [detection.corners[name].image_points for name in names]
    rms, matrix, distortion, _, _, _, _, errors = cv2.calibrateCameraExtended(
        objects, images, detection.image_size, None, None, flags=FLAGS, criteria=CRITERIA)
    return CameraResult(image_size=detection.image_size, matrix=matrix,
                        distortion=distortion.ravel()[:5], rms_px=float(rms),
                        view_errors=dict(zip(names, map(float, np.ravel(errors)))))


def calibrate_rig(left: Detection, right: Detection, board: Board) -> StereoResult:
    """Each camera on all its own views, then the rig on the corners both saw in a pair of
    views, refining the intrinsics from those starting values (cv2.CALIB_USE_INTRINSIC_GUESS)."""
    if left.image_size != right.image_size:
        raise CalibrationError(f"the images of {left.folder} are {_size(left.image_size)}, "
                               f"those of {right.folder} {_size(right.image_size)}")
    left_camera = calibrate_camera(left, board)
    right_camera = calibrate_camera(right, board)
    pairs, unshared = shared_corners(left, right)
    names = sorted(pairs)
    _enough_views(names, f"both {left.folder} and {right.folder}", board)
    result = cv2.stereoCalibrateExtended(
        [pairs[n][0].object_points for n in names], [pairs[n][0].image_points for n in names],
        [pairs[n][1].image_points for n in names], left_camera.matrix, left_camera.distortion,
        right_camera.matrix, right_camera.distortion, left.image_size, None, None,
        flags=FLAGS | cv2.CALIB_USE_INTRINSIC_GUESS, criteria=CRITERIA)
    rms, matrix_l, dist_l, matrix_r, dist_r, rotation, translation, *_, errors = result
    refined_left = CameraResult(left.image_size, matrix_l, dist_l.ravel()[:5],
                                left_camera.rms_px, left_camera.view_errors)
    refined_right = CameraResult(right.image_size, matrix_r, dist_r.ravel()[:5],
                                 right_camera.rms_px, right_camera.view_errors)
    return StereoResult(left=refined_left, right=refined_right, rotation=rotation,
                        translation=translation.ravel(), rms_px=float(rms),
                        view_errors={n: (float(a), float(b)) for n, (a, b) in zip(names, errors)},
                        unshared=unshared)


def shared_corners(left: Detection, right: Detection):
    """By name of the views both cameras found the board in, the two views cut to the corners
    they share (a partly seen ChArUco board shows different corners to each camera); and the
    names of the pairs that share fewer than MIN_SHARED_CORNERS."""
    pairs, unshared = {}, []
    for name in sorted(set(left.corners) & set(right.corners)):
        pair = left.corners[name].shared_with(right.corners[name])
        if len(pair[0].ids) >= MIN_SHARED_CORNERS:
            pairs[name] = pair
        else:
            unshared.append(name)
    return pairs, unshared


def _enough_views(names: list[str], where: str, board: Board) -> None:
    if len(names) < MIN_VIEWS:
        raise CalibrationError(f"a {board.label} was found in {len(names)} image(s) of "
                               f"{where}; calibration needs at least {MIN_VIEWS}")


def _size(size: tuple[int, int]) -> str:
    return f"{size[0]}x{size[1]}"
