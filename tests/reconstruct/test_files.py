"""Small pieces: stage records, atomic outputs, PLY scaling, scale-bar parsing, quad distances."""

from __future__ import annotations

import numpy as np
import pytest

from doe.core.errors import DoeError
from reconstruct.accuracy import quad_distances
from reconstruct.ply import read_vertices, write_similar
from reconstruct.scale import parse_scale, triangulate
from reconstruct.stages import StageBook, atomic_dir


def test_a_stage_is_done_only_with_its_key_and_outputs(tmp_path):
    book = StageBook(tmp_path)
    (tmp_path / "out.txt").write_text("x")
    book.mark_done("s", "k1", {"n": 1})
    assert book.is_done("s", "k1", [tmp_path / "out.txt"])
    assert not book.is_done("s", "k2", [tmp_path / "out.txt"])
    assert not book.is_done("s", "k1", [tmp_path / "missing"])
    assert book.record("s")["n"] == 1


def test_atomic_dir_leaves_the_old_folder_when_the_work_fails(tmp_path):
    target = tmp_path / "dense"
    target.mkdir()
    (target / "old").write_text("kept")
    with pytest.raises(RuntimeError):
        with atomic_dir(target) as temp:
            temp.mkdir()
            raise RuntimeError("killed")
    assert (target / "old").read_text() == "kept"
    assert [p.name for p in tmp_path.iterdir()] == ["dense"]
    with atomic_dir(target) as temp:
        temp.mkdir()
        (temp / "new").write_text("n")
    assert [p.name for p in target.iterdir()] == ["new"]


def _ply(path, rows):
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
              "property float y\nproperty float z\nproperty uchar red\nelement face 1\n"
              "property list uchar int vertex_indices\nend_header\n")
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1")])
    body = np.array(rows, dtype=dtype).tobytes() + bytes([3]) + np.array(
        [0, 1, 1], "<i4").tobytes()
    path.write_bytes(header.encode() + body)


def test_write_similar_scales_positions_and_keeps_the_rest(tmp_path):
    _ply(tmp_path / "a.ply", [(1, 2, 3, 7), (-1, 0, 0.5, 9)])
    write_similar(tmp_path / "a.ply", tmp_path / "b.ply", 2.0, np.eye(3), np.zeros(3))
    scaled = read_vertices(tmp_path / "b.ply")
    assert scaled["x"].tolist() == [2, -2] and scaled["z"].tolist() == [6, 1]
    assert scaled["red"].tolist() == [7, 9]
    assert (tmp_path / "b.ply").read_bytes()[-13:] == (tmp_path / "a.ply").read_bytes()[-13:]


def test_parse_scale():
    ends, distance = parse_scale("a.jpg:10,20+b.jpg:30.5,40 s/c.jpg:1,2=0.75")
    assert distance == 0.75
    assert [[o.image for o in end] for end in ends] == [["a.jpg", "b.jpg"], ["s/c.jpg"]]
    assert ends[0][1].xy == (30.5, 40.0)
    for bad in ("a:1,2 b:3,4", "a:1,2 b:3,4=-1", "a:1 b:3,4=1", "a:1,2=1"):
        with pytest.raises(DoeError, match="--scale"):
            parse_scale(bad)


def test_triangulate_meets_the_rays():
    point = np.array([0.3, -0.2, 2.0])
    centres = [np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0.2])]
    rays = [(c, (point - c) / np.linalg.norm(point - c)) for c in centres]
    np.testing.assert_allclose(triangulate(rays), point, atol=1e-9)


def test_quad_distance_inside_beside_and_above():
    class Quad:
        origin, u, v = np.zeros(3), np.array([2.0, 0, 0]), np.array([0, 1.0, 0])

    points = np.array([[1, 0.5, 0.3], [3, 0.5, 0], [-1, -1, 0], [1, 0.5, 0]])
    np.testing.assert_allclose(quad_distances(points, [Quad]), [0.3, 1, np.sqrt(2), 0])
