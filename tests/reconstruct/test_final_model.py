"""The issue's acceptance: a dense cloud ≥ 20× the sparse points, within 1 % of the scene
extent of the true surface; outputs that standard readers open; colours from the originals."""

from __future__ import annotations

import json

import numpy as np
import pycolmap
import pytest

from reconstruct import accuracy, summarize_reconstruction
from reconstruct.ply import read_vertices

trimesh = pytest.importorskip("trimesh")


def _xyz(path):
    vertices = read_vertices(path)
    return np.stack([vertices[a] for a in "xyz"], 1).astype(np.float64)


def test_dense_cloud_is_dense_and_on_the_true_surface(out_dir, set_dir):
    model = pycolmap.Reconstruction(out_dir / "sparse")
    dense = _xyz(out_dir / "dense.ply")
    assert model.num_reg_images() == 8
    assert len(dense) >= 20 * model.num_points3D()
    error = accuracy.surface_error(dense, model, set_dir)
    assert error["median_rel"] <= 0.01, error
    assert error["p90_rel"] <= 0.03, error


def test_sparse_model_opens_in_pycolmap_and_plys_in_trimesh(out_dir):
    model = pycolmap.Reconstruction(out_dir / "sparse")
    assert model.num_points3D() > 100
    sparse = trimesh.load(out_dir / "sparse.ply")
    assert len(sparse.vertices) == model.num_points3D()
    dense = trimesh.load(out_dir / "dense.ply")
    assert len(dense.vertices) == len(read_vertices(out_dir / "dense.ply"))
    mesh = trimesh.load(out_dir / "mesh.ply")
    assert len(mesh.faces) > 1000


def _mean_rgb(folder):
    import cv2

    images = [cv2.imread(str(p))[:, :, ::-1] for p in sorted(folder.rglob("*.tif"))]
    return np.mean([im.reshape(-1, 3).mean(0) for im in images], axis=0)


def test_points_are_coloured_from_the_original_images(out_dir):
    vertices = read_vertices(out_dir / "dense.ply")
    colour = np.stack([vertices[c] for c in ("red", "green", "blue")], 1).mean(0)
    original, enhanced = _mean_rgb(out_dir / "colour"), _mean_rgb(out_dir / "images")
    assert np.abs(original - enhanced).max() > 5       # CLAHE does change the colours
    assert np.abs(colour - original).sum() < np.abs(colour - enhanced).sum()


def test_summary_counts_coverage_and_a_rendered_view(out_dir):
    summary = summarize_reconstruction(out_dir)
    assert summary["configuration"] == {"EN": "CLAHE", "PYR": "0"}
    assert summary["coverage_pct"] == 100.0
    assert summary["dense_points"] == len(read_vertices(out_dir / "dense.ply"))
    assert summary["dense_method"] == "cpu" and summary["mesh_faces"] > 0
    import matplotlib.image

    view = matplotlib.image.imread(summary["view_png"])
    assert view.shape[0] > 200 and view.shape[2] in (3, 4)


def test_stage_records_say_how_long_each_took(out_dir):
    for stage in ("prepare", "sparse", "dense", "mesh"):
        record = json.loads((out_dir / "stages" / f"{stage}.json").read_text())
        assert record["seconds"] > 0 and record["key"]


def test_the_patchmatch_path_fuses_what_patchmatch_writes(out_dir, tmp_path, monkeypatch):
    """No GPU here: a stand-in writes the maps PatchMatch would (geometric depth + normals for
    every image the undistorter listed), and the rest of the path runs for real."""
    import pycolmap as colmap

    from reconstruct import colmap_dense, dense_cpu, fusion

    def fake_patch_match(workspace, **_):
        model = colmap.Reconstruction(workspace / "sparse")
        dense_cpu.compute_depth_maps(workspace, workspace / "images", model)

    monkeypatch.setattr(colmap_dense, "has_cuda", lambda: True)
    monkeypatch.setattr(colmap_dense, "patch_match", fake_patch_match)
    info = fusion.run_dense(fusion.choose_method("auto"), out_dir / "sparse", out_dir, tmp_path)
    assert info["method"] == "patchmatch" and info["depth_maps"] == 8
    # COLMAP's default fusion (10° normals, 5 views) suits PatchMatch's normals, not the
    # stand-in's: few points pass, but they are fused from the right files.
    assert info["points"] > 0 and (tmp_path / "dense.ply").exists()


def test_the_default_trim_keeps_the_surface_near_the_cloud(out_dir, tmp_path):
    """--trim auto on the session's dense cloud: a mesh is left (COLMAP's default density trim
    of 10 emptied a small model's), fewer faces than the untrimmed surface, and every kept
    vertex within the margin of a dense point."""
    import numpy as np
    from scipy.spatial import cKDTree

    from reconstruct.mesh import run_mesh
    from reconstruct.ply import read_vertices
    from reconstruct.trim import SPACINGS, point_spacing

    (tmp_path / "auto").mkdir()
    (tmp_path / "all").mkdir()
    auto = run_mesh(out_dir / "dense.ply", tmp_path / "auto", trim="auto", depth=7)
    whole = run_mesh(out_dir / "dense.ply", tmp_path / "all", trim=0.0, depth=7)
    assert 0 < auto["faces"] < whole["faces"] and 0 < auto["kept_pct"] < 100
    cloud = read_vertices(out_dir / "dense.ply")
    points = np.stack([cloud[a] for a in "xyz"], 1).astype(float)
    mesh = read_vertices(tmp_path / "auto" / "mesh.ply")
    distances, _ = cKDTree(points).query(np.stack([mesh[a] for a in "xyz"], 1).astype(float))
    assert distances.max() <= SPACINGS * point_spacing(points) * (1 + 1e-6)
    opened = trimesh.load(tmp_path / "auto" / "mesh.ply")
    assert len(opened.faces) == auto["faces"]
