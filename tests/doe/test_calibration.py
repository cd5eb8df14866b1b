"""`doe calibrate` on the checkerboard generator's own views (in air), and a set's camera prior
from the file it writes."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from ruamel.yaml import YAML

from doe.cli import main
from doe.core.study import load_study
from runners.plan import set_camera
from runners.steps.dataset import camera_prior
from scenes.checkerboard import Board, CameraTruth, Rig, write_checkerboard_set

CAMERA = CameraTruth(size=(640, 480), focal_px=600.0, k1=-0.12)
RIG_BOARD = Board(inner_corners=(9, 6), square_m=0.02)   # 60 mm baseline: a 0.2 m board


@pytest.fixture(scope="module")
def single(tmp_path_factory) -> Path:
    """Twelve views of an 8 mm board by one camera with barrel distortion (k1 = -0.12)."""
    return write_checkerboard_set(tmp_path_factory.mktemp("cal") / "single", camera=CAMERA,
                                  board=Board(square_m=0.008), views=12, seed=3).folder


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> Path:
    """Ten pairs by a distortion-free rig, 60 mm baseline, cameras turned 4° inwards."""
    return write_checkerboard_set(tmp_path_factory.mktemp("cal") / "rig",
                                  camera=CameraTruth(k1=0.0), board=RIG_BOARD, views=10,
                                  rig=Rig(baseline_m=0.06, convergence_deg=4.0), seed=5).folder


def _read(path: Path) -> dict:
    return YAML(typ="safe").load(path.read_text())


def _relative_error(value: float, truth: float) -> float:
    return abs(value - truth) / abs(truth)


def test_one_camera_within_half_a_percent(single, tmp_path, capsys):
    out = tmp_path / "cal" / "camera.yaml"
    assert main(["calibrate", str(single), "--board", "9x6", "--square", "8mm",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "RMS reprojection error" in printed and "view_11.png" in printed
    camera = _read(out)["cameras"]["camera"]
    truth = CAMERA.matrix
    matrix = np.array(camera["camera_matrix"])
    for row, col in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert _relative_error(matrix[row, col], truth[row, col]) < 0.005, (row, col, matrix)
    assert camera["rms_px"] < 0.5
    assert max(camera["view_errors_px"].values()) < 0.5 and camera["outliers"] == []
    assert camera["distortion"][0] == pytest.approx(CAMERA.k1, abs=0.01)
    assert camera["image_size"] == [640, 480]


def test_one_colour_channel(single, tmp_path):
    out = tmp_path / "green.yaml"
    assert main(["calibrate", str(single), "--board", "9x6", "--square", "0.8cm",
                 "--channel", "g", "--out", str(out)]) == 0
    record = _read(out)
    assert record["channel"] == "G"
    fx = record["cameras"]["camera"]["camera_matrix"][0][0]
    assert _relative_error(fx, CAMERA.focal_px) < 0.005


def test_rig_baseline_within_half_a_percent(rig, capsys):
    assert main(["calibrate", str(rig), "--board", "9x6", "--square", "20mm",
                 "--stereo", "left", "right"]) == 0
    assert "baseline" in capsys.readouterr().out
    record = _read(rig / "calibration.yaml")
    stereo = record["stereo"]
    assert _relative_error(stereo["baseline_m"], 0.06) < 0.005
    assert stereo["rms_px"] < 0.5
    rotation_truth, translation_truth = Rig(baseline_m=0.06, convergence_deg=4.0).extrinsics()
    angle = np.degrees(np.arccos((np.trace(np.array(stereo["R"]).T @ rotation_truth) - 1) / 2))
    assert angle < 0.2
    assert np.allclose(stereo["T"], translation_truth, atol=0.001)
    for side in ("left", "right"):
        matrix = np.array(record["cameras"][side]["camera_matrix"])
        truth = CameraTruth(k1=0.0).matrix
        for row, col in ((0, 0), (1, 1), (0, 2), (1, 2)):
            assert _relative_error(matrix[row, col], truth[row, col]) < 0.005, (side, matrix)


def test_a_view_without_the_board_is_named_and_left_out(single, tmp_path, capsys):
    folder = tmp_path / "views"
    shutil.copytree(single, folder)
    blank = np.full((480, 640, 3), 110, np.uint8)
    cv2.imwrite(str(folder / "view_04.png"), blank)
    assert main(["calibrate", str(folder), "--board", "9x6", "--square", "8mm"]) == 0
    captured = capsys.readouterr()
    assert f"Warning: no 9x6 checkerboard found in {folder / 'view_04.png'}" in captured.err
    errors = _read(folder / "calibration.yaml")["cameras"]["camera"]["view_errors_px"]
    assert len(errors) == 11 and "view_04.png" not in errors


def test_fewer_than_three_views_is_one_error(single, tmp_path, capsys):
    folder = tmp_path / "two"
    folder.mkdir()
    for name in ("view_00.png", "view_01.png"):
        shutil.copy(single / name, folder / name)
    assert main(["calibrate", str(folder), "--board", "9x6", "--square", "8mm"]) == 1
    err = capsys.readouterr().err
    assert err == (f"Error: a 9x6 checkerboard was found in 2 image(s) of {folder}; "
                   f"calibration needs at least 3\n")
    assert not (folder / "calibration.yaml").exists()


@pytest.mark.parametrize("option, value, message", [
    ("--board", "9by6", "Error: --board '9by6': give the inner corners as COLSxROWS, e.g. 9x6, "
                        "or a ChArUco board as charuco:COLSxROWS"),
    ("--square", "8", "Error: --square '8': give a length with its unit, e.g. 8mm, 2.5cm or "
                      "0.025m"),
])
def test_bad_options_are_one_line(single, capsys, option, value, message):
    args = {"--board": "9x6", "--square": "8mm", option: value}
    assert main(["calibrate", str(single), *[x for kv in args.items() for x in kv]]) == 1
    assert capsys.readouterr().err == message + "\n"


STUDY = """\
name: calibrated
sets:
  s1: {{path: images, camera: {camera}}}
