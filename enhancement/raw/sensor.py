"""The CH level G_raw: a RAW file's green photosites, as the sensor recorded them.

No demosaicing, no white balance, no colour matrix: each 2×2 quad of a Bayer sensor holds two
green photosites, and their mean, less the black level and over the white level's range, is
one pixel of a half-resolution image. Only the level's transfer curve and bit depth are applied
(develop.encode), so `gamma` means the same for G_raw as for a developed channel. LibRaw gives
the photosites and the sensor's layout; the averaging is written here (no library offers it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .develop import encode


def green_positions(pattern: np.ndarray, description: str) -> list[tuple[int, int]]:
    """(row, column) of the green photosites in a 2×2 Bayer quad; ValueError for any other
    sensor layout (X-Trans' 6×6, a Foveon's three layers, a monochrome sensor)."""
    pattern = np.asarray(pattern)
    greens = [(r, c) for r in range(pattern.shape[0]) for c in range(pattern.shape[1])
              if description[pattern[r, c]] == "G"]
    if pattern.shape != (2, 2) or len(greens) != 2:
        raise ValueError(f"channel: G_raw needs a 2×2 Bayer sensor with two green photosites "
                         f"per quad; this sensor's pattern is {pattern.tolist()} "
                         f"({description})")
    return greens


def sensor_green(path: Path, params: dict) -> np.ndarray:
    """The mean of the two green photosites of each 2×2 quad, H/2 × W/2 float32 in [0, 1]."""
    import rawpy

    with rawpy.imread(str(path)) as raw:
        description = raw.color_desc.decode()
        greens = green_positions(raw.raw_pattern, description)
        sites = raw.raw_image_visible.astype(np.float64)
        colours = raw.raw_colors_visible
        black = np.asarray(raw.black_level_per_channel, dtype=np.float64)[colours]
        white = float(raw.white_level)
    height, width = (sites.shape[0] // 2) * 2, (sites.shape[1] // 2) * 2
    scaled = (sites[:height, :width] - black[:height, :width]) / (white - black[:height, :width])
    green = sum(scaled[r::2, c::2] for r, c in greens) / 2.0
    return encode(green, params)
