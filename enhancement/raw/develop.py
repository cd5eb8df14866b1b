"""Developing a camera RAW file into an RGB image: LibRaw (through rawpy) does the work.

LibRaw subtracts the black level, applies the white balance in the camera's own colour space
before demosaicing (as a camera does), demosaics, and maps camera colours to sRGB primaries with
the file's colour matrix. What is set here, and why:

- the output is always linear 16-bit from LibRaw (`gamma=(1, 1)`); the sRGB curve, when asked
  for, is the exact IEC 61966-2-1 one of enhancement.methods.greycard, so a linear and an sRGB
  level differ in that curve and nothing else;
- no auto-brightening: LibRaw scales each image by its own histogram, which would give the
  images of one set different exposures;
- no rotation: SfM sees the stored pixels (as EXIF orientation is ignored for JPEGs), and the
  sensor-green channel (sensor.py) has the same orientation;
- `greycard`: the card's colour is measured in the camera's space (the reference developed
  without white balance and without the colour matrix), and its von Kries gains
  (greycard.card_gains) become LibRaw's user white balance, applied where a camera applies its
  own. LibRaw rescales the gains so the smallest is 1, as it does a camera's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..methods.greycard import card_gains, linear_to_srgb

_HIGHLIGHT_MODES = {"clip": "Clip", "ignore": "Ignore", "blend": "Blend",
                    "reconstruct": "ReconstructDefault"}
_NO_GAINS = [1.0, 1.0, 1.0, 1.0]


def _postprocess(path: Path, params: dict, *, white_balance: dict, camera_space: bool = False):
    import rawpy

    with rawpy.imread(str(path)) as raw:
        return raw.postprocess(
            demosaic_algorithm=rawpy.DemosaicAlgorithm[params["demosaic"]],
            highlight_mode=rawpy.HighlightMode[_HIGHLIGHT_MODES[params["highlight"]]],
            output_color=rawpy.ColorSpace.raw if camera_space else rawpy.ColorSpace.sRGB,
            gamma=(1, 1), no_auto_bright=True, output_bps=16, user_flip=0, **white_balance)


def _daylight(path: Path) -> list[float]:
    import rawpy

    with rawpy.imread(str(path)) as raw:
        return list(raw.daylight_whitebalance)


def white_balance_options(path: Path, params: dict, gains=None) -> dict:
    """rawpy's white-balance arguments for a level (`gains`: a grey card's, R G B)."""
    wb = params["wb"]
    if wb == "camera":
        return {"use_camera_wb": True}
    if wb == "auto":
        return {"use_auto_wb": True}
    if wb == "daylight":      # the multipliers LibRaw derives from the colour matrix for D65
        return {"user_wb": _daylight(path)}
    if wb == "greycard":
        red, green, blue = (float(g) for g in gains)
        return {"user_wb": [red, green, blue, green]}
    return {"user_wb": _NO_GAINS}


def raw_card_gains(reference: Path, params: dict) -> np.ndarray:
    """The grey card's von Kries gains (R, G, B) in the camera's colour space: the reference
    developed without white balance or colour matrix, its `box` (None: all of it) made
    neutral. ValueError when the box lies outside the reference image."""
    linear = _postprocess(reference, params, white_balance={"user_wb": _NO_GAINS},
                          camera_space=True).astype(np.float64) / 65535.0
    # card_gains reads sRGB-encoded values; the round trip through the curve is exact to
    # float precision below the clip at 1, where the card must lie anyway
    return card_gains(linear_to_srgb(linear), params.get("box"))


def encode(linear: np.ndarray, params: dict) -> np.ndarray:
    """Linear values in [0, 1] → the level's transfer curve and bit depth, float32 in [0, 1]."""
    image = linear_to_srgb(linear) if params["gamma"] == "srgb" else np.clip(linear, 0.0, 1.0)
    if params["bits"] == 8:
        image = np.rint(image * 255.0) / 255.0
    return image.astype(np.float32)


def develop(path: Path, params: dict, gains=None) -> np.ndarray:
    """A RAW file developed under a level's (resolved) parameters: H×W×3 float32 in [0, 1].
    `gains`: the grey card's (raw_card_gains), needed for `wb: greycard`."""
    linear = _postprocess(Path(path), params,
                          white_balance=white_balance_options(Path(path), params, gains))
    return encode(linear.astype(np.float64) / 65535.0, params)
