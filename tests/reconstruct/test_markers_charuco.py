"""A ChArUco board as the final model's scale: `doe reconstruct --markers charuco:…`.

End to end: a 5x7 board of 80 mm squares rendered on the floor of a clear-water aerial set (12
images, 1024×768, as tests/reconstruct/test_markers.py's set), its corners found by id in the
model's images, triangulated in the sparse model (real pycolmap SfM), every two neighbouring
ones a scale bar. One reconstruction (sparse only) for the module; the CLI tests reuse it.
Then small cases with the answer known: the spec, the bars, the printed lines.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pycolmap
import pytest

from doe.cli import main
from doe.cli.control_text import markers_text
from doe.core.errors import DoeError
from doe.core.markers import BoardSpec, parse_markers
from doe.core.study import load_study
from reconstruct import Options, accuracy, reconstruct
from reconstruct.board_detect import neighbour_pairs
from reconstruct.control import board_bars
from reconstruct.marker_points import Corner
from scenes.presets import validate_spec

from .conftest import write_study

STUDY = """\
name: charuco
seed: 3
sets:
  a: {synthetic: {preset: aerial_clean, images: 12, size: 1024x768, turbidity: clear, seed: 1,
                  charuco: {squares: [5, 7], square: 0.08, marker: 0.06, spread: 0.3}}}
factors:
  EN: [OR, CLAHE]
  PYR: [0, 1]
"""
CONFIG = "EN=OR,PYR=0"
BOARD = "charuco:5x7:80mm"      # the marker side left to its default, 3/4 of the square: 60 mm


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(study file, output folder, the set's folder) after a reconstruction with the board."""
    path = write_study(tmp_path_factory.mktemp("charuco"), STUDY)
    out = Path(reconstruct(load_study(path), Options(config=CONFIG, dense="none",
                                                     markers=BOARD))["out_dir"])
    manifest = json.loads((out / "images.json").read_text())
    set_dir = Path(next(iter(manifest["images"].values()))["source"]).parents[1]
    return path, out, set_dir


def _record(out: Path) -> dict:
    return json.loads((out / "stages" / "markers.json").read_text())


def test_the_board_corners_are_found_and_located(built):
    _, out, _ = built
    record = _record(out)
    assert record["board"]["squares"] == [5, 7] and record["board"]["square_m"] == 0.08
    # the set's views see every corner of the board at least twice
    assert record["located"] == list(range(24))
    assert len(record["scale"]["bars"]) == 38          # 4 x 5 along the rows, 3 x 6 down


def test_the_board_scale_is_right_within_half_a_percent(built):
    _, out, set_dir = built
    true_scale = accuracy.alignment(pycolmap.Reconstruction(out / "sparse"),
                                    set_dir / "ground_truth")[0]
    scale = _record(out)["scale"]
    error = scale["factor"] / true_scale - 1
    print(f"board scale error {100 * error:+.3f} %, SD of the bars {scale['sd_pct']:.3f} %")
    assert abs(error) < 0.005
    assert scale["sd_pct"] < 1.0
    assert max(abs(bar["residual_m"]) for bar in scale["bars"]) < 0.001


def test_the_scaled_model_measures_the_board_across(built):
    # independent of the cameras: the true distance between far corners (up to 0.5 m, several
    # squares, so not what the bars measured) against the scaled model's
    _, out, set_dir = built
    factor = _record(out)["scale"]["factor"]
    located = json.loads((out / "markers.json").read_text())["corners"]
    truth = json.loads((set_dir / "scene.json").read_text())["charuco"]
    for a, b in itertools.combinations((0, 3, 20, 23), 2):
        model = factor * np.linalg.norm(np.subtract(located[str(a)][0]["xyz"],
                                                    located[str(b)][0]["xyz"]))
        ratio = model / np.linalg.norm(np.subtract(truth[str(a)], truth[str(b)]))
        assert abs(ratio - 1) < 0.005, (a, b, ratio)


