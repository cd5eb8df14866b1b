"""Cleaning and decimation on the session's synthetic model (the scene reconstruct.accuracy
measures): injected outliers go, the genuine surface stays; decimating to 25 % keeps the mesh
within 0.2 % of the scene extent; bad option values are one error each."""

from __future__ import annotations

import json

import numpy as np
import open3d as o3d
import pycolmap
import pytest
from plyfile import PlyData
from scipy.spatial import cKDTree

from doe.cli import main
from doe.core.errors import DoeError
from reconstruct import accuracy
from reconstruct.clean import Cleaning, clean_dense, large_face_mask
from reconstruct.decimate import decimate_mesh, deviation, parse_target
from reconstruct.ply import read_vertices, xyz
from runners.plan import scene_extent

from .conftest import CONFIG, write_study

trimesh = pytest.importorskip("trimesh")


def _inject(points: np.ndarray, rng) -> np.ndarray:
    """Outliers well off the surface: 2 % of the cloud scattered over its (enlarged) bounding
    box, and six clumps of 40 points each (dense enough to pass a statistical test, too
    small to be a part of the surface), all at least 20 point spacings from any point."""
    tree = cKDTree(points)
    spacing = float(np.median(tree.query(points, k=2)[0][:, 1]))
    low, high = points.min(0), points.max(0)
    margin = 0.2 * (high - low)
    scattered = rng.uniform(low - margin, high + margin, (int(0.04 * len(points)), 3))
    centres = rng.uniform(low - margin, high + margin, (200, 3))
    centres = centres[tree.query(centres)[0] > 40 * spacing][:6]
    clumps = (centres[:, None] + rng.normal(0, spacing, (len(centres), 40, 3))).reshape(-1, 3)
    assert len(centres) == 6
    injected = np.vstack([scattered[tree.query(scattered)[0] > 20 * spacing][
        :int(0.02 * len(points))], clumps])
    return injected


def test_cleaning_removes_injected_outliers_and_keeps_the_surface(out_dir, tmp_path):
    fused = PlyData.read(str(out_dir / "dense" / "fused.ply"))
    genuine = fused["vertex"].data
    injected = _inject(xyz(genuine), np.random.default_rng(7))
    extra = np.zeros(len(injected), dtype=genuine.dtype)
    for axis, column in zip("xyz", injected.T):
        extra[axis] = column
    extra["red"] = 255                             # marks them, and checks colours survive
    fused["vertex"].data = np.concatenate([genuine, extra])
    (tmp_path / "dense").mkdir()
    fused.write(str(tmp_path / "dense" / "fused.ply"))

    record = clean_dense(tmp_path, Cleaning())
    kept = read_vertices(tmp_path / "dense.ply")
    left = cKDTree(injected).query(xyz(kept))[0] == 0
    assert left.sum() == 0, f"{left.sum()} of {len(injected)} injected outliers left"
    assert len(kept) >= 0.9 * len(genuine)          # the surface stays
    assert record["points"] == len(kept) and record["points_in"] == len(genuine) + len(
        injected)
    assert record["removed_pct"] == pytest.approx(
        record["outliers_removed_pct"] + record["components_removed_pct"])
    assert record["outliers_removed_pct"] > 0 and record["components_removed_pct"] > 0
    original = {tuple(p): c for p, c in zip(xyz(genuine), genuine["green"])}
    assert all(original[tuple(p)] == c for p, c in zip(xyz(kept)[:500], kept["green"][:500]))


def test_the_pipeline_cleans_the_cloud_and_the_mesh_and_records_it(out_dir):
    clean = json.loads((out_dir / "stages" / "clean.json").read_text())
    assert clean["points"] == len(read_vertices(out_dir / "dense.ply"))
    assert clean["points_in"] == len(read_vertices(out_dir / "dense" / "fused.ply"))
    assert 0 < clean["removed_pct"] < 10      # a clean synthetic cloud loses little
    mesh = json.loads((out_dir / "stages" / "mesh.json").read_text())
    assert 0 <= mesh["components_removed_pct"] < 5


def test_small_pieces_of_a_mesh_are_removed():
    big = o3d.geometry.TriangleMesh.create_sphere(1.0, resolution=40)
    small = o3d.geometry.TriangleMesh.create_box(0.1, 0.1, 0.1).translate((5, 0, 0))
    vertices = np.vstack([np.asarray(big.vertices), np.asarray(small.vertices)])
    faces = np.vstack([np.asarray(big.triangles),
                       np.asarray(small.triangles) + len(big.vertices)])
    keep = large_face_mask(vertices, faces, 0.005)
    assert keep[:len(big.triangles)].all() and not keep[len(big.triangles):].any()
    assert large_face_mask(vertices, faces, 0).all()


