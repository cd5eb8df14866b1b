"""`doe calibrate --stereo` on the tank rig's checkerboard views (doe synth --preset
tank_calibration), traced through its ports: in air, and in water behind a flat port and a
dome port. 12 views of 640x480 per camera, an 11x8 board of 25 mm squares."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from ruamel.yaml import YAML

from doe.cli import main
from scenes.housing import FlatPort
from scenes.tank_calibration import write_tank_calibration_set
from scenes.tank_rig import RigSpec, effective_focal
from scenes.tank_water import N_WATER

BOARD_OPTIONS = ["--board", "11x8", "--square", "25mm", "--stereo", "left", "right"]
SIDES = ("left", "right")


def _calibrated(folder: Path) -> dict:
    assert main(["calibrate", str(folder), *BOARD_OPTIONS]) == 0
    record = YAML(typ="safe").load((folder / "calibration.yaml").read_text())
    return {"record": record, "truth": json.loads((folder / "truth.json").read_text())}


@pytest.fixture(scope="module")
def in_air(tmp_path_factory) -> dict:
    """The rig as built (flat ports) out of the water."""
    folder = tmp_path_factory.mktemp("tank") / "air"
    write_tank_calibration_set(folder, RigSpec(port="flat"), in_water=False)
    return _calibrated(folder)


@pytest.fixture(scope="module")
def flat_in_water(tmp_path_factory) -> dict:
    """The same rig in water, made by the command itself."""
    folder = tmp_path_factory.mktemp("tank") / "flat"
    assert main(["synth", str(folder), "--preset", "tank_calibration", "--clay", "0",
                 "--port", "flat"]) == 0
    return _calibrated(folder)


@pytest.fixture(scope="module")
def dome_in_water(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("tank") / "dome"
    write_tank_calibration_set(folder, RigSpec(port="dome"), in_water=True)
    return _calibrated(folder)


def _matrix(calibration: dict, side: str) -> np.ndarray:
    return np.array(calibration["record"]["cameras"][side]["camera_matrix"])


def _relative_error(value: float, truth: float) -> float:
    return abs(value - truth) / abs(truth)


def _apparent_baseline(truth: dict, shift_m: float) -> float:
    """The baseline between the two cameras' apparent centres of projection, each moved by
    shift_m along its own optical axis (forward positive)."""
    rotation, translation = np.array(truth["rig"]["R"]), np.array(truth["rig"]["T"])
    right_centre = -rotation.T @ translation
    return float(np.linalg.norm(right_centre + shift_m * (rotation[2] - [0.0, 0.0, 1.0])))


def test_the_tank_rig_in_air(in_air):
    """Focal length and principal point within 0.5 % of the lens's, the rig's geometry as
    built. Behind flat glass even in air the rays no longer meet in the lens's centre: near
    the axis they seem to come from g (1 - 1/n_glass) = 3.3 mm further forward, which brings
    the converging cameras' apparent centres 2.0 mm closer (617.97 mm; measured 618.02)."""
    record, truth = in_air["record"], in_air["truth"]
    lens = np.array(truth["camera_matrix"])
    for side in SIDES:
        matrix = _matrix(in_air, side)
        # measured: fx, fy within 0.03 %, the principal point within 0.18 %
        for row, col in ((0, 0), (1, 1), (0, 2), (1, 2)):
            assert _relative_error(matrix[row, col], lens[row, col]) < 0.005, (side, matrix)
        assert record["cameras"][side]["rms_px"] < 0.5
        assert abs(record["cameras"][side]["distortion"][0]) < 0.05
    stereo = record["stereo"]
    assert stereo["rms_px"] < 0.5
    assert _relative_error(stereo["baseline_m"], truth["rig"]["baseline_m"]) < 0.005
    port = FlatPort()
    glass_shift = port.glass_m * (1 - 1 / port.n_glass)
    assert stereo["baseline_m"] == pytest.approx(_apparent_baseline(truth, glass_shift),
                                                 abs=0.0005)
    rotation = np.array(stereo["R"])
    angle = np.degrees(np.arccos((np.trace(rotation.T @ np.array(truth["rig"]["R"])) - 1) / 2))
    assert angle < 0.1


def test_a_flat_port_in_water_lengthens_the_focal_length_by_the_waters_index(in_air,
                                                                             flat_in_water):
    """fx in water / fx in air is the paraxial n: measured 1.3329 and 1.3326 (n = 1.333:
    -0.006 % and -0.027 %; within 0.1 % over three seeds), so within 0.5 % is asked; the port's
    pincushion shows in k1 (0.37 measured, about 0 in air). The principal point is not asked
    for: behind the flat port it came out up to 0.9 % off (the rays in water meet in no one
    point, and the focal length is longer)."""
    for side in SIDES:
        ratio = _matrix(flat_in_water, side)[0, 0] / _matrix(in_air, side)[0, 0]
        assert ratio == pytest.approx(N_WATER, rel=0.005), side
        paraxial = effective_focal(_matrix(in_air, side)[0, 0], "flat", in_water=True)
        assert _matrix(flat_in_water, side)[0, 0] == pytest.approx(paraxial, rel=0.005)
        assert flat_in_water["record"]["cameras"][side]["distortion"][0] > 0.2
    # near the axis the rays in water seem to come from d (1 - n) + g (1 - n / n_glass)
    # = -8.9 mm, behind the lens: the calibrated baseline grows by 5.5 mm (625.53 mm;
    # measured 625.57)
    port = FlatPort()
    shift = port.distance_m * (1 - N_WATER) + port.glass_m * (1 - N_WATER / port.n_glass)
    stereo = flat_in_water["record"]["stereo"]
    assert stereo["baseline_m"] == pytest.approx(_apparent_baseline(flat_in_water["truth"],
                                                                    shift), abs=0.001)
    assert stereo["rms_px"] < 0.5


def test_a_dome_port_in_water_keeps_the_focal_length_in_air(in_air, dome_in_water):
    for side in SIDES:
        ratio = _matrix(dome_in_water, side)[0, 0] / _matrix(in_air, side)[0, 0]
        assert ratio == pytest.approx(1.0, abs=0.005), side   # measured -0.009 %, -0.012 %
        assert abs(dome_in_water["record"]["cameras"][side]["distortion"][0]) < 0.05
    stereo, truth = dome_in_water["record"]["stereo"], dome_in_water["truth"]
    assert _relative_error(stereo["baseline_m"], truth["rig"]["baseline_m"]) < 0.005
    assert truth["housing"]["port"] == "dome"


@pytest.mark.parametrize("options, message", [
    (["--views", "2"], "--views 2: a calibration needs at least 3 board poses"),
    (["--clay", "muddy"], "--clay 'muddy': give mg/l or 'air'"),
    (["--size", "640by480"], "size: expected WIDTHxHEIGHT such as 640x480, got '640by480'"),
])
def test_bad_tank_calibration_options_are_one_line(tmp_path, capsys, options, message):
    out = tmp_path / "views"
    assert main(["synth", str(out), "--preset", "tank_calibration", *options]) == 1
    assert capsys.readouterr().err == f"Error: {message}\n"
    assert not out.exists()


def test_the_port_option_reaches_the_tank_presets_too(tmp_path):
    out = tmp_path / "plane"
    assert main(["synth", str(out), "--preset", "tank_plane", "--size", "160x120",
                 "--clay", "air", "--port", "dome"]) == 0
    assert json.loads((out / "truth.json").read_text())["port"] == "dome"