def test_the_metric_copy_is_scaled_by_the_board(built):
    _, out, _ = built
    record = json.loads((out / "metric" / "scale.json").read_text())
    assert record["source"] == "markers" and record["factor"] == _record(out)["scale"]["factor"]


def _run(path: Path, out: Path, *extra) -> int:
    return main(["reconstruct", str(path), "--config", CONFIG, "--dense", "none",
                 "--out", str(out), *extra])


def _one_error(capsys) -> str:
    captured = capsys.readouterr()
    assert len(captured.err.strip().splitlines()) == 1 and "Traceback" not in captured.err
    return captured.err.strip()


def test_the_command_prints_the_board_scale_and_a_summary(built, capsys):
    path, out, _ = built
    assert _run(path, out, "--markers", BOARD) == 0
    text = capsys.readouterr().out
    assert "ChArUco board charuco:5x7:0.08m:0.06m:4x4_50: 24 of 24 corners seen located" in text
    assert "scale from 38 neighbouring corner pairs of 0.08 m: ×" in text
    assert "  pair residuals (mm): RMS " in text and "; largest " in text


def test_a_board_with_a_control_file_is_one_error_before_any_work(built, capsys, tmp_path):
    path, _, _ = built
    gcp = tmp_path / "gcp.csv"
    gcp.write_text("id,x,y,z\n0,0,0,0\n1,1,0,0\n2,0,1,0\n")
    fresh = tmp_path / "fresh"
    assert _run(path, fresh, "--markers", BOARD, "--gcp", str(gcp)) == 1
    assert not (fresh / "sparse").exists()
    assert _one_error(capsys) == (
        "Error: --gcp is for square markers (--markers DICT[:SIZE]), whose centres it names; "
        "the ChArUco board charuco:5x7:0.08m:0.06m:4x4_50 gives the scale only")


@pytest.mark.parametrize("spec, message", [
    ("charuco:5by7:80mm", "Error: --markers: a ChArUco board is "
                          "charuco:COLSxROWS:SQUARE[:MARKER[:DICT]], e.g. charuco:5x7:30mm; "
                          "got 'charuco:5by7:80mm'"),
    ("charuco:5x7", "Error: --markers: a ChArUco board is charuco:COLSxROWS:SQUARE"),
    ("charuco:5x7:80mm:90mm", "Error: --markers charuco:5x7:80mm:90mm: a marker lies inside a "
                              "square, so its side must be smaller than the square's (0.08 m)"),
    ("charuco:5x7:80mm:60mm:4x4_5", "Error: --markers: unknown marker dictionary '4x4_5'"),
])
def test_a_bad_board_spec_is_one_error_before_any_work(built, capsys, tmp_path, spec, message):
    path, _, _ = built
    assert _run(path, tmp_path / "new", "--markers", spec) == 1
    assert _one_error(capsys).startswith(message)
    assert not (tmp_path / "new").exists()


# ---- small cases ----------------------------------------------------------------------------

@pytest.mark.parametrize("text, spec", [
    ("charuco:5x7:30mm", BoardSpec((5, 7), 0.03, 0.0225, "4x4_50")),
    ("ChArUco:5X7:3cm:22mm:DICT_5X5_100", BoardSpec((5, 7), 0.03, 0.022, "5x5_100")),
    ("charuco:8x6:0.05m:0.04m:apriltag_36h11", BoardSpec((8, 6), 0.05, 0.04, "apriltag_36h11")),
])
def test_a_board_spec_parses_and_writes_itself_back(text, spec):
    parsed = parse_markers(text)
    assert parsed.squares == spec.squares and parsed.dictionary == spec.dictionary
    assert parsed.size == pytest.approx(spec.size)
    assert parsed.marker == pytest.approx(spec.marker)
    assert parse_markers(parsed.text()) == parsed


