"""The pictures stage (reconstruct.pictures): `doe reconstruct` draws the session's model with
its cameras into pictures/, the report's final-model section embeds the pictures (a block's
too) in its HTML page, and a stage record cannot point the report at a file outside
pictures/."""

from __future__ import annotations

import base64
import json
import shutil

import numpy as np

from reconstruct.pictures import recorded_pictures, write_pictures
from reconstruct.render import MARKER


def test_a_record_cannot_point_the_report_outside_the_pictures_folder(tmp_path):
    (tmp_path / "pictures").mkdir()
    for name in ("top.png", "notes.txt"):
        (tmp_path / "pictures" / name).write_bytes(b"\x89PNG")
    (tmp_path / "elsewhere.png").write_bytes(b"\x89PNG")
    record = {"files": ["top.png", "../elsewhere.png", "notes.txt", "/etc/passwd",
                        "missing.png"],
              "blocks": [{"name": "block_2", "file": "../../elsewhere.png"}]}
    found = recorded_pictures(tmp_path, record)
    assert found == {"model": None,
                     "views": [("top", (tmp_path / "pictures" / "top.png").resolve())],
                     "blocks": []}


def test_doe_reconstruct_draws_the_mesh_with_its_cameras(out_dir):
    record = json.loads((out_dir / "stages" / "pictures.json").read_text())
    assert record["model"] == "mesh.ply" and record["files"] == ["top.png", "oblique.png",
                                                                  "front.png"]
    from PIL import Image

    for name in record["files"]:
        picture = np.asarray(Image.open(out_dir / "pictures" / name).convert("RGB"))
        assert picture.shape == (480, 640, 3)
        drawn = np.any(np.abs(picture.astype(int) - picture[0, 0]) > 10, axis=2)
        assert 0.05 < drawn.mean() < 0.9           # a model in the picture, not filling it
        assert (picture == MARKER).all(axis=2).sum() >= 8   # the 8 cameras' dots


def test_the_report_section_embeds_the_model_and_block_pictures(out_dir, tmp_path):
    """A copy of the session's model with its mesh copied as a second block: the section gets
    the three views in one figure and the block's picture in another, in the HTML page."""
    from analysis.report.document import Document, Figure
    from analysis.report.final_model import final_model_section
    from analysis.report.final_pictures import side_by_side
    from analysis.report.html import render_html
    from reconstruct.stages import StageBook

    copy = tmp_path / "reconstruction" / "copy"
    for name in ("sparse", "stages"):
        shutil.copytree(out_dir / name, copy / name)
    for name in ("mesh.ply", "config.json"):
        shutil.copy(out_dir / name, copy / name)
    block = copy / "blocks" / "block_2"
    shutil.copytree(out_dir / "sparse", block / "sparse")
    shutil.copy(out_dir / "mesh.ply", block / "mesh.ply")
    StageBook(copy).mark_done("pictures", "test", write_pictures(copy))
    section = final_model_section(tmp_path)
    figures = [b for b in section.blocks if isinstance(b, Figure)]
    views = [copy / "pictures" / f"{n}.png" for n in ("top", "oblique", "front")]
    pictures = [f for f in figures if f.alt == "pictures of the final mesh"]
    blocks = [f for f in figures if f.alt == "pictures of the other blocks"]
    assert pictures and pictures[0].png == side_by_side(views, per_row=3)
    assert blocks and blocks[0].png == side_by_side([copy / "pictures" / "block_2.png"])
    assert "vertex colours" in pictures[0].caption and "(mesh.ply)" in pictures[0].caption
    assert "block_2" in blocks[0].caption
    page = render_html(Document("t", "s", None, [section]), "now")
    assert base64.b64encode(pictures[0].png).decode() in page
    assert base64.b64encode(blocks[0].png).decode() in page
