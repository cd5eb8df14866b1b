"""The texture stage on the session's synthetic model (8 images at 640×480, clear water, over
the mosaic floor): the textured OBJ opens in trimesh and Open3D with its atlas mapped, and the
texture's colours at the mesh's floor points match the floor's true texture; the exports
(GLB, PLY, LAS) hold the same model, and the metric/ copies are scaled; bad input is one
error."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import open3d as o3d
import pycolmap
import pytest

from doe.cli import main
from reconstruct import Options, accuracy, reconstruct
from reconstruct.ply import read_vertices, xyz
from reconstruct.textured import run_texture, texture_blocks

from .conftest import CONFIG, MESH, write_study

trimesh = pytest.importorskip("trimesh")
laspy = pytest.importorskip("laspy")


# the model's points within this of the floor plane, in the true frame: the cameras' similarity
# puts the model's floor a few centimetres off (the 8-image model's median distance to the
# true surface is 48 mm, mostly along z), while along the floor it is good to a tile
FLOOR_BAND = 0.05


@pytest.fixture(scope="module")
def textured(built) -> Path:
    """The session's model with the texture stage added (every other stage is skipped)."""
    study, _ = built
    result = reconstruct(study, Options(config=CONFIG, dense="cpu", mesh=True, texture=True,
                                        **MESH))
    return Path(result["out_dir"])


def _floor_truth(points: np.ndarray, set_dir: Path, level: int) -> tuple[np.ndarray, np.ndarray]:
    """(mask of points on the open floor, their true colours (k, 3) float) in the floor
    texture's mip `level`; points are already in the true frame."""
    quads = accuracy.scene_quads(set_dir)
    floor = next(q for q in quads if q.kind == "floor")
    # on the floor, and nearer to it than to any other quad (not on a wall or a block's foot)
    others = [q for q in quads if q is not floor]
    on_floor = (np.abs(points[:, 2]) < FLOOR_BAND) & \
        (accuracy.quad_distances(points, others) > 0.05)
    a = (points - floor.origin) @ floor.u / (floor.u @ floor.u)
    b = (points - floor.origin) @ floor.v / (floor.v @ floor.v)
    on_floor &= (a > 0) & (a < 1) & (b > 0) & (b < 1)
    image = floor.levels[level][..., :3].astype(np.float64)
    rows, cols = image.shape[:2]
    texel = image[np.clip((b * rows).astype(int), 0, rows - 1),
                  np.clip((a * cols).astype(int), 0, cols - 1)]
    return on_floor, texel


def _correlation(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson's r of the grey values (colour effects of the water drop out of a correlation;
    a per-channel gain and offset too)."""
    return float(np.corrcoef(x.mean(axis=1), y.mean(axis=1))[0, 1])


def _sample(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """The image's colour (float) at UVs with v up, as a renderer maps them (bilinear)."""
    import cv2

    rows, cols = image.shape[:2]
    maps = np.column_stack([uv[:, 0] * cols - 0.5, (1 - uv[:, 1]) * rows - 0.5])
    out = cv2.remap(np.ascontiguousarray(image[..., :3]), maps.astype(np.float32)[:, None],
                    None, cv2.INTER_LINEAR)
    return out.reshape(-1, 3).astype(np.float64)


def _surface_samples(mesh, count: int, seed: int = 0):
    """Points spread over the faces of a trimesh mesh and their UVs (barycentric)."""
    rng = np.random.default_rng(seed)
    faces = rng.integers(0, len(mesh.faces), count)
    bary = rng.dirichlet(np.ones(3), count)
    corners = mesh.faces[faces]
    points = np.einsum("nk,nkd->nd", bary, mesh.vertices[corners])
    uv = np.einsum("nk,nkd->nd", bary, mesh.visual.uv[corners])
    return points, uv


def test_the_obj_opens_with_its_atlas_and_shows_the_true_floor(textured, set_dir):
    mesh = trimesh.load(textured / "textured" / "model.obj", process=False)
    image = np.asarray(mesh.visual.material.image.convert("RGB"))
    record = json.loads((textured / "stages" / "texture.json").read_text())
    assert image.shape[:2] == (record["texture_px"],) * 2
    assert mesh.visual.uv.shape == (len(mesh.vertices), 2)
    assert 0 <= mesh.visual.uv.min() and mesh.visual.uv.max() <= 1
    points, uv = _surface_samples(mesh, 40_000)
    model = pycolmap.Reconstruction(textured / "sparse")
    true_frame = accuracy.apply(accuracy.alignment(model, set_dir / "ground_truth"), points)
    on_floor, truth = _floor_truth(true_frame, set_dir, level=1)   # 6 mm texels
    assert on_floor.sum() > 10_000
    baked = _sample(image, uv[on_floor])
    r = _correlation(baked, truth[on_floor])
    # a texture mapped elsewhere (the UVs of other points) shows no floor: the test can fail
    shuffled = _correlation(baked[np.random.default_rng(1).permutation(len(baked))],
                            truth[on_floor])
    # and a texture registered a little off (3 cm) matches the true
    # floor less well: the colours sit where they belong, not just look alike
    shifted = []
    for shift in ([0.03, 0, 0], [-0.03, 0, 0], [0, 0.03, 0], [0, -0.03, 0]):
        mask, moved = _floor_truth(true_frame + shift, set_dir, level=1)
        both = mask & on_floor
        shifted.append(_correlation(_sample(image, uv[both]), moved[both]))
    print(f"floor colour correlation {r:.3f} (shuffled {shuffled:.3f}, 3 cm off at most "
          f"{max(shifted):.3f}), {on_floor.sum()} points")
    # r 0.79 to 0.89 measured over runs (SfM differs run to run); 1 cm off gives 0.6-0.7
    assert r > 0.7 and abs(shuffled) < 0.1 and r > max(shifted) + 0.08