factors:
  EN: [OR]
  PYR: [0, 1]
"""


def _study(tmp_path: Path, single: Path, camera: str, size=(640, 480)) -> Path:
    images = tmp_path / "images"
    images.mkdir(exist_ok=True)
    for name in ("view_00.png", "view_01.png", "view_02.png"):
        image = cv2.imread(str(single / name))
        cv2.imwrite(str(images / name), cv2.resize(image, size))
    path = tmp_path / "study.yaml"
    path.write_text(STUDY.format(camera=camera))
    return path


@pytest.fixture(scope="module")
def calibration_file(single, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("file") / "calibration.yaml"
    assert main(["calibrate", str(single), "--board", "9x6", "--square", "8mm",
                 "--out", str(out)]) == 0
    return out


def test_study_prior_from_a_calibration_file(single, calibration_file, tmp_path):
    study = load_study(_study(tmp_path, single, f"{{calibration: {calibration_file}}}"))
    camera = study.sets["s1"].camera
    matrix = np.array(_read(calibration_file)["cameras"]["camera"]["camera_matrix"])
    distortion = _read(calibration_file)["cameras"]["camera"]["distortion"]
    assert camera["model"] == "OPENCV"
    # COLMAP's pixel origin is the first pixel's corner, OpenCV's its centre
    assert camera["params"] == pytest.approx([matrix[0, 0], matrix[1, 1], matrix[0, 2] + 0.5,
                                              matrix[1, 2] + 0.5, *distortion[:4]])
    spec = SimpleNamespace(set="s1", raw=None, fusion=None)
    sources = [study.sets["s1"].folder / name for name in study.sets["s1"].images]
    model, width, height, params = set_camera(study, spec, sources)
    assert (model, width, height) == ("OPENCV", 640, 480)
    halved = camera_prior((model, width, height, params), (320, 240)).params   # PYR 1
    assert halved[:4] == pytest.approx(np.array(params[:4]) / 2)
    assert halved[4:] == pytest.approx(params[4:])


def test_a_model_with_one_focal_length_takes_the_mean(single, calibration_file, tmp_path):
    camera = f"{{calibration: {calibration_file}, model: SIMPLE_RADIAL}}"
    prior = load_study(_study(tmp_path, single, camera)).sets["s1"].camera
    matrix = np.array(_read(calibration_file)["cameras"]["camera"]["camera_matrix"])
    assert prior["params"][0] == pytest.approx((matrix[0, 0] + matrix[1, 1]) / 2)
    assert len(prior["params"]) == 4


def test_calibration_of_another_size_is_one_error(single, calibration_file, tmp_path, capsys):
    path = _study(tmp_path, single, f"{{calibration: {calibration_file}}}", size=(800, 600))
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err == (
        f"Error: {path}:3: sets.s1.camera.calibration: {calibration_file} was calibrated on "
        f"640x480 images, the set's images are 800x600 ({tmp_path / 'images' / 'view_00.png'})\n")


@pytest.mark.parametrize("camera, message", [
    ("{calibration: nope.yaml}", "no calibration file {tmp}/nope.yaml"),
    ("{calibration: study.yaml}", "{tmp}/study.yaml: not a calibration file written by doe "
                                  "calibrate (format: sfm-doe-calibration/1)"),
    ("{calibration: CAL, focal_length_px: 500}", "`calibration` gives the camera; leave "
                                                 "`focal_length_px` out"),
    ("{calibration: CAL, model: FULL_OPENCV}", "a calibration fills SIMPLE_PINHOLE, "
                                               "SIMPLE_RADIAL, RADIAL, PINHOLE, OPENCV, not "
                                               "FULL_OPENCV"),
])
def test_bad_calibration_prior_is_one_line(single, calibration_file, tmp_path, capsys, camera,
                                           message):
    path = _study(tmp_path, single, camera.replace("CAL", str(calibration_file)))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"Error: {path}:3: sets.s1.camera.")
    assert err.rstrip("\n").endswith(message.format(tmp=tmp_path)), err
    assert err.count("\n") == 1
