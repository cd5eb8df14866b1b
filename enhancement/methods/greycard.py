"""WB — white balance from a grey (or white) reference photographed at the site.

Gray-world (GW) guesses the illuminant from the scene's average; a grey card measures it. The
card's mean colour in linear light is the illuminant's colour (a neutral surface reflects every
wavelength alike), so one gain per channel — the von Kries diagonal correction — makes it
neutral, and with it every other surface lit the same way:

    g_c = m̄ / m_c,   m_c = mean of channel c over the card's box in linear light,
    m̄ = (m_R + m_G + m_B) / 3 (the card keeps its brightness),
    out = sRGB(g · linear(in)), clipped to [0, 1].

The gains are applied in linear light because a camera's colour cast is a product of the
illuminant and the surface there; in the sRGB-encoded values a single gain per channel would
tint the dark and bright tones differently.

The card is in one image of the set (its `reference_image`, or the level's), in a box
[x, y, width, height] in that image's full-resolution pixels; every image of the set gets the
same gains. Without a box the whole reference image is taken as grey (gray-world in linear
light). The sRGB transfer curves (IEC 61966-2-1) are written out here: none of the project's
dependencies exposes them on their own.
"""

from __future__ import annotations

import numpy as np

from ..dtypes import check_color, to_output
from ..registry import register

# A channel this dark on the card carries no colour to correct (a gain would be noise).
_DARK = 1e-6


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] → linear light (IEC 61966-2-1)."""
    encoded = np.asarray(encoded, dtype=np.float64)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] → sRGB-encoded values (IEC 61966-2-1)."""
    linear = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear,
                    1.055 * linear ** (1 / 2.4) - 0.055)


def box_numbers(box) -> tuple[int, int, int, int]:
    """[x, y, width, height] as four ints (ValueError naming `box` otherwise)."""
    try:
        x, y, w, h = (int(v) for v in box)
    except (TypeError, ValueError):
        raise ValueError(f"box: expected [x, y, width, height] in pixels, got {box!r}") from None
    return x, y, w, h


def check_box(params: dict) -> None:
    """What can be checked of WB's parameters without the card's image (the study loader
    checks the box against the real image of each folder set)."""
    if params.get("box") is not None:
        box_numbers(params["box"])


def card_box(box, height: int, width: int) -> tuple[slice, slice]:
    """Rows and columns of `box` = [x, y, w, h] (pixels), checked to lie inside the image."""
    x, y, w, h = box_numbers(box)
    if w < 1 or h < 1 or x < 0 or y < 0 or x + w > width or y + h > height:
        raise ValueError(f"box: [{x}, {y}, {w}, {h}] lies outside the reference image "
                         f"({width}×{height} px)")
    return slice(y, y + h), slice(x, x + w)


def card_gains(reference: np.ndarray, box=None) -> np.ndarray:
    """The von Kries gains (3,) that make the card's mean neutral in linear light."""
    linear = srgb_to_linear(check_color(reference))
    if box is not None:
        rows, cols = card_box(box, *linear.shape[:2])
        linear = linear[rows, cols]
    means = linear.reshape(-1, 3).mean(axis=0)
    return np.where(means > _DARK, means.mean() / np.maximum(means, _DARK), 1.0)


def first_image(images) -> int:
    """Without a `reference_image` the card is taken to be in the set's first image (a card
    is photographed as the survey starts); reads none of them."""
    return 0


@register("WB", version="1", uses_set_reference=True, select_reference=first_image,
          check=check_box)
def grey_card(image, *, box=None, reference=None):
    """White balance from a grey card, von Kries gains in linear light.

    The gains make the card (`box` of the reference image; no box: the whole reference)
    neutral and are applied to `image`.

    image, reference: H×W×3 uint8/uint16/float, sRGB-encoded (reference None → image itself).
    box: [x, y, width, height] in the reference's pixels. Returns H×W×3 float32 in [0, 1].
    """
    rgb = check_color(image)
    gains = card_gains(rgb if reference is None else reference, box)
    return to_output(linear_to_srgb(srgb_to_linear(rgb) * gains))
