"""Stereo sets as a study: TECH × CLAY runs on synthetic tank sets and on a folder capture, their
responses, the per-object choice, the final clouds and meshes, and the bad-input errors."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from ruamel.yaml import YAML

from doe.cli import main
from doe.core.errors import StudyError
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import study_table

SIZE = "240x180"   # the plane and the amphora fill a third of it: thousands of points each


def _study(folder: Path, body: str) -> Path:
    path = folder / "study.yaml"
    path.write_text(f"name: s\noutput: runs\nseed: 1\n{body}")
    return path


@pytest.fixture(scope="module")
def tank_study(tmp_path_factory) -> Path:
    """Both techniques on the plane and the amphora, in air and in 15 mg/l clay: 8 runs."""
    folder = tmp_path_factory.mktemp("tank")
    study = _study(folder, f"""
sets:
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}, seed: 2}}}}
  amphora: {{synthetic: {{preset: tank_amphora, size: {SIZE}, seed: 2}}}}
factors:
  TECH: [PASSIVE, ACTIVE]
  CLAY: [air, 15]
  SET: [plane, amphora]
selection: {{per: SET}}
""")
    assert main(["run", str(study), "-j", "2"]) == 0
    return study


def _table(study: Path) -> pd.DataFrame:
    loaded = load_study(study)
    return study_table(loaded, expand(loaded))


def test_every_run_measures_its_cloud_against_the_true_surface(tank_study):
    table = _table(tank_study).set_index(["TECH", "CLAY", "SET"])
    assert (table["status"] == "ok").all() and len(table) == 8
    air = table.xs("air", level="CLAY")
    # the structured light's edges are sub-pixel exact: a tenth of a millimetre or so at 1 m;
    # passive matching on the textured objects in air under a millimetre
    assert air.loc[("ACTIVE", "plane"), "error_abs_mm"] < 0.3
    assert air.loc[("PASSIVE", "amphora"), "error_abs_mm"] < 1.0
    assert (air["coverage_pct"] > 50).all() and (air["points_per_100px"] > 10).all()
    # the plane is an accuracy sample: its best-fit residual is measured, the amphora's is not
    assert np.isfinite(table.loc[("ACTIVE", "15", "plane"), "fit_rms_mm"])
    assert np.isnan(table.loc[("ACTIVE", "15", "amphora"), "fit_rms_mm"])


def test_clay_thins_the_cloud(tank_study):
    table = _table(tank_study).set_index(["TECH", "CLAY", "SET"])["points_per_100px"]
    for tech in ("PASSIVE", "ACTIVE"):
        for name in ("plane", "amphora"):
            assert table[(tech, "15", name)] < table[(tech, "air", name)]


def test_each_water_renders_its_own_set_and_the_run_ids_are_content(tank_study):
    runs = expand(load_study(tank_study))
    assert len({run.spec.images for run in runs}) == 4   # 2 objects × 2 waters
    assert len({run.run_id for run in runs}) == 8
    assert {run.spec.stereo.name for run in runs} == {"PASSIVE", "ACTIVE"}
    # a stereo run reads no SfM option and no camera prior: neither is part of its id
    identity = runs[0].spec.identity()
    assert "stereo" in identity and "sfm" not in identity and "camera" not in identity


def test_the_report_chooses_a_technique_per_object_and_reconstruct_meshes_it(tank_study,
                                                                             capsys):
    assert main(["report", str(tank_study), "--format", "html"]) == 0
    output = load_study(tank_study).output
    best = json.loads((output / "report" / "best.json").read_text())
    # the water is a block like the set: only the technique is chosen
    assert set(best["configuration"]) == {"TECH"} and set(best["blocks"]) == {"CLAY", "SET"}
    assert set(best["per"]["levels"]) == {"plane", "amphora"}
    html = (output / "report" / "report.html").read_text()
    assert "points_per_100px" in html and "Per SET" in html
    capsys.readouterr()
    assert main(["reconstruct", str(tank_study)]) == 0
    printed = capsys.readouterr().out
    assert "plane in air" in printed and "amphora in water with 15 mg/l clay" in printed
    summary = json.loads((output / "reconstruction" / "stereo" / "summary.json").read_text())
    assert len(summary) == 4
    chosen = {level: choice["configuration"]["TECH"]
              for level, choice in best["per"]["levels"].items()}
    import open3d as o3d

    for model in summary:
        assert model["levels"]["TECH"] == chosen[model["set"]]
        mesh = o3d.io.read_triangle_mesh(str(Path(model["folder"]) / "mesh.ply"))
        if model["clay"] == "air":
            assert len(mesh.triangles) == model["faces"] > 1000
    assert main(["report", str(tank_study), "--format", "html"]) == 0
    assert "Final models" in (output / "report" / "report.html").read_text()


# --- a folder capture: doe synth's own layout, with a calibration file ---------------------

@pytest.fixture(scope="module")
def capture(tmp_path_factory) -> Path:
    """`doe synth --preset tank_plane` in air, and a rig calibration file from its truth."""
    folder = tmp_path_factory.mktemp("capture")
    assert main(["synth", str(folder / "plane"), "--preset", "tank_plane", "--size", SIZE,
                 "--clay", "air"]) == 0
    truth = json.loads((folder / "plane" / "truth.json").read_text())
    left, right = truth["devices"]["left"], truth["devices"]["right"]
    camera = {"image_size": left["size"], "distortion": [0.0] * 5}
    record = {"format": "sfm-doe-calibration/1",
              "cameras": {"left": {**camera, "camera_matrix": left["K"]},
                          "right": {**camera, "camera_matrix": right["K"]}},
              "stereo": {"R": right["R"], "T": right["t"]}}
    with open(folder / "rig.yaml", "w") as handle:
        YAML(typ="safe").dump(record, handle)
    mask = np.isfinite(np.load(folder / "plane" / "depth_left.npy"))
    import cv2

    cv2.imwrite(str(folder / "plane" / "mask.png"), (mask * 255).astype(np.uint8))
    return folder


def _folder_study(capture: Path, stereo: str) -> Path:
    return _study(capture, f"""
