"""Per-run metrics from the SfM outcome, and accuracy against ground truth."""

from __future__ import annotations

import math

import numpy as np

from .alignment import matched_poses, umeyama
from .sfm import cam_from_world_poses, capped_shares, database_counts

NAN = float("nan")


def sfm_metrics(outcome, num_images: int, pyramid: int) -> dict:
    """Metrics of the largest model; a run that reconstructs nothing is a result, not an error."""
    counts = database_counts(outcome.database)
    caps = capped_shares(outcome.database, outcome.caps) if outcome.caps else {}
    model = outcome.largest()
    keypoints = counts["total_keypoints"]
    registered = model.num_reg_images() if model else 0
    points = model.num_points3D() if model else 0
    error = model.compute_mean_reprojection_error() if model and points else NAN
    return {
        **counts, **caps,
        "num_images": num_images,
        "num_models": len(outcome.models),
        "num_registered": registered,
        "num_points3D": points,
        "mean_features": keypoints / num_images if num_images else NAN,
        "pct_matched": 100.0 * points / keypoints if keypoints else 0.0,
        "pct_oriented": 100.0 * registered / num_images if num_images else 0.0,
        "reproj_error_px": error,
        "reproj_error_fullres_px": error * 2 ** pyramid if not math.isnan(error) else NAN,
        "mean_track_length": model.compute_mean_track_length() if points else NAN,
        "status": "ok" if registered else "no-model",
    }


def accuracy_metrics(model, truth, extent: float, threshold_rel: float = 0.01) -> dict:
    """Camera-centre and rotation error after a similarity alignment to the ground truth.

    `truth` maps image name → (R cam_from_world, centre); names are matched by stem because the
    runner writes PNGs from the originals. `threshold_rel` is relative to the scene extent.
    """
    empty = {"center_error": NAN, "center_error_rel": NAN, "rotation_error_deg": NAN,
             "pct_within_threshold": 0.0, "num_aligned": 0}
    if model is None:
        return empty
    pairs = matched_poses(cam_from_world_poses(model), truth)
    if len(pairs) < 3:
        return {**empty, "num_aligned": len(pairs)}
    estimated = np.array([p[0][1] for p in pairs])
    true = np.array([p[1][1] for p in pairs])
    scale, rotation, shift = umeyama(estimated, true)
    aligned = scale * estimated @ rotation.T + shift
    errors = np.linalg.norm(aligned - true, axis=1)
    angles = [_angle_deg(t[0] @ (e[0] @ rotation.T).T) for e, t in pairs]
    rmse = float(np.sqrt(np.mean(errors ** 2)))
    return {"center_error": rmse, "center_error_rel": rmse / extent if extent else NAN,
            "rotation_error_deg": float(np.mean(angles)),
            "pct_within_threshold": 100.0 * float(np.mean(errors <= threshold_rel * extent))
            * len(pairs) / len(truth),
            "num_aligned": len(pairs)}


def _angle_deg(relative: np.ndarray) -> float:
    """Angle of a rotation matrix, in degrees."""
    cosine = (np.trace(relative) - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, cosine))))
