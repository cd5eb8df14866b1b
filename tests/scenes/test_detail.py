"""The millimetre relief: what it does to a frame."""

import numpy as np
import pycolmap

from scenes import detail, validate_spec
from scenes.generate import _encode, _Set

FLOOR_NORMALS = np.broadcast_to(np.float32([0, 0, 1]), (64, 64, 3))


def _floor_points(x0: float, y0: float, step: float) -> np.ndarray:
    ys, xs = np.mgrid[0:64, 0:64].astype(np.float32) * step
    return np.stack([xs + x0, ys + y0, np.zeros_like(xs)], axis=-1)


def test_relief_does_not_repeat_with_either_tile_period():
    points = _floor_points(0.3, 0.2, 0.001)
    fine = np.full((64, 64), 0.001, np.float32)
    here = detail.surface_relief(points, FLOOR_NORMALS, fine, seed=1)
    for period in (detail.TILES[0][0] * detail.TEXEL_M, detail.TILES[1][0] * detail.TEXEL_M):
        there = detail.surface_relief(points + np.float32([period, 0, 0]), FLOOR_NORMALS, fine, 1)
        assert np.corrcoef(here.ravel(), there.ravel())[0, 1] < 0.6
    assert here.std() > 0.05


def test_relief_averages_out_where_a_pixel_covers_centimetres():
    points = _floor_points(0.1, 0.1, 0.001)
    near = detail.surface_relief(points, FLOOR_NORMALS, np.full((64, 64), 0.001, np.float32), 2)
    far = detail.surface_relief(points, FLOOR_NORMALS, np.full((64, 64), 0.2, np.float32), 2)
    assert far.std() < 0.2 * near.std()


def _keypoints(folder, the_set) -> float:
    folder.mkdir()
    (folder / "1.jpg").write_bytes(_encode(the_set.image(1), the_set.params, the_set.K))
    options = pycolmap.FeatureExtractionOptions()
    options.num_threads, options.use_gpu = 1, False
    pycolmap.extract_features(folder / "db.db", folder, extraction_options=options,
                              device=pycolmap.Device.cpu)
    with pycolmap.Database.open(folder / "db.db") as db:
        return db.num_keypoints()


def test_the_relief_gives_sift_more_keypoints(tmp_path, monkeypatch, small_spec):
    # the scene of the shared small set (cached), seen larger so the millimetres show
    the_set = _Set(validate_spec({**small_spec, "size": "1280x960"}))
    with_relief = _keypoints(tmp_path / "relief", the_set)
    monkeypatch.setattr(detail, "surface_relief", lambda points, *_: np.zeros(points.shape[:2]))
    without = _keypoints(tmp_path / "flat", the_set)
    assert with_relief > 1.2 * without
