"""Stages are skipped when done with the same inputs; the scale bar makes the model metric."""

from __future__ import annotations

import json
import time

import numpy as np
import pycolmap
import pytest

from reconstruct import Options, accuracy, reconstruct
from runners.steps.sfm import cam_from_world_poses, load_model

from .conftest import CONFIG, MESH


def _mtimes(out_dir):
    return {p.name: p.stat().st_mtime_ns for p in (out_dir / "stages").glob("*.json")}


def test_a_second_run_skips_every_stage(built, out_dir):
    study, _ = built
    before = _mtimes(out_dir)
    start = time.perf_counter()
    again = reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, **MESH))
    assert time.perf_counter() - start < 10
    assert _mtimes(out_dir) == before
    assert again["out_dir"] == str(out_dir)


def test_a_changed_mesh_option_redoes_only_the_mesh(built, out_dir, tmp_path):
    import shutil

    study, _ = built
    copy = tmp_path / "copy"
    shutil.copytree(out_dir, copy)
    before = _mtimes(copy)
    reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, out=copy,
                               **{**MESH, "trim": 4.0}))
    after = _mtimes(copy)
    changed = {name for name in after if after[name] != before.get(name)}
    assert changed == {"mesh.json", "pictures.json"}   # the pictures draw the new mesh


def _visible_point(image, camera, pixel, quads):
    """The first scene surface the true camera's ray through `pixel` meets."""
    pose = image.cam_from_world().matrix()
    centre = image.projection_center()
    ray = pose[:, :3].T @ np.append(camera.cam_from_img(np.asarray(pixel, float)), 1.0)
    hits = []
    for quad in quads:
        normal = np.cross(quad.u, quad.v)
        if abs(ray @ normal) < 1e-12:
            continue
        t = (quad.origin - centre) @ normal / (ray @ normal)
        rel = centre + t * ray - quad.origin
        if t > 0 and 0 <= rel @ quad.u / (quad.u @ quad.u) <= 1 \
                and 0 <= rel @ quad.v / (quad.v @ quad.v) <= 1:
            hits.append(t)
    return centre + min(hits) * ray


def _bar(set_dir):
    """A bar between two surface points seen by two neighbouring true cameras: (--scale text,
    its true length). Its ends are where the first camera's rays through two pixels meet the
    scene, so both are visible there (a floor point may hide under a block)."""
    truth = pycolmap.Reconstruction(set_dir / "ground_truth")
    first, second = sorted(truth.images.values(), key=lambda im: im.name)[1:3]
    camera = truth.cameras[first.camera_id]
    quads = accuracy.scene_quads(set_dir)
    pixels = [(320.0, 330.0), (600.0, 50.0)]
    ends = [_visible_point(first, camera, xy, quads) for xy in pixels]

    def obs(image, point):
        pose = image.cam_from_world().matrix()
        x, y = camera.img_from_cam(pose[:, :3] @ point + pose[:, 3])
        assert 0 < x < 640 and 0 < y < 480, "the bar's ends must be in view"
        return f"{image.name}:{x:.2f},{y:.2f}"

    a = obs(first, ends[0]) + "+" + obs(second, ends[0])    # triangulated from two images
    b = obs(first, ends[1])                                 # placed by the dense cloud
    length = float(np.linalg.norm(ends[0] - ends[1]))
    return f"{a} {b}={length:.6f}", length


def _focal(model) -> float:
    (camera,) = model.cameras.values()
    return camera.mean_focal_length()


def test_scale_bar_makes_camera_distances_metric(built, out_dir, set_dir):
    study, _ = built
    bar, _ = _bar(set_dir)
    result = reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, scale=bar,
                                        **MESH))
    assert set(result["stages"]) == {"prepare", "sparse", "dense", "clean", "mesh", "scale",
                                     "pictures"}
    metric = out_dir / "metric"
    scaled = load_model(metric / "sparse")
    truth = cam_from_world_poses(load_model(set_dir / "ground_truth"))
    ratio = accuracy.alignment(scaled, set_dir / "ground_truth")[0]
    # A flat floor seen from above lets SfM trade focal length against depth: the solved focal
    # was 2.6 % long on generator 5, the model is then no exact similarity of the scene, and the
    # scale that fits its cameras differs from the bar's by up to that much. Within 1 % beyond it;
    # the allowance comes from the model itself, so it is capped at what that trade explains.
    focal_error = abs(_focal(scaled) / _focal(load_model(set_dir / "ground_truth")) - 1)
    assert focal_error < 0.05, focal_error
    assert ratio == pytest.approx(1.0, abs=0.01 + focal_error), focal_error   # metric
    assert json.loads((metric / "scale.json").read_text())["factor"] > 0
    assert len(truth) == 8
    for name in ("sparse.ply", "dense.ply", "mesh.ply"):
        assert (metric / name).exists()
