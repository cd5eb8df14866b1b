"""The study's `reconstruction:` section gives doe reconstruct's options; the command line wins."""

from __future__ import annotations

from pathlib import Path

import pytest

from doe.core.errors import StudyError
from doe.core.study import load_study
from reconstruct.pipeline import Options, _resolved

STUDY = """\
name: options
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 320x240}}
factors:
  EN: [OR, ACE]
reconstruction:
  dense: cpu
  mesh: true
"""


def _load(tmp_path: Path, extra: str = ""):
    path = tmp_path / "study.yaml"
    path.write_text(STUDY + extra)
    return load_study(path)


def test_the_study_fills_what_the_command_leaves_unset(tmp_path):
    (tmp_path / "gcp.csv").write_text("id,x,y,z\n0,0,0,0\n")
    study = _load(tmp_path, "  markers: 4x4_50:0.1m\n  gcp: gcp.csv\n  reduce: 0.25\n"
                            "  texture: true\n  texture_from: chosen\n")
    options = _resolved(study, Options())
    assert (options.dense, options.mesh, options.markers) == ("cpu", True, "4x4_50:0.1m")
    assert options.gcp == (tmp_path / "gcp.csv").resolve()
    assert (options.faces, options.reduce) == (None, 0.25)
    assert (options.texture, options.texture_from) == (True, "chosen")
    given = _resolved(study, Options(faces="100k", texture=False, texture_from="OR",
                                     markers="5x5_100:0.2m"))
    assert (given.faces, given.reduce) == ("100k", None)     # a target replaces the study's
    assert (given.texture, given.texture_from, given.markers) == (False, "OR", "5x5_100:0.2m")


def test_without_the_keys_the_defaults_hold(tmp_path):
    options = _resolved(_load(tmp_path), Options())
    assert (options.markers, options.gcp, options.faces, options.reduce) == (None,) * 4
    assert (options.texture, options.texture_from) == (False, "OR")


@pytest.mark.parametrize("extra, message", [
    ("  markers: 9x9_50:0.1m\n", "reconstruction.markers: markers: unknown marker dictionary"),
    ("  markers: 4x4_50\n  gcp: missing.csv\n", "reconstruction.gcp: no such file"),
    ("  faces: 1000\n  reduce: 0.5\n", "give faces or reduce, not both"),
    ("  texture_from: enhanced\n", "reconstruction.texture_from"),
])
def test_bad_keys_are_one_error(tmp_path, extra, message):
    with pytest.raises(StudyError, match=message):
        _load(tmp_path, extra)


def test_texture_needs_the_mesh(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(STUDY.replace("mesh: true", "mesh: false") + "  texture: true\n")
    with pytest.raises(StudyError, match="texture needs the mesh"):
        load_study(path)
