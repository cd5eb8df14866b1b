"""The one table of the per-run metrics a study can analyse: what each means, its unit, which
direction is better, whether a failed run scores 0 on it, and — for a proportion of counts —
the columns holding its successes and trials.

The analysis (failed-run rule, the binomial model), the selection (default goals), the report
(which level is best) and the schema checks (known names) all read this table, so no module
guesses a response's meaning from its name.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Response:
    """One metric. `better`: "max" or "min". `failed_zero`: a failed run scores 0 on it under
    `failed: zero` (a count of what it produced), otherwise it stays missing. `successes` and
    `trials`: for a percentage of counts, the run-table columns of k and n (the response is
    100·k/n), which the binomial model fits; None for every other response."""

    name: str
    description: str
    unit: str
    better: str
    failed_zero: bool
    successes: str | None = None
    trials: str | None = None

    @property
    def is_count(self) -> bool:
        return self.trials is not None


TABLE = (
    Response("mean_features", "SIFT keypoints extracted over the set / number of images",
             "keypoints", "max", True),
    Response("pct_matched", "100 · 3D points after the final bundle adjustment / total keypoints",
             "%", "max", True),
    Response("pct_oriented", "100 · registered images / number of images", "%", "max", True,
             successes="num_registered", trials="num_images"),
    Response("reproj_error_px", "mean reprojection error, in pixels of the images SfM saw",
             "px", "min", False),
    Response("reproj_error_fullres_px",
             "reprojection error scaled to full-resolution pixels (× 2^PYR)", "px", "min", False),
    Response("num_points3D", "3D points in the largest model", "points", "max", True),
    Response("mean_track_length", "mean number of images observing a 3D point", "images", "max",
             False),
    # fewer disconnected models is better, and a failed run has none: counting it as 0 would
    # make a failure look best, so it stays missing
    Response("num_models", "disconnected models found", "models", "min", False),
    Response("num_verified_pairs", "image pairs that passed geometric verification", "pairs",
             "max", True),
    Response("wall_time_s", "wall time of the whole run on its own (enhanced images and features "
             "shared with another run count the seconds they took to make)", "s", "min", False),
    Response("cpu_time_s", "CPU seconds of the whole run on its own, shared work counted as for "
             "wall_time_s (the default cost: stable under load)", "s", "min", False),
    Response("center_error", "camera-centre RMSE after similarity alignment to ground truth",
             "scene units", "min", False),
    Response("center_error_rel", "camera-centre RMSE relative to the scene extent", "1", "min",
             False),
    Response("rotation_error_deg", "mean rotation error against ground truth, degrees", "deg",
             "min", False),
    Response("pct_within_threshold", "100 · cameras whose centre error is under the threshold",
             "%", "max", True),
    # stereo runs (TECH levels on a stereo set): the kept cloud after the object's mask,
    # statistical outlier removal and the local-surface noise filter (stereo.responses)
    Response("points_per_100px", "kept points per 100 pixels of the object in the left image "
             "(the density)", "points", "max", True),
    Response("deleted_pct", "100 · points removed by the object mask, statistical outlier "
             "removal and the local-surface noise filter / points matched", "%", "min", False),
    Response("coverage_pct", "100 · cells of the object's left-image pixels (8 px squares) "
             "holding a kept point", "%", "max", True),
    Response("error_abs_mm", "mean absolute distance of the kept points to the true surface",
             "mm", "min", False),
    Response("error_mean_mm", "mean signed distance of the kept points to the true surface "
             "(positive outside: a bias)", "mm", "min", False),
    Response("error_sd_mm", "standard deviation of the signed distances to the true surface "
             "(the noise)", "mm", "min", False),
    Response("fit_rms_mm", "RMS residual about the best-fit plane or cylinder of an accuracy "
             "sample", "mm", "min", False),
)

BY_NAME = {r.name: r for r in TABLE}
RESPONSES = {r.name: r.description for r in TABLE}
"""name → description (the names the study file may use)."""

DEFAULT_RESPONSES = ("pct_oriented", "pct_matched", "mean_features", "reproj_error_fullres_px")
STEREO_RESPONSES = ("points_per_100px", "deleted_pct", "coverage_pct", "error_abs_mm",
                    "error_sd_mm")
"""What an analysis of stereo runs studies by default: density, outliers, coverage, accuracy."""
ACCURACY_RESPONSES = ("center_error_rel", "rotation_error_deg")
"""Pose accuracy against ground truth: analysed and selected on by default where a set has it."""


def response(name: str) -> Response | None:
    """The table's entry for `name`, or None for a column the table does not know."""
    return BY_NAME.get(name)


def better(name: str) -> str:
    """"max" or "min" for a known response; "max" for an unknown column."""
    entry = BY_NAME.get(name)
    return entry.better if entry else "max"


def default_responses(has_ground_truth: bool, stereo: bool = False) -> tuple[str, ...]:
    """The responses an analysis without `responses:` studies (of SfM runs, or of stereo)."""
    if stereo:
        return STEREO_RESPONSES
    return DEFAULT_RESPONSES + (ACCURACY_RESPONSES if has_ground_truth else ())