sets:
  plane: {{path: plane, stereo: {stereo}}}
factors:
  TECH: [ACTIVE]
""")


def test_a_folder_capture_runs_like_a_synthetic_one(capture, tmp_path, capsys):
    shutil.copytree(capture / "plane", tmp_path / "plane",
                    ignore=shutil.ignore_patterns("truth.json", "depth_*.npy"))
    shutil.copy(capture / "rig.yaml", tmp_path)
    study = _folder_study(tmp_path, "{calibration: rig.yaml, mask: mask.png, sample: plane}")
    capsys.readouterr()
    assert main(["validate", str(study)]) == 0
    assert "plane: stereo rig: passive pair and 18-frame sequences, calibration rig.yaml" \
        in capsys.readouterr().out
    assert main(["run", str(study)]) == 0
    row = _table(study).iloc[0]
    assert row["status"] == "ok" and row["coverage_pct"] > 50
    assert row["num_images"] == 36        # each camera's 18 frames, the pair not read
    # no reference surface: no error, but the best-fit plane's residual is measured
    assert np.isnan(row["error_abs_mm"]) and row["fit_rms_mm"] < 0.3
    # the same capture with the tank's truth beside it is measured against its surface
    (tmp_path / "truth").mkdir()
    shutil.copytree(capture / "plane", tmp_path / "truth" / "plane")
    shutil.copy(capture / "rig.yaml", tmp_path / "truth")
    with_truth = _folder_study(tmp_path / "truth", "{calibration: rig.yaml, mask: mask.png}")
    assert main(["run", str(with_truth)]) == 0
    assert _table(with_truth).iloc[0]["error_abs_mm"] < 0.3


def _error(study: Path, capsys) -> str:
    capsys.readouterr()
    assert main(["validate", str(study)]) != 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_a_stereo_set_without_calibration_is_one_error(capture, tmp_path, capsys):
    shutil.copytree(capture / "plane", tmp_path / "plane")
    message = _error(_folder_study(tmp_path, "{mask: mask.png}"), capsys)
    assert "sets.plane.stereo.calibration" in message and "needs its rig's calibration" \
        in message


def test_pattern_sequences_of_unequal_length_are_one_error(capture, tmp_path, capsys):
    shutil.copytree(capture / "plane", tmp_path / "plane")
    shutil.copy(capture / "rig.yaml", tmp_path)
    sorted((tmp_path / "plane" / "active").glob("right_*.png"))[-1].unlink()
    message = _error(_folder_study(tmp_path, "{calibration: rig.yaml}"), capsys)
    assert "unequal length" in message and "left has 18 images, right 17" in message


def test_a_calibration_of_another_image_size_is_one_error(capture, tmp_path, capsys):
    record = YAML(typ="safe").load((capture / "rig.yaml").read_text())
    for camera in record["cameras"].values():
        camera["image_size"] = [640, 480]
    with open(tmp_path / "rig.yaml", "w") as handle:
        YAML(typ="safe").dump(record, handle)
    shutil.copytree(capture / "plane", tmp_path / "plane")
    message = _error(_folder_study(tmp_path, "{calibration: rig.yaml}"), capsys)
    assert "calibrated on 640x480 images, the set's images are 240x180" in message


@pytest.mark.parametrize("factors, message", [
    ("TECH: [PASSIVE, LASER]", "unknown technique 'LASER'"),
    ("TECH: [{ACTIVE: {threshold: 2}}]", "threshold"),
    ("TECH: [{PASSIVE: {window: 9}}]", "PASSIVE has no parameter 'window'"),
    ("TECH: [PASSIVE]\n  CLAY: [air, murky]", "a CLAY level is clay in mg/l"),
    ("TECH: [PASSIVE]\n  CH: [RGB, G_raw]", "stereo matches in RGB, R, G, B"),
    ("TECH: [PASSIVE]\n  EN: [OR, ACE]", "EN levels act on SfM image sets"),
    ("CLAY: [air, 5]", "needs a TECH factor"),
])
def test_bad_stereo_factors_are_one_line(tmp_path, capsys, factors, message):
    study = _study(tmp_path, f"""
