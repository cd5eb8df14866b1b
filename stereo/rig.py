"""A calibrated stereo pair, its rectification, and triangulation into the rig frame.

Conventions are OpenCV's: pixel centres at integer coordinates, X_right = R · X_left + T in
metres. The rig frame is the left camera's, so a point cloud from either technique needs no
alignment to a reference given in that frame. Rectification is cv2.stereoRectify: both images
are turned so that epipolar lines are rows. Not with CALIB_ZERO_DISPARITY, and with OpenCV's
default scaling (alpha -1): for a converging rig (36° between the axes) zero disparity at
infinity pushes the object off the images and OpenCV's cropping (alpha 0 or 1) gave focal
lengths 40 times too long or half too short; without it each image keeps its own principal
point, so disparity is f·B/Z + (cx_left - cx_right) (disparity_at). The principal points are
then moved (a shift of each rectified image, nothing else) so that the point where the two
optical axes pass closest (`working_point`) is at the centre of both rectified images: the
object sits in the middle of both, with disparity 0 at the working distance, which keeps a
disparity search about it inside the images. `scale` enlarges the rectified images, since a
converging rig's rectification squeezes part of each image.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np


@dataclass(frozen=True)
class StereoCalibration:
    """Intrinsics K, distortion D of each camera, R and T, and the image size (w, h)."""

    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    size: tuple[int, int]

    @classmethod
    def from_file(cls, path) -> "StereoCalibration":
        """From a rig's calibration file as `doe calibrate --stereo` writes it."""
        from doe.core.calibration_file import read_rig_calibration

        left, right, rotation, translation = read_rig_calibration(Path(path))
        return cls(left["matrix"], left["distortion"], right["matrix"], right["distortion"],
                   rotation, translation, tuple(left["image_size"]))


@dataclass(frozen=True)
class Rectification:
    R1: np.ndarray          # left camera → rectified left
    R2: np.ndarray
    P1: np.ndarray          # rectified projections, 3×4
    P2: np.ndarray
    size: tuple[int, int]   # of the rectified images
    maps: tuple             # (left x, left y, right x, right y) for cv2.remap

    @property
    def focal_px(self) -> float:
        return float(self.P1[0, 0])

    @property
    def baseline_px(self) -> float:
        """f·B in rectified pixels."""
        return float(-self.P2[0, 3])

    def disparity_at(self, depth_m):
        """x_left - x_right of a point at rectified depth `depth_m`."""
        return self.baseline_px / np.asarray(depth_m) + float(self.P1[0, 2] - self.P2[0, 2])


def rectify(calibration: StereoCalibration, scale: float = 1.25) -> Rectification:
    if scale <= 0:
        raise ValueError(f"scale: {scale!r} must be positive")
    size = (int(round(calibration.size[0] * scale)), int(round(calibration.size[1] * scale)))
    R1, R2, P1, P2, *_ = cv2.stereoRectify(
        calibration.K1, calibration.D1, calibration.K2, calibration.D2, calibration.size,
        calibration.R, np.reshape(calibration.T, (3, 1)), flags=0, alpha=-1,
        newImageSize=size)
    if abs(P2[1, 3]) > abs(P2[0, 3]):
        raise ValueError("calibration: the cameras are one above the other; rectification "
                         "here needs them side by side (left, right)")
    P1, P2 = _centred(P1, P2, R1 @ working_point(calibration), size)
    maps = []
    for K, D, rotation, projection in ((calibration.K1, calibration.D1, R1, P1),
                                       (calibration.K2, calibration.D2, R2, P2)):
        maps += cv2.initUndistortRectifyMap(K, D, rotation, projection, size, cv2.CV_32FC1)
    return Rectification(R1, R2, P1, P2, size, tuple(maps))


def working_point(calibration: StereoCalibration, fallback_m: float = 1.0) -> np.ndarray:
    """The midpoint of the shortest segment between the two optical axes (left frame); for
    parallel axes, the point `fallback_m` ahead midway between the cameras."""
    right_centre = -calibration.R.T @ np.ravel(calibration.T)
    left_axis, right_axis = np.array([0.0, 0.0, 1.0]), calibration.R.T @ np.array([0, 0, 1.0])
    # closest points s·a and c + u·b: solve the 2×2 normal equations
    a, b = left_axis, right_axis
    matrix = np.array([[a @ a, -a @ b], [a @ b, -b @ b]])
    if abs(np.linalg.det(matrix)) < 1e-9:
        return right_centre / 2 + fallback_m * a
    s, u = np.linalg.solve(matrix, [a @ right_centre, b @ right_centre])
    return (s * a + right_centre + u * b) / 2


def _centred(P1, P2, point, size):
    """P1, P2 with principal points that put `point` (rectified left frame) mid-image."""
    P1, P2 = P1.copy(), P2.copy()
    width, height = size
    x, y, z = point
    focal = P1[0, 0]
    P1[0, 2] = (width - 1) / 2 - focal * x / z
    P2[0, 2] = (width - 1) / 2 - (focal * x + P2[0, 3]) / z
    P1[1, 2] = P2[1, 2] = (height - 1) / 2 - focal * y / z
    return P1, P2


def remap_pair(rect: Rectification, left: np.ndarray, right: np.ndarray):
    """The two images (grey or colour) resampled into the rectified frame (bilinear)."""
    mlx, mly, mrx, mry = rect.maps
    return (cv2.remap(left, mlx, mly, cv2.INTER_LINEAR),
            cv2.remap(right, mrx, mry, cv2.INTER_LINEAR))


def triangulate(rect: Rectification, left_xy: np.ndarray, right_xy: np.ndarray) -> np.ndarray:
    """Rig-frame points (N, 3) from matched rectified pixel positions (N, 2) each.

    On a rectified pair a match is a row y and the columns x_l, x_r, and its point follows in
    closed form from the disparity: OpenCV's disparity-to-depth matrix Q applied by
    cv2.perspectiveTransform, which equals cv2.triangulatePoints on the same projections
    (tests/stereo/test_rig.py) but costs 0.01 s instead of 0.56 s for 38 000 points: that
    one solves an SVD per point. The right row is not used: it is the left's."""
    if len(left_xy) == 0:
        return np.zeros((0, 3))
    left_xy, right_xy = np.asarray(left_xy, float), np.asarray(right_xy, float)
    disparity = left_xy[:, 0] - right_xy[:, 0]
    triples = np.c_[left_xy, disparity].reshape(-1, 1, 3)
    rectified = cv2.perspectiveTransform(triples, disparity_to_depth(rect)).reshape(-1, 3)
    return rectified @ rect.R1          # R1ᵀ · X, back from the rectified to the left frame


def disparity_to_depth(rect: Rectification) -> np.ndarray:
    """Q (4×4): (x, y, d, 1) → homogeneous rectified point, for our principal points."""
    focal, cx1, cy = rect.P1[0, 0], rect.P1[0, 2], rect.P1[1, 2]
    tx = rect.P2[0, 3] / focal                      # -baseline
    return np.array([[1, 0, 0, -cx1], [0, 1, 0, -cy], [0, 0, 0, focal],
                     [0, 0, -1 / tx, (cx1 - rect.P2[0, 2]) / tx]])