@pytest.mark.parametrize("text, message", [
    ("charuco:3x3:30mm", "--markers charuco:3x3:30mm: 4 inner corner(s); a view needs 6"),
    ("charuco:12x12:30mm", "--markers charuco:12x12:30mm: a 12x12 board holds 72 markers, the "
                           "dictionary 4x4_50 50"),
    ("charuco:5x7:big", "--markers: expected a marker size such as 0.15m"),
    ("charuco:5x7:30mm:22mm:4x4_50:x", "--markers: a ChArUco board is"),
])
def test_bad_board_specs_name_the_option_in_one_line(text, message):
    with pytest.raises(DoeError) as error:
        parse_markers(text)
    assert str(error.value).startswith(message) and "\n" not in str(error.value)


def test_the_bars_are_the_neighbouring_corners():
    board = parse_markers("charuco:4x3:10mm").board()          # 3 x 2 inner corners
    assert neighbour_pairs(board) == [(0, 1), (0, 3), (1, 2), (1, 4), (2, 5), (3, 4), (4, 5)]


def test_board_bars_take_the_pairs_both_of_whose_corners_were_located():
    # corners on a 2-unit grid, corner 5 one unit too far right: its two bars are long
    grid = {i: np.array([2.0 * (i % 3), 2.0 * (i // 3), 0]) for i in range(6)}
    grid[5] = grid[5] + [1, 0, 0]
    points = {i: Corner(p, ("a", "b"), 0.1) for i, p in grid.items()}
    points[3] = None
    pairs = neighbour_pairs(parse_markers("charuco:4x3:10mm").board())
    found = board_bars(points, pairs, 0.01)
    assert [bar["corners"] for bar in found["bars"]] == [[0, 1], [1, 2], [1, 4], [2, 5], [4, 5]]
    lengths = [2, 2, 2, np.hypot(1, 2), 3]
    assert found["factor"] == pytest.approx(np.mean([0.01 / n for n in lengths]))
    with pytest.raises(DoeError, match="no two neighbouring board corners.*located: 0, 1"):
        board_bars({0: points[0], 1: points[1]}, [(1, 2)], 0.01)


def _board_record(count: int) -> dict:
    bars = [{"corners": [i, i + 1], "model_length": 1.0, "residual_m": 1e-4 * (i - 2)}
            for i in range(count)]
    return {"markers": {"markers": "charuco:5x7:0.03m:0.0225m:4x4_50", "board": {},
                        "seen": {"0": ["a"], "1": ["a", "b"]}, "located": [1],
                        "scale": {"factor": 0.03, "sd_pct": 0.12, "size": 0.03, "bars": bars}}}


def test_few_pairs_are_each_printed_and_many_summarised():
    few = markers_text(_board_record(3))
    assert few.splitlines()[1:] == [
        "ChArUco board charuco:5x7:0.03m:0.0225m:4x4_50: 1 of 2 corners seen located in the "
        "model",
        "scale from 3 neighbouring corner pairs of 0.03 m: ×0.03 (SD 0.12 %)",
        "  pair residuals (mm) by corners: 0-1: -0.20, 1-2: -0.10, 2-3: +0.00"]
    many = markers_text(_board_record(40)).splitlines()[-1]
    assert many.startswith("  pair residuals (mm): RMS ")
    assert many.endswith("; largest 39-40: +3.70, 38-39: +3.60, 37-38: +3.50")


def test_a_synthetic_set_validates_its_board():
    # the marker side defaults as in --markers: 3/4 of the square
    params = validate_spec({"preset": "aerial_clean", "charuco": {"square": 0.08}})
    assert {**params["charuco"], "marker": round(params["charuco"]["marker"], 9)} == {
        "dictionary": "4x4_50", "marker": 0.06, "spread": 0.3, "square": 0.08, "squares": [5, 7]}
    assert validate_spec(params) == params
    assert "charuco" not in validate_spec({"preset": "aerial_clean"})
    with pytest.raises(ValueError, match="charuco.sqare: unknown parameter"):
        validate_spec({"charuco": {"sqare": 0.08}})