def test_deviation_of_a_plane_from_a_shifted_copy_is_the_shift():
    plane = o3d.geometry.TriangleMesh.create_box(2.0, 2.0, 1e-9)
    shifted = o3d.geometry.TriangleMesh(plane).translate((0, 0, 0.01))
    found = deviation(plane, shifted, samples=5000)
    assert found["hausdorff"] == pytest.approx(0.01, rel=1e-3)
    assert found["rms"] == pytest.approx(0.01, rel=1e-3)


def test_decimating_to_a_quarter_keeps_the_mesh_within_0_2_percent(out_dir, set_dir, tmp_path):
    record = decimate_mesh(out_dir / "mesh.ply", tmp_path / "decimated.ply", ("reduce", 0.25))
    assert record["faces"] == pytest.approx(0.25 * record["faces_in"], rel=0.02)
    scale = accuracy.alignment(pycolmap.Reconstruction(out_dir / "sparse"),
                               set_dir / "ground_truth")[0]
    extent = scene_extent(json.loads((set_dir / "scene.json").read_text())) / scale
    assert record["rms"] < 0.002 * extent, (record, extent)        # the scene's extent
    assert record["rms_pct"] < 0.2
    assert len(trimesh.load(tmp_path / "decimated.ply").faces) == record["faces"]
    unchanged = decimate_mesh(out_dir / "mesh.ply", tmp_path / "same.ply", ("faces", 1e9))
    assert not unchanged["decimated"] and unchanged["faces"] == record["faces_in"]


def test_parse_target():
    assert parse_target("2M") == ("faces", 2e6) and parse_target("500k") == ("faces", 5e5)
    assert parse_target(reduce="0.25") == ("reduce", 0.25) and parse_target() is None


@pytest.mark.parametrize("option, value, message", [
    ("--outliers", "20,x", "Error: --outliers: give NB,STD"),
    ("--outliers", "1,2", "Error: --outliers: give NB,STD"),
    ("--min-component", "1.5", "Error: --min-component: give a share between 0 and 1"),
    ("--faces", "lots", "Error: --faces: give a face count of at least 4"),
    ("--reduce", "1.5", "Error: --reduce: give the share of faces to keep"),
])
def test_bad_option_values_are_one_error_before_any_work(tmp_path, capsys, option, value,
                                                         message):
    path = write_study(tmp_path)
    assert main(["reconstruct", str(path), "--config", CONFIG, option, value]) == 1
    err = capsys.readouterr().err
    assert err.startswith(message) and repr(value) in err and len(err.splitlines()) == 1
    assert not (tmp_path / "runs").exists()


def test_faces_and_reduce_together_are_one_error(tmp_path, capsys):
    path = write_study(tmp_path)
    assert main(["reconstruct", str(path), "--config", CONFIG, "--faces", "2M",
                 "--reduce", "0.25"]) == 1
    assert capsys.readouterr().err == "Error: give --faces or --reduce, not both\n"
    with pytest.raises(DoeError, match="--reduce"):
        parse_target(reduce=0)


def test_decimation_is_a_stage_of_its_own_and_goes_when_not_asked(built, out_dir, tmp_path):
    """--reduce on a finished model redoes only the decimation; the command prints its
    deviation; a run without a target leaves no decimated mesh of an earlier one."""
    import shutil

    from doe.cli.cleaning_text import cleaning_text
    from reconstruct import Options, reconstruct

    from .conftest import MESH

    study, _ = built
    copy = tmp_path / "copy"
    shutil.copytree(out_dir, copy)
    before = {p.name: p.stat().st_mtime_ns for p in (copy / "stages").glob("*.json")}
    result = reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, out=copy,
                                        reduce=0.25, **MESH))
    after = {p.name: p.stat().st_mtime_ns for p in (copy / "stages").glob("*.json")}
    # the pictures draw the decimated mesh
    assert {n for n in after if after[n] != before.get(n)} == {"decimate.json", "pictures.json"}
    text = cleaning_text(result["stages"])
    assert "cleaning removed" in text and "decimated mesh: " in text and "RMS" in text
    assert (copy / "mesh_decimated.ply").exists()
    reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, out=copy, **MESH))
    assert not (copy / "mesh_decimated.ply").exists()
    assert not (copy / "stages" / "decimate.json").exists()
