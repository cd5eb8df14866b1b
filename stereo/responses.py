"""The responses of one stereo result, as pure functions of its point cloud (rig frame, metres).

The cloud goes through three stages: the object's mask in the left image (the automatic
stand-in for the reference's manual lasso: points whose left pixel is not the object go),
then stereo.cleaning's statistical outlier removal and local-surface noise filter. Then:
- points_per_100px: kept points per 100 pixels of the object in the left image;
- deleted_pct: the share of the cloud the three stages removed, in %;
- coverage_pct: the share of the object's cells (COVERAGE_CELL_PX squares of the left image at
  least half object) that hold a kept point: the visible surface, as the left camera sees it;
- error_mean_mm, error_sd_mm: the signed distances of the kept points to the true surface
  (positive outside); error_abs_mm their mean absolute value (the accuracy in one number). The cloud and the surface are both in the rig frame, so no alignment is
  made: the error includes any error of the calibration, as a metric rig's would;
- fit_rms_mm: the RMS residual about the best-fit plane or cylinder (stereo.fits) for the
  accuracy samples; NaN for other objects.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Protocol

import cv2
import numpy as np

from .cleaning import CleaningParams, clean
from .fits import fit_cylinder, fit_plane

COVERAGE_CELL_PX = 8
FITS = {"plane": fit_plane, "cylinder": fit_cylinder}


class Surface(Protocol):
    def signed_distance(self, points: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class StereoResponses:
    points_per_100px: float
    deleted_pct: float
    coverage_pct: float
    error_mean_mm: float
    error_sd_mm: float
    error_abs_mm: float
    fit_rms_mm: float
    points: int               # in the cloud as the technique gave it
    kept: int

    def as_dict(self) -> dict:
        return asdict(self)


def left_pixels(points: np.ndarray, K: np.ndarray, distortion=None):
    """(x, y, z) of rig points in the left camera (at the rig origin): pixel coordinates with
    the lens's distortion when one is given (cv2.projectPoints), and the depth."""
    z = points[:, 2]
    if distortion is not None and np.any(np.asarray(distortion) != 0):
        xy = cv2.projectPoints(np.asarray(points, np.float64), np.zeros(3), np.zeros(3),
                               np.asarray(K, np.float64),
                               np.asarray(distortion, np.float64))[0].reshape(-1, 2)
        return xy[:, 0], xy[:, 1], z
    uv = points @ np.asarray(K).T
    with np.errstate(divide="ignore", invalid="ignore"):
        return uv[:, 0] / uv[:, 2], uv[:, 1] / uv[:, 2], z


def on_object(points: np.ndarray, K: np.ndarray, mask: np.ndarray,
              distortion=None) -> np.ndarray:
    """Boolean (N,): the point projects (left camera, at the rig origin) into the mask."""
    if len(points) == 0:
        return np.zeros(0, bool)
    x, y, z = left_pixels(points, K, distortion)
    with np.errstate(invalid="ignore"):
        col, row = np.rint(x), np.rint(y)
    height, width = mask.shape
    inside = (z > 0) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
    keep = np.zeros(len(points), bool)
    keep[inside] = mask[row[inside].astype(int), col[inside].astype(int)]
    return keep


def coverage_pct(points: np.ndarray, K: np.ndarray, mask: np.ndarray,
                 cell: int = COVERAGE_CELL_PX, distortion=None) -> float:
    height, width = mask.shape
    rows, cols = height // cell, width // cell
    share = mask[:rows * cell, :cols * cell].reshape(rows, cell, cols, cell).mean(axis=(1, 3))
    objects = share >= 0.5
    if not objects.any():
        return float("nan")
    covered = np.zeros_like(objects)
    if len(points):
        x, y, _ = left_pixels(points, K, distortion)
        col, row = (x + 0.5) // cell, (y + 0.5) // cell
        inside = (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
        covered[row[inside].astype(int), col[inside].astype(int)] = True
    return float(100 * (covered & objects).sum() / objects.sum())


def kept_points(points: np.ndarray, K: np.ndarray, mask: np.ndarray,
                cleaning: CleaningParams = CleaningParams(), distortion=None) -> np.ndarray:
    """The points on the object's pixels that both cleaning stages keep."""
    lassoed = points[on_object(points, K, mask, distortion)]
    return lassoed[clean(lassoed, cleaning)] if len(lassoed) else lassoed


def stereo_responses(points: np.ndarray, surface: Surface | None, mask: np.ndarray, K: np.ndarray,
                     sample: str | None = None,
                     cleaning: CleaningParams = CleaningParams()) -> StereoResponses:
    """The responses of a cloud (N, 3) against the true surface; `mask` the object's pixels in
    the left image (H, W) bool, K the left camera's matrix; `sample` 'plane' or 'cylinder'
    for the fit residual. Without a surface (a real capture with no reference) the errors
    are NaN."""
    return measured(points, surface, mask, K, sample, cleaning)[0]


def measured(points: np.ndarray, surface: Surface | None, mask: np.ndarray, K: np.ndarray,
             sample: str | None = None, cleaning: CleaningParams = CleaningParams(),
             distortion=None):
    """(stereo_responses' responses, the kept points (M, 3) they were measured on); with the
    left lens's `distortion` (OpenCV's k1 k2 p1 p2 k3) the points are projected through it."""
    if sample is not None and sample not in FITS:
        raise ValueError(f"sample: {sample!r} is not one of {', '.join(FITS)} or None")
    points = np.asarray(points, float).reshape(-1, 3)
    kept = kept_points(points, K, mask, cleaning, distortion)
    errors = surface.signed_distance(kept) * 1000 if len(kept) and surface is not None \
        else np.zeros(0)
    fit = FITS[sample](kept).rms_mm if sample and len(kept) >= 5 else float("nan")
    nan = float("nan")
    return StereoResponses(
        points_per_100px=float(100 * len(kept) / max(int(mask.sum()), 1)),
        deleted_pct=float(100 * (len(points) - len(kept)) / len(points)) if len(points) else nan,
        coverage_pct=coverage_pct(kept, K, mask, distortion=distortion),
        error_mean_mm=float(errors.mean()) if len(errors) else nan,
        error_sd_mm=float(errors.std(ddof=1)) if len(errors) > 1 else nan,
        error_abs_mm=float(np.abs(errors).mean()) if len(errors) else nan,
        fit_rms_mm=fit, points=len(points), kept=len(kept)), kept
