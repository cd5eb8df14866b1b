"""One place for dtypes and the colour channel the techniques work on."""

import numpy as np
import pytest

from stereo.images import grey, grey_difference


def test_integer_images_are_scaled_by_their_full_range():
    assert grey(np.full((2, 2), 255, np.uint8))[0, 0] == pytest.approx(1.0)
    assert grey(np.full((2, 2), 65535, np.uint16))[0, 0] == pytest.approx(1.0)


def test_a_channel_is_taken_from_bgr_and_none_is_the_luminance():
    image = np.zeros((1, 1, 3), np.uint8)
    image[..., 2] = 255                                     # pure red, BGR
    assert grey(image, "R")[0, 0] == 1.0 and grey(image, "B")[0, 0] == 0.0
    assert grey(image)[0, 0] == pytest.approx(0.2126)
    with pytest.raises(ValueError, match="channel: 'X' is not one of B, G, R"):
        grey(image, "X")


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
@pytest.mark.parametrize("channel", [None, "B", "G", "R"])
def test_the_difference_of_two_images_is_the_difference_of_their_greys(dtype, channel):
    rng = np.random.default_rng(1)
    top = np.iinfo(dtype).max
    first, second = (rng.integers(0, top, (5, 7, 3), dtype=dtype) for _ in range(2))
    expected = grey(first, channel) - grey(second, channel)
    assert np.allclose(grey_difference(first, second, channel), expected, atol=1e-6)
