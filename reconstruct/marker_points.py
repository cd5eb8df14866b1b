"""Marker and ChArUco board corners in the sparse model: each corner triangulated from every
image that sees it.

pycolmap's `estimate_triangulation` (LO-RANSAC over the multi-view DLT) gives the point and its
inliers, so one misplaced corner (a marker half in shadow, a blurred frame) does not pull it;
the point is then refined by least squares on the inliers' reprojection error, the quantity
the detector's sub-pixel corners are accurate in. A corner seen in one image only has no depth
and is left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pycolmap
from scipy.optimize import least_squares

MAX_REPROJECTION_PX = 2.0      # RANSAC inlier threshold: sub-pixel corners, a little slack
MIN_ANGLE_DEG = 1.0            # rays closer than this give a depth that is mostly noise


@dataclass(frozen=True)
class Corner:
    """A triangulated corner: world point, the images it was seen in (inliers), and the RMS
    reprojection error (px) of those views."""

    xyz: np.ndarray
    images: tuple[str, ...]
    rms_px: float


def _residuals(xyz, poses, cameras, pixels) -> np.ndarray:
    out = []
    for pose, camera, pixel in zip(poses, cameras, pixels):
        cam = pose[:, :3] @ xyz + pose[:, 3]
        out.append(camera.img_from_cam(cam[None])[0] - pixel if cam[2] > 0 else [1e3, 1e3])
    return np.concatenate(out)


def refine(xyz: np.ndarray, poses, cameras, pixels) -> tuple[np.ndarray, float]:
    """Least-squares point (Levenberg-Marquardt over 3 unknowns) and its RMS residual (px)."""
    fit = least_squares(_residuals, xyz, args=(poses, cameras, pixels), method="lm")
    return fit.x, float(np.sqrt(np.mean(fit.fun ** 2)))


def _options():
    options = pycolmap.EstimateTriangulationOptions()
    options.residual_type = pycolmap.TriangulationResidualType.REPROJECTION_ERROR
    options.ransac.max_error = MAX_REPROJECTION_PX
    options.ransac.random_seed = 0          # the same model gives the same corners
    options.min_tri_angle = np.radians(MIN_ANGLE_DEG)
    return options


def triangulate_corner(model, views: list[tuple[str, np.ndarray]]) -> Corner | None:
    """The corner seen at pixel (2,) in each (image name, pixel) view; None when fewer than two
    registered views agree."""
    by_name = {image.name: image for image in model.images.values() if image.has_pose}
    views = [(name, pixel) for name, pixel in views if name in by_name]
    if len(views) < 2:
        return None
    images = [by_name[name] for name, _ in views]
    cameras = [model.cameras[image.camera_id] for image in images]
    pixels = np.array([pixel for _, pixel in views], np.float64)
    found = pycolmap.estimate_triangulation(pixels, [i.cam_from_world() for i in images],
                                            cameras, _options())
    if found is None or int(np.sum(found["inliers"])) < 2:
        return None
    keep = np.asarray(found["inliers"], bool)
    poses = [image.cam_from_world().matrix() for image, k in zip(images, keep) if k]
    xyz, rms = refine(np.asarray(found["xyz"], float).ravel(), poses,
                      [c for c, k in zip(cameras, keep) if k], pixels[keep])
    return Corner(xyz, tuple(name for (name, _), k in zip(views, keep) if k), rms)


def triangulate_markers(model, sightings: dict) -> dict[int, list[Corner | None]]:
    """id → its 4 corners (None where a corner could not be triangulated), from
    marker_detect.find_markers' sightings."""
    return {marker_id: [triangulate_corner(model, [(s.image, s.corners[k]) for s in seen])
                        for k in range(4)]
            for marker_id, seen in sightings.items()}


def triangulate_points(model, sightings: dict) -> dict[int, Corner | None]:
    """id → its one point triangulated (None where it could not be), from sightings of one
    point each (board_detect.find_board's ChArUco corners)."""
    return {point_id: triangulate_corner(model, [(s.image, s.corners[0]) for s in seen])
            for point_id, seen in sightings.items()}
