"""`doe calibrate --board charuco:5x7` on synthetic ChArUco views (cv2.aruco's own board image
mapped onto the board's plane): one camera, a rig whose pairs are matched by corner id, a view
without the board, and the options' errors."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from ruamel.yaml import YAML

from doe.cli import main
from doe.core.calibration import read_view
from doe.core.calibration_boards import BoardCorners, board_from_options
from scenes.charuco import CharucoTarget
from scenes.checkerboard import CameraTruth, Rig, write_checkerboard_set

CAMERA = CameraTruth(size=(640, 480), focal_px=600.0, k1=-0.12)
TARGET = CharucoTarget(squares=(5, 7), square_m=0.03, marker_m=0.022, dictionary="DICT_4X4_50")
OPTIONS = ["--board", "charuco:5x7", "--square", "30mm", "--marker", "22mm"]
RIG = Rig(baseline_m=0.06, convergence_deg=4.0)


@pytest.fixture(scope="module")
def single(tmp_path_factory) -> Path:
    """Twelve views of the 5x7 board (150 × 210 mm) by one camera with k1 = -0.12."""
    return write_checkerboard_set(tmp_path_factory.mktemp("charuco") / "single", camera=CAMERA,
                                  board=TARGET, views=12, seed=3).folder


@pytest.fixture(scope="module")
def rig(tmp_path_factory) -> Path:
    """Ten pairs by a distortion-free rig (60 mm baseline, 4° inwards). In view_03 the right
    camera has the board's first column of squares hidden, so the pair shares only some; in
    view_07 the left camera sees the board's first three columns of squares only (and so the
    corners of the first two columns: a corner needs the markers beside it), the right camera
    its last three (the last two columns of corners): each finds the board, the two share no
    corner."""
    views = write_checkerboard_set(tmp_path_factory.mktemp("charuco") / "rig",
                                   camera=CameraTruth(k1=0.0), board=TARGET, views=10, rig=RIG,
                                   seed=5)
    square = TARGET.square_m
    _hide(views, "right", 3, -0.05, 0.045)
    _hide(views, "left", 7, 3 * square, 0.2)
    _hide(views, "right", 7, -0.05, 2 * square)
    return views.folder


def _hide(views, side: str, index: int, low_x: float, high_x: float) -> None:
    """Paint the background over the strip of the board from x = low_x to high_x (metres in
    the board's plane) in one image, where the truth's pose puts it."""
    rvec, tvec = (np.array(v) for v in views.poses[index])
    if side == "right":
        rotation, translation = RIG.extrinsics()
        rvec = cv2.Rodrigues(rotation @ cv2.Rodrigues(rvec)[0])[0].ravel()
        tvec = rotation @ tvec + translation
    strip = np.array([[low_x, -0.05, 0], [high_x, -0.05, 0], [high_x, 0.26, 0],
                      [low_x, 0.26, 0]])
    corners, _ = cv2.projectPoints(strip, rvec, tvec, views.camera.matrix,
                                   views.camera.distortion)
    path = views.folder / side / views.names[index]
    image = cv2.imread(str(path))
    cv2.fillPoly(image, [np.rint(corners.reshape(-1, 2)).astype(np.int32)],
                 image[0, 0].tolist())
    cv2.imwrite(str(path), image)


def _read(path: Path) -> dict:
    return YAML(typ="safe").load(path.read_text())


def _relative_error(value: float, truth: float) -> float:
    return abs(value - truth) / abs(truth)


def test_one_camera_within_half_a_percent(single, tmp_path, capsys):
    out = tmp_path / "charuco.yaml"
    assert main(["calibrate", str(single), *OPTIONS, "--out", str(out)]) == 0
    assert "RMS reprojection error" in capsys.readouterr().out
    record = _read(out)
    assert record["board"] == {"type": "charuco", "squares": [5, 7], "square_m": 0.03,
                               "marker_m": 0.022, "dictionary": "DICT_4X4_50"}
    camera = record["cameras"]["camera"]
    matrix, truth = np.array(camera["camera_matrix"]), CAMERA.matrix
    # measured: fx +0.13 %, fy +0.16 %, cx -0.29 %, cy -0.13 %; RMS 0.07 px
    for row, col in ((0, 0), (1, 1), (0, 2), (1, 2)):
        assert _relative_error(matrix[row, col], truth[row, col]) < 0.005, (row, col, matrix)
    assert camera["rms_px"] < 0.5 and camera["outliers"] == []
    assert camera["distortion"][0] == pytest.approx(CAMERA.k1, abs=0.01)
    assert len(camera["view_errors_px"]) == 12


def test_a_view_without_the_board_is_named_and_left_out(single, tmp_path, capsys):
    folder = tmp_path / "views"
    shutil.copytree(single, folder)
    cv2.imwrite(str(folder / "view_04.png"), np.full((480, 640, 3), 110, np.uint8))
    assert main(["calibrate", str(folder), *OPTIONS]) == 0
    err = capsys.readouterr().err
    assert err == f"Warning: no 5x7 ChArUco board found in {folder / 'view_04.png'}; left out\n"
    errors = _read(folder / "calibration.yaml")["cameras"]["camera"]["view_errors_px"]
    assert len(errors) == 11 and "view_04.png" not in errors


def test_a_rig_matched_by_corner_ids(rig, capsys):
    board = board_from_options("charuco:5x7", "30mm", "22mm")
    seen = {side: board.find(read_view(rig / side / "view_03.png", None)).ids
            for side in ("left", "right")}
    # the first column's 6 hidden and, their markers cut, the second's: 12 of 24 measured
    assert len(seen["left"]) == 24 and set(seen["right"]) < set(seen["left"])
    assert 6 <= len(seen["right"]) <= 18
    assert main(["calibrate", str(rig), *OPTIONS, "--stereo", "left", "right"]) == 0
    captured = capsys.readouterr()
    assert "baseline" in captured.out
    assert captured.err == ("Warning: view_07.png: the two cameras share fewer than 6 corners "
                            "of the board; left out of the rig\n")
    record = _read(rig / "calibration.yaml")
    stereo = record["stereo"]
    assert "view_03.png" in stereo["view_errors_px"]   # the pair with part of the board
    assert "view_07.png" not in stereo["view_errors_px"]
    assert all("view_07.png" in record["cameras"][side]["view_errors_px"]
               for side in ("left", "right"))
    assert _relative_error(stereo["baseline_m"], RIG.baseline_m) < 0.005
    assert stereo["rms_px"] < 0.5
    rotation_truth, translation_truth = RIG.extrinsics()
    angle = np.degrees(np.arccos((np.trace(np.array(stereo["R"]).T @ rotation_truth) - 1) / 2))
    assert angle < 0.2
    assert np.allclose(stereo["T"], translation_truth, atol=0.001)
    for side in ("left", "right"):
        matrix = np.array(record["cameras"][side]["camera_matrix"])
        for row, col in ((0, 0), (1, 1), (0, 2), (1, 2)):
            truth = CameraTruth(k1=0.0).matrix[row, col]
            assert _relative_error(matrix[row, col], truth) < 0.005, (side, matrix)


def test_a_pair_is_cut_to_the_corners_both_views_show():
    def corners(ids):
        ids = np.array(ids)
        return BoardCorners(ids[:, None, None] * np.ones((1, 1, 2), np.float32),
                            ids[:, None] * np.ones((1, 3), np.float32), ids)
    left, right = corners([0, 2, 3, 5, 8]).shared_with(corners([1, 2, 5, 8, 9]))
    assert left.ids.tolist() == right.ids.tolist() == [2, 5, 8]
    assert left.image_points[:, 0, 0].tolist() == [2, 5, 8]
    assert right.object_points[:, 0].tolist() == [2, 5, 8]


@pytest.mark.parametrize("options, message", [
    (["--board", "charuco:5x7", "--square", "30mm"],
     "--board 'charuco:5x7': give the markers' side with --marker, e.g. --marker 22mm"),
    (["--board", "charuco:5by7", "--square", "30mm", "--marker", "22mm"],
     "--board 'charuco:5by7': give a ChArUco board's squares as charuco:COLSxROWS, e.g. "
     "charuco:5x7"),
    (["--board", "charuco:3x3", "--square", "30mm", "--marker", "22mm"],
     "--board 'charuco:3x3': 4 inner corner(s); a view needs 6, so give at least 3x4 squares"),
    (["--board", "charuco:5x7", "--square", "30mm", "--marker", "30mm"],
     "--marker 30mm: a marker lies inside a square, so it must be smaller than --square 30mm"),
    (["--board", "charuco:5x7", "--square", "30mm", "--marker", "22"],
     "--marker '22': give a length with its unit, e.g. 8mm, 2.5cm or 0.025m"),
    (["--board", "charuco:12x12", "--square", "30mm", "--marker", "22mm"],
     "--dictionary DICT_4X4_50: a 12x12 board holds 72 markers, the dictionary 50"),
    (["--board", "9x6", "--square", "8mm", "--marker", "6mm"],
     "--marker is for a ChArUco board (--board charuco:COLSxROWS); --board '9x6' is a "
     "checkerboard"),
])
def test_bad_charuco_options_are_one_line(single, tmp_path, capsys, options, message):
    out = tmp_path / "never.yaml"
    assert main(["calibrate", str(single), *options, "--out", str(out)]) == 1
    assert capsys.readouterr().err == f"Error: {message}\n"
    assert not out.exists()


def test_an_unknown_dictionary_is_one_line(single, tmp_path, capsys):
    out = tmp_path / "never.yaml"
    assert main(["calibrate", str(single), *OPTIONS, "--dictionary", "DICT_9X9_50",
                 "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("Error: --dictionary 'DICT_9X9_50': not one of cv2.aruco's "
                          "dictionaries (DICT_4X4_100, ")
    assert err.count("\n") == 1 and not out.exists()