def test_open3d_reads_the_obj_with_its_texture(textured):
    mesh = o3d.io.read_triangle_mesh(str(textured / "textured" / "model.obj"), True)
    assert len(mesh.triangles) > 0 and mesh.has_textures()
    assert np.asarray(mesh.triangle_uvs).shape == (3 * len(mesh.triangles), 2)


def test_the_pictures_show_the_textured_model(textured):
    """A run with --texture draws textured/model.obj, not the mesh's vertex colours."""
    record = json.loads((textured / "stages" / "pictures.json").read_text())
    assert record["model"] == "textured/model.obj" and len(record["files"]) == 3


def test_glb_ply_and_las_hold_the_same_model(textured):
    folder = textured / "textured"
    obj = trimesh.load(folder / "model.obj", process=False)
    glb = trimesh.load(folder / "model.glb", force="mesh", process=False)
    assert len(glb.faces) == len(obj.faces)
    assert np.allclose(np.sort(glb.vertices, axis=0), np.sort(obj.vertices, axis=0), atol=1e-4)
    assert glb.visual.uv is not None
    ply = read_vertices(folder / "model.ply")
    assert {"s", "t", "red"} <= set(ply.dtype.names) and len(ply) == len(obj.vertices)
    dense = read_vertices(textured / "dense.ply")
    las = laspy.read(next(folder.glob("dense.la[sz]")))
    assert len(las.points) == len(dense)
    assert np.allclose(np.column_stack([las.x, las.y, las.z]), xyz(dense), atol=1e-6)
    assert np.array_equal(np.asarray(las.red), dense["red"].astype(np.uint16) * 257)


def test_scaled_and_moved_copies_from_the_chosen_images(textured, tmp_path):
    out = tmp_path / "out"
    for name in ("sparse", "colour", "images"):
        shutil.copytree(textured / name, out / name)
    for name in ("mesh.ply", "dense.ply"):
        shutil.copy(textured / name, out / name)
    (out / "metric").mkdir()
    (out / "metric" / "scale.json").write_text(json.dumps({"factor": 2.5}))
    turn = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    (out / "gcp").mkdir()
    (out / "gcp" / "gcp.json").write_text(json.dumps(
        {"scale": 0.5, "rotation": turn.tolist(), "translation": [1.0, 2.0, 3.0]}))
    run_texture(out, "OR", side=512)
    original = trimesh.load(out / "textured" / "model.obj", process=False)
    record = run_texture(out, "chosen", side=512)
    assert set(record["files"]) == {".", "metric", "gcp"} and record["texture_from"] == "chosen"
    base = trimesh.load(out / "textured" / "model.obj", process=False)
    scaled = trimesh.load(out / "metric" / "textured" / "model.obj", process=False)
    moved = trimesh.load(out / "gcp" / "textured" / "model.obj", process=False)
    assert np.allclose(scaled.vertices, 2.5 * base.vertices, rtol=1e-5, atol=1e-6)
    assert np.allclose(moved.vertices, 0.5 * base.vertices @ turn.T + [1, 2, 3], atol=1e-5)
    las = laspy.read(next((out / "metric" / "textured").glob("dense.la[sz]")))
    assert np.allclose(las.x, 2.5 * read_vertices(out / "dense.ply")["x"], atol=1e-5)
    # the session's configuration is CLAHE: its images are not the originals, nor its texture
    # (xatlas is deterministic: the same mesh gets the same atlas, so texels compare)
    assert np.array_equal(original.visual.uv, base.visual.uv)
    chosen = np.asarray(base.visual.material.image.convert("RGB"), float)
    first = np.asarray(original.visual.material.image.convert("RGB"), float)
    filled = (chosen.sum(axis=2) > 0) & (first.sum(axis=2) > 0)
    assert chosen.shape == (512, 512, 3) and filled.mean() > 0.3
    difference = float(np.abs(chosen - first)[filled].mean())
    print(f"chosen (CLAHE) against OR texture: mean |difference| {difference:.1f} levels")
    assert difference > 5


def test_each_block_is_textured_from_the_photographs_beside_it(textured, tmp_path):
    # a block's folder holds its sparse model and mesh; the photographs are its parent's
    out = tmp_path / "out"
    shutil.copytree(textured / "colour", out / "colour")
    for block in ("block_2", "block_10"):
        shutil.copytree(textured / "sparse", out / "blocks" / block / "sparse")
    shutil.copy(textured / "mesh.ply", out / "blocks" / "block_10" / "mesh.ply")
    records = texture_blocks(out, "OR", side=512)
    assert [r["name"] for r in records] == ["block_10"]   # block_2 has no mesh
    mesh = trimesh.load(out / "blocks" / "block_10" / "textured" / "model.obj", process=False)
    assert np.asarray(mesh.visual.material.image).shape[:2] == (512, 512)
    assert records[0]["files"] == {".": ["model.obj", "model.mtl", "model.png", "model.glb",
                                         "model.ply"]}   # no dense.ply in it: no LAS


@pytest.mark.parametrize("args, message", [
    (["--texture", "--texture-from", "EN=HIST"],
     "Error: --texture-from: unknown level 'EN=HIST'; give one of OR, chosen"),
    (["--texture", "--no-mesh"], "Error: --texture needs the mesh: add --mesh"),
])
def test_bad_texture_options_are_one_error(tmp_path, capsys, args, message):
    study = write_study(tmp_path)
    assert main(["reconstruct", str(study), "--config", CONFIG, "--dense", "cpu", *args]) == 1
    assert capsys.readouterr().err == message + "\n"
    assert not (tmp_path / "runs").exists()   # before any work
