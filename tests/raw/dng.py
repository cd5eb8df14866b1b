"""A minimal DNG writer for the tests: a Bayer mosaic in one TIFF page with the tags LibRaw
needs, so the RAW tests run on files made here (no sample downloads).

The camera is linear sRGB behind an RGGB colour filter array: ColorMatrix1 is the XYZ → linear
sRGB matrix (for D65), so LibRaw's camera → sRGB conversion is the identity, and a scene whose
light has the colour `cast` (camera response to a white surface, R G B) is recorded as
`cast` × the scene's linear colours. AsShotNeutral is that cast, so a camera white balance
undoes it exactly. tifffile writes the file; only the tag list and the mosaic are ours.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import tifffile

from enhancement.methods.greycard import srgb_to_linear

BLACK, WHITE = 256, 4095          # a 12-bit sensor with a black level, as real ones have
XYZ_TO_LINEAR_SRGB = np.array([[3.2404542, -1.5371385, -0.4985314],
                               [-0.9692660, 1.8760108, 0.0415560],
                               [0.0556434, -0.2040259, 1.0572252]])
DIAGONAL_35MM = float(np.hypot(36.0, 24.0))   # how EXIF's FocalLengthIn35mmFilm is defined


def _rationals(values) -> tuple[int, ...]:
    out = []
    for value in values:
        fraction = Fraction(float(value)).limit_denominator(100000)
        out += [fraction.numerator, fraction.denominator]
    return tuple(out)


def mosaic(camera_rgb: np.ndarray) -> np.ndarray:
    """H×W×3 linear camera values in [0, 1] → the RGGB mosaic as 12-bit sensor counts."""
    height, width = camera_rgb.shape[:2]
    plane = np.empty((height, width))
    plane[0::2, 0::2] = camera_rgb[0::2, 0::2, 0]
    plane[0::2, 1::2] = camera_rgb[0::2, 1::2, 1]
    plane[1::2, 0::2] = camera_rgb[1::2, 0::2, 1]
    plane[1::2, 1::2] = camera_rgb[1::2, 1::2, 2]
    return np.rint(BLACK + np.clip(plane, 0, 1) * (WHITE - BLACK)).astype(np.uint16)


def write_dng(path: Path, linear_rgb: np.ndarray, cast=(0.55, 1.0, 0.75),
              focal_35mm: int | None = None) -> Path:
    """A DNG of a scene in linear light (H×W×3 in [0, 1], even H and W) lit by `cast`."""
    cast = np.asarray(cast, dtype=np.float64)
    tags = [
        (50706, "B", 4, (1, 4, 0, 0), True),            # DNGVersion
        (50707, "B", 4, (1, 1, 0, 0), True),            # DNGBackwardVersion
        (50708, "s", 0, "sfm-doe test camera", True),   # UniqueCameraModel
        (271, "s", 0, "sfm-doe", True),                 # Make
        (272, "s", 0, "test camera", True),             # Model
        (33421, "H", 2, (2, 2), True),                  # CFARepeatPatternDim
        (33422, "B", 4, (0, 1, 1, 2), True),            # CFAPattern: R G / G B
        (50714, "H", 1, (BLACK,), True),                # BlackLevel
        (50717, "H", 1, (WHITE,), True),                # WhiteLevel
        (50721, "2i", 9, _rationals(XYZ_TO_LINEAR_SRGB.ravel()), True),   # ColorMatrix1
        (50778, "H", 1, (21,), True),                   # CalibrationIlluminant1: D65
        (50728, "2I", 3, _rationals(cast), True),       # AsShotNeutral
    ]
    if focal_35mm is not None:
        tags.append((41989, "H", 1, (int(focal_35mm),), True))   # FocalLengthIn35mmFilm
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tifffile.imwrite(path, mosaic(linear_rgb * cast), photometric=32803, extratags=tags,
                     compression=None)
    return path


def focal_35mm(focal_px: float, width: int, height: int) -> int:
    """EXIF's 35 mm equivalent of a focal length in pixels (by the diagonal, as COLMAP reads it)."""
    return int(round(focal_px * DIAGONAL_35MM / np.hypot(width, height)))


def dng_folder(folder: Path, srgb_images, cast=(0.55, 1.0, 0.75), focal_px=None) -> Path:
    """One DNG per sRGB image (uint8 RGB arrays), `img_00.dng` …, under `cast`."""
    for index, image in enumerate(srgb_images):
        height, width = image.shape[:2]
        focal = focal_35mm(focal_px, width, height) if focal_px else None
        write_dng(Path(folder) / f"img_{index:02d}.dng", srgb_to_linear(image / 255.0), cast,
                  focal)
    return Path(folder)
