"""Developing RAW files with real LibRaw (rawpy) on DNGs written by the tests: each white
balance, the sensor's own green, bit depth and transfer curve."""

from __future__ import annotations

import numpy as np
import pytest

from enhancement.methods.greycard import linear_to_srgb
from enhancement.raw import develop, raw_card_gains, sensor_green
from enhancement.raw.params import resolve, validate

from .dng import write_dng

CAST = np.array([0.55, 1.0, 0.75])
CARD = (slice(40, 80), slice(60, 120))        # rows, columns of the grey card
CARD_BOX = [64, 44, 52, 32]     # [x, y, width, height] inside the card, as one draws it on a photo
SURFACE = np.array([0.30, 0.18, 0.06])        # a sandy floor, linear sRGB


def _scene(height=160, width=240, grey=0.18):
    """A sandy floor with some texture and a grey card, in linear light."""
    rng = np.random.default_rng(0)
    scene = SURFACE * (0.8 + 0.4 * rng.random((height, width, 1)))
    scene[CARD] = grey
    return scene


@pytest.fixture
def scene_dng(tmp_path):
    return write_dng(tmp_path / "scene.dng", _scene(), CAST)


def _card_mean(image):
    return image[CARD][4:-4, 4:-4].reshape(-1, 3).mean(axis=0)   # inside: no demosaic edges


def _neutral_error(rgb):
    return np.abs(rgb / rgb.mean() - 1).max()


def test_camera_white_balance_undoes_the_cast_exactly(scene_dng):
    image = develop(scene_dng, resolve({"wb": "camera", "gamma": "linear"}))
    assert image.dtype == np.float32 and image.shape == (160, 240, 3)
    assert _card_mean(image) == pytest.approx([0.18] * 3, rel=0.01)


def test_no_white_balance_keeps_the_cast(scene_dng):
    card = _card_mean(develop(scene_dng, resolve({"wb": "none", "gamma": "linear"})))
    assert card / card[1] == pytest.approx(CAST, rel=0.01)


def test_greycard_makes_the_card_neutral_within_one_percent(scene_dng):
    params = resolve({"wb": "greycard", "gamma": "linear", "box": CARD_BOX})
    gains = raw_card_gains(scene_dng, params)
    assert gains / gains[1] == pytest.approx(1 / CAST, rel=0.01)
    card = _card_mean(develop(scene_dng, params, gains))
    assert _neutral_error(card) < 0.01
    # the floor under the same light comes out in its own colour, not grey
    floor = develop(scene_dng, params, gains)[120:150, 20:200].reshape(-1, 3).mean(axis=0)
    assert floor / floor[1] == pytest.approx(SURFACE / SURFACE[1], rel=0.03)


def test_greycard_box_outside_the_reference_is_an_error(scene_dng):
    with pytest.raises(ValueError, match="box"):
        raw_card_gains(scene_dng, resolve({"wb": "greycard", "box": [200, 100, 80, 80]}))


def test_auto_white_balance_greys_the_world(tmp_path):
    path = write_dng(tmp_path / "grey_world.dng", np.full((64, 64, 3), 0.2), CAST)
    image = develop(path, resolve({"wb": "auto", "gamma": "linear"}))
    assert _neutral_error(image.reshape(-1, 3).mean(axis=0)) < 0.01


def test_srgb_gamma_and_eight_bits(scene_dng):
    linear = develop(scene_dng, resolve({"gamma": "linear"}))
    srgb = develop(scene_dng, resolve({"gamma": "srgb"}))
    np.testing.assert_allclose(srgb, linear_to_srgb(linear), atol=1e-6)
    eight = develop(scene_dng, resolve({"bits": 8}))
    assert np.allclose(eight * 255, np.rint(eight * 255), atol=1e-4)
    assert np.abs(eight - srgb).max() <= 0.5 / 255 + 1e-6


def test_g_raw_is_the_mean_of_the_two_green_photosites(scene_dng):
    green = sensor_green(scene_dng, resolve({"gamma": "linear"}))
    assert green.shape == (80, 120)
    expected = _scene()[..., 1] * CAST[1]
    quads = expected.reshape(80, 2, 120, 2)
    np.testing.assert_allclose(green, (quads[:, 0, :, 1] + quads[:, 1, :, 0]) / 2, atol=1e-3)


@pytest.mark.parametrize("params, key", [({"wb": "tungsten"}, "wb"),
                                         ({"demosaic": "AMAZE"}, "demosaic"),
                                         ({"bits": 12}, "bits"), ({"gamma": "log"}, "gamma"),
                                         ({"box": [0, 0, 4, 4]}, "box"),
                                         ({"sharpen": 1}, "sharpen")])
def test_bad_parameters_name_the_key(params, key):
    with pytest.raises(ValueError, match=f"^{key}: "):
        validate(params)