sets:
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}}}}}
factors:
  {factors}
""")
    with pytest.raises(StudyError, match=message):
        load_study(study)
    assert message in _error(study, capsys)


def test_tech_without_stereo_sets_and_mixed_sets_are_errors(tmp_path):
    with pytest.raises(StudyError, match="TECH levels belong to stereo sets"):
        load_study(_study(tmp_path, """
sets:
  floor: {synthetic: {preset: aerial_clean, images: 4, size: 160x120}}
factors:
  TECH: [PASSIVE]
"""))
    with pytest.raises(StudyError, match="all stereo sets or none"):
        load_study(_study(tmp_path, f"""
sets:
  floor: {{synthetic: {{preset: aerial_clean, images: 4, size: 160x120}}}}
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}}}}}
factors:
  TECH: [PASSIVE]
  SET: [floor, plane]
"""))


def test_a_calibration_made_in_air_biases_the_cloud_in_water(tmp_path):
    """Behind flat ports the water lengthens the focal lengths by its index: the rig's air
    calibration, used in the water, triangulates every point millimetres off."""
    study = _study(tmp_path, f"""
sets:
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}, seed: 2, clay: 5}}}}
factors:
  TECH: [ACTIVE]
  CALIB: [{{medium: {{synthetic: {{calibration: medium}}}}}}, {{air: {{synthetic: {{calibration: air}}}}}}]
