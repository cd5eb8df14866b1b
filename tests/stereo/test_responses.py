"""The stereo responses, cleaning and fits on clouds built in code with known answers."""

import cv2
import numpy as np
import pytest

from stereo.cleaning import clean, local_plane_distances
from stereo.fits import fit_cylinder, fit_plane
from stereo.responses import coverage_pct, on_object, stereo_responses

K = np.array([[500.0, 0, 49.5], [0, 500.0, 49.5], [0, 0, 1]])   # a 100×100 left camera


class Wall:
    """The plane z = 1 m."""

    def signed_distance(self, points):
        return 1.0 - points[:, 2]


def _wall(rng, n=4000, noise=1e-4):
    """Points on z = 1 m over the middle 60×60 pixels of the 100×100 camera."""
    xy = rng.uniform(-0.059, 0.059, (n, 2))
    return np.c_[xy, 1 + rng.normal(0, noise, n)]


def _mask():
    mask = np.zeros((100, 100), bool)
    mask[20:80, 20:80] = True
    return mask


def test_a_clean_cloud_keeps_its_points_and_its_error_is_its_noise():
    rng = np.random.default_rng(0)
    points = _wall(rng)
    result = stereo_responses(points, Wall(), _mask(), K, sample="plane")
    assert result.deleted_pct < 4        # SOR takes a few of the edge's points of any cloud
    assert result.points_per_100px == pytest.approx(100 * result.kept / 3600)
    assert abs(result.error_mean_mm) < 0.01
    assert result.error_sd_mm == pytest.approx(0.1, rel=0.1)
    assert result.fit_rms_mm == pytest.approx(0.1, rel=0.1)
    assert result.coverage_pct == 100


def test_far_points_and_points_off_the_surface_are_deleted():
    rng = np.random.default_rng(1)
    wall = _wall(rng)
    strays = np.c_[rng.uniform(-0.05, 0.05, (40, 2)), rng.uniform(0.7, 0.9, 40)]  # in the water
    bumps = wall[:40] + [0, 0, 0.005]                                           # 5 mm off
    points = np.vstack([wall, strays, bumps])
    keep = clean(points)
    assert keep[:len(wall)].mean() > 0.98
    assert not keep[len(wall):].any()
    result = stereo_responses(points, Wall(), _mask(), K)
    assert result.deleted_pct == pytest.approx(100 * (len(points) - keep.sum()) / len(points))


def test_points_outside_the_objects_pixels_are_deleted():
    rng = np.random.default_rng(2)
    points = _wall(rng)
    aside = points + [0.2, 0, 0]                      # projects beside the mask
    result = stereo_responses(np.vstack([points, aside]), Wall(), _mask(), K)
    alone = stereo_responses(points, Wall(), _mask(), K)
    assert result.kept == alone.kept
    assert result.deleted_pct == pytest.approx(50 + alone.deleted_pct / 2)


def test_coverage_counts_the_objects_cells_that_hold_a_point():
    rng = np.random.default_rng(3)
    points = _wall(rng, 20000)
    left_half = points[points[:, 0] < 0]              # x < 0: pixel columns up to 49.5
    # 8-pixel cells at least half object: columns and rows 2..9, but the corner (2, 2), which
    # is a quarter object: 63; the points reach cell columns 2..6: 39 of them
    assert coverage_pct(left_half, K, _mask()) == pytest.approx(100 * 39 / 63)


def test_local_plane_distances_see_a_bump():
    rng = np.random.default_rng(4)
    points = _wall(rng, 2000, noise=0)
    points[0, 2] += 0.002
    distance = local_plane_distances(points, 16)
    assert distance[0] == pytest.approx(0.002, rel=0.05) and np.median(distance) < 1e-9


def test_the_cylinder_fit_finds_axis_and_radius():
    rng = np.random.default_rng(5)
    angle = rng.uniform(-1.2, 1.2, 5000)               # the half the cameras see
    height = rng.uniform(-0.2, 0.2, 5000)
    radius = 0.15 + rng.normal(0, 2e-4, 5000)
    tilt = np.radians(3)                              # not quite along the hint
    local = np.c_[radius * np.sin(angle), height, -radius * np.cos(angle)]
    rotation = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)],
                         [0, np.sin(tilt), np.cos(tilt)]])
    points = local @ rotation.T + [0.01, 0.0, 1.0]
    fit = fit_cylinder(points)
    assert fit.parameters["radius"] == pytest.approx(0.15, abs=2e-4)
    assert abs(fit.parameters["axis"] @ (rotation @ [0, 1, 0])) > 0.9999
    assert fit.rms_mm == pytest.approx(0.2, rel=0.1)
    assert fit_plane(points).rms_mm > 10


def test_an_unknown_sample_is_one_error():
    with pytest.raises(ValueError, match="sample: 'sphere' is not one of plane, cylinder"):
        stereo_responses(np.zeros((0, 3)), Wall(), _mask(), K, sample="sphere")


def test_the_mask_is_read_through_the_lens_distortion():
    """A point seen at a distorted pixel belongs to the object pixel it lands on there."""
    K = np.array([[100.0, 0, 40], [0, 100.0, 30], [0, 0, 1]])
    distortion = np.array([0.3, 0.0, 0.0, 0.0, 0.0])
    point = np.array([[0.3, 0.2, 1.0]])        # pinhole pixel (70, 50); distorted (71.2, 50.8)
    (x, y), = cv2.projectPoints(point, np.zeros(3), np.zeros(3), K, distortion)[0][:, 0]
    mask = np.zeros((60, 80), bool)
    mask[int(round(y)), int(round(x))] = True
    assert on_object(point, K, mask, distortion).tolist() == [True]
    assert on_object(point, K, mask).tolist() == [False]
