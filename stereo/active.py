"""Active stereo: a gray-code sequence per camera → matched stripe edges → a point cloud.

Both sequences are rectified first (each bit's pattern - inverse, which is all the decoding
reads), so a projector column's edge seen by both cameras lies on the same row of both. Along each row, the edge between projector columns j and j + 1 is where
the one bit that differs between their Gray codes flips: the zero crossing of that bit's
pattern - inverse difference, located to a fraction of a pixel by linear interpolation
between the two pixels either side. An edge's key (row, j) is kept where it occurs exactly
once in each image; matching keys give the correspondences, triangulated with the rectified
projections (stereo.rig.triangulate). One point per projector column per rectified row (per
band of 2^skip_bits columns when the finest bits are left out: in turbid water the
forward-scattered light blurs the narrowest bands first).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .graycode import FIRST_BIT_FRAME, decode_differences, frame_count
from .images import grey_difference
from .rig import Rectification, triangulate

MAX_GAP_PX = 8


@dataclass(frozen=True)
class ActiveParams:
    threshold: float = 0.02       # |pattern - inverse| each bit must exceed, share of full scale
    channel: str | None = None    # B, G or R; None: the luminance
    skip_bits: int = 0            # finest bits left out: bands of 2^skip_bits columns

    def __post_init__(self):
        if isinstance(self.threshold, bool) or not isinstance(self.threshold, (int, float)) \
                or not 0 < self.threshold < 1:
            raise ValueError(f"threshold: {self.threshold!r}; a share of full scale in (0, 1)")
        if isinstance(self.skip_bits, bool) or not isinstance(self.skip_bits, int) \
                or not 0 <= self.skip_bits <= 6:
            raise ValueError(f"skip_bits: {self.skip_bits!r}; an integer 0-6")


def active_cloud(left_frames, right_frames, rect: Rectification, columns: int,
                 params: ActiveParams = ActiveParams()) -> np.ndarray:
    """Rig-frame points (N, 3) from the two cameras' sequences (N, H, W[, 3]), in projection
    order (stereo.graycode.column_patterns)."""
    if len(left_frames) != len(right_frames):
        raise ValueError(f"pattern sequences: the left camera has {len(left_frames)} images, "
                         f"the right {len(right_frames)}; both must hold the same sequence")
    if len(left_frames) != frame_count(columns):
        raise ValueError(f"pattern sequences: {len(left_frames)} images per camera, but "
                         f"{columns} projector columns need {frame_count(columns)}")
    left_x, left_y, right_x, right_y = rect.maps
    left = rectified_differences(left_frames, left_x, left_y, params.channel)
    right = rectified_differences(right_frames, right_x, right_y, params.channel)
    left_edges = stripe_edges(*decode_differences(left, columns, params.threshold,
                                                  params.skip_bits))
    right_edges = stripe_edges(*decode_differences(right, columns, params.threshold,
                                                   params.skip_bits))
    keys, left_x, right_x, rows = match_edges(left_edges, right_edges)
    return triangulate(rect, np.c_[left_x, rows], np.c_[right_x, rows])


def rectified_differences(frames, map_x, map_y, channel=None) -> np.ndarray:
    """Each bit's pattern - inverse (bits, H, W) in the rectified frame. Remapping is linear,
    so the difference is taken first and remapped once, into one array made up front."""
    bits = (len(frames) - FIRST_BIT_FRAME) // 2
    out = np.empty((bits,) + map_x.shape, np.float32)
    for bit in range(bits):
        first = FIRST_BIT_FRAME + 2 * bit
        cv2.remap(grey_difference(frames[first], frames[first + 1], channel), map_x, map_y,
                  cv2.INTER_LINEAR, dst=out[bit])
    return out


def stripe_edges(column: np.ndarray, differences: np.ndarray, max_gap: int = MAX_GAP_PX):
    """(row, key j, sub-pixel x) of every edge between projector columns (or bands) j and j+1;
    column (H, W), differences (bits, H, W).

    The two sides of an edge are consecutive valid pixels of a row, at most `max_gap` apart:
    at an edge the flipping bit's difference passes through 0, so where blur widens the
    passage the pixels on it fail the validity test and leave a gap. The edge is where that
    difference changes sign inside the gap, interpolated linearly between the two pixels."""
    rows, xs = np.nonzero(column >= 0)
    follows = (rows[1:] == rows[:-1]) & (xs[1:] - xs[:-1] <= max_gap)
    first, second = np.flatnonzero(follows), np.flatnonzero(follows) + 1
    here, there = column[rows[first], xs[first]], column[rows[second], xs[second]]
    edge = np.abs(there - here) == 1
    row, start, stop = rows[first][edge], xs[first][edge], xs[second][edge]
    low = np.minimum(here[edge], there[edge])
    # the bit that flips between Gray codes of j and j+1, counted from the most significant
    flipped = np.log2((low ^ (low >> 1)) ^ ((low + 1) ^ ((low + 1) >> 1))).astype(int)
    plane = differences.shape[0] - 1 - flipped
    x = np.full(len(row), np.nan)
    for offset in range(max_gap):
        at = start + offset
        open_ = np.isnan(x) & (at < stop)
        d0 = differences[plane, row, np.minimum(at, stop)]
        d1 = differences[plane, row, np.minimum(at + 1, stop)]
        crossing = open_ & (np.sign(d0) != np.sign(d1))
        x[crossing] = at[crossing] + d0[crossing] / (d0[crossing] - d1[crossing])
    found = np.isfinite(x)
    return row[found], low[found], x[found]


def match_edges(left, right):
    """Edges that occur once per row in each image and in both: (keys, x_left, x_right, row)."""
    width = 1 << 20
    left_keys, left_x = _unique_keys(left, width)
    right_keys, right_x = _unique_keys(right, width)
    keys, li, ri = np.intersect1d(left_keys, right_keys, assume_unique=True,
                                  return_indices=True)
    return keys, left_x[li], right_x[ri], (keys // width).astype(float)


def _unique_keys(edges, width):
    rows, low, x = edges
    keys = rows.astype(np.int64) * width + low
    unique, index, counts = np.unique(keys, return_index=True, return_counts=True)
    once = counts == 1
    return unique[once], x[index[once]]