""")
    assert main(["run", str(study), "-j", "2"]) == 0
    error = _table(study).set_index("CALIB")["error_mean_mm"]
    assert abs(error["medium"]) < 0.1 and abs(error["air"]) > 2.0



def _copy(capture: Path, folder: Path) -> Path:
    shutil.copytree(capture / "plane", folder / "plane")
    shutil.copy(capture / "rig.yaml", folder)
    return folder


def test_a_technique_needs_what_it_reads_and_a_sequence_must_be_whole(capture, tmp_path,
                                                                      capsys):
    folder = _copy(capture, tmp_path / "pair")
    shutil.rmtree(folder / "plane" / "active")
    message = _error(_folder_study(folder, "{calibration: rig.yaml}"), capsys)
    assert "sets.plane.stereo.active" in message and "reads the active images" in message
    folder = _copy(capture, tmp_path / "odd")
    for side in ("left", "right"):
        sorted((folder / "plane" / "active").glob(f"{side}_*.png"))[-1].unlink()
    message = _error(_folder_study(folder, "{calibration: rig.yaml}"), capsys)
    assert "17 active images per camera" in message and "an even count" in message


@pytest.mark.parametrize("stereo, message", [
    ("{calibration: rig.yaml, passive: 'p/{camera}.png'}", "names the pair by {cam} alone"),
    ("{calibration: rig.yaml, active: 'active/{cam}_{i}.png'}", "names the frames by {cam}"),
    ("{calibration: rig.yaml, active: 'a{index}/{cam}_{index}.png'}", "in the file name"),
])
def test_bad_file_patterns_are_one_line(capture, tmp_path, capsys, stereo, message):
    assert message in _error(_folder_study(_copy(capture, tmp_path), stereo), capsys)


@pytest.mark.parametrize("factors, message", [
    ("TECH: [PASSIVE]\n  CLAY: [5, 5.0]", "'5.0' is the same water as '5'"),
    ("TECH: [PASSIVE]\n  CLAY: [air, .inf]", "a CLAY level is clay in mg/l"),
    ("TECH: [PASSIVE, ACTIVE]\nselection: {per: TECH}", "per: a block the selection does not"),
])
def test_more_bad_stereo_factors(tmp_path, factors, message):
    with pytest.raises(StudyError, match=message):
        load_study(_study(tmp_path, f"""
sets:
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}}}}}
factors:
  {factors}
"""))


def test_both_calibrations_of_a_capture_share_its_rendered_folder(tmp_path):
    from doe.core.sets import synthetic_folder

    study = load_study(_study(tmp_path, f"""
sets:
  plane: {{synthetic: {{preset: tank_plane, size: {SIZE}}}}}
factors:
  TECH: [ACTIVE]
  CALIB: [{{medium: {{synthetic: {{calibration: medium}}}}}}, {{air: {{synthetic: {{calibration: air}}}}}}]
"""))
    medium, air = expand(study)
    assert medium.run_id != air.run_id and medium.spec.images != air.spec.images
    assert synthetic_folder(study.output, medium.spec.synthetic) == \
        synthetic_folder(study.output, air.spec.synthetic)


def test_a_stereo_result_of_a_large_rig_is_never_taken_for_a_stale_sfm_one(tmp_path):
    from runners.store import stored_state, write_result

    write_result(tmp_path, {"run_id": "a" * 16, "status": "ok", "width": 4000,
                            "height": 3000, "coverage_pct": 80.0, "points_per_100px": 40.0})
    statuses, stale = stored_state(tmp_path)
    assert statuses == {"a" * 16: "ok"} and not stale


def test_options_of_an_sfm_model_are_one_line_on_a_stereo_study(tank_study, capsys):
    capsys.readouterr()
    assert main(["reconstruct", str(tank_study), "--markers", "4x4_50:0.1m"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--markers builds an SfM model" in err[0]
