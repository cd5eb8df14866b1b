"""Gray-code column patterns: what the projector shows, and decoding them per camera pixel.

A projector of W columns needs n = ceil(log2 W) bits. Column j is coded by its binary-reflected
Gray code g = j xor (j >> 1), whose neighbours differ in exactly one bit, so a pixel on the
boundary of two columns can be wrong by one column at most. The sequence, in projection order:
an all-white and an all-black frame (exposure and shadow references), then for each bit from
the most significant (the widest bands) down: the bit's pattern (white where the bit is 1) and
its inverse. A pixel's bit is 1 where the pattern is brighter than its inverse; comparing with
the inverse instead of a fixed threshold makes the test independent of the surface's albedo and
of the ambient light and backscatter that both frames share. The validity test: every bit's
|pattern - inverse| must exceed `threshold` (in the images' own units after scaling to [0, 1]),
and the decoded column must exist.
"""

from __future__ import annotations

import numpy as np

FIRST_BIT_FRAME = 2          # after the white and the black frame


def bit_count(columns: int) -> int:
    if columns < 2:
        raise ValueError(f"columns: {columns!r}; a code needs at least 2 projector columns")
    return int(np.ceil(np.log2(columns)))


def gray(index):
    index = np.asarray(index, np.int64)
    return index ^ (index >> 1)


def gray_to_binary(code):
    """The inverse of gray(): prefix xor of the bits, from the most significant down."""
    code = np.asarray(code)
    binary = code.astype(code.dtype if np.issubdtype(code.dtype, np.integer) else np.int64)
    shift = 1
    while shift < 8 * binary.dtype.itemsize:
        binary ^= binary >> shift
        shift *= 2
    return binary


def column_patterns(columns: int) -> list[tuple[str, np.ndarray]]:
    """(name, one row of the pattern: float 0/1 per projector column), in projection order."""
    bits = bit_count(columns)
    codes = gray(np.arange(columns))
    frames = [("white", np.ones(columns)), ("black", np.zeros(columns))]
    for bit in range(bits - 1, -1, -1):
        row = ((codes >> bit) & 1).astype(float)
        frames += [(f"bit{bit}", row), (f"bit{bit}_inv", 1 - row)]
    return frames


def frame_count(columns: int) -> int:
    return FIRST_BIT_FRAME + 2 * bit_count(columns)


def bit_differences(frames) -> np.ndarray:
    """pattern - inverse per bit, most significant first: (bits, H, W) float32, from a
    sequence of grey frames (N, H, W) in projection order."""
    frames = np.asarray(frames, np.float32)
    patterns = frames[FIRST_BIT_FRAME::2]
    inverses = frames[FIRST_BIT_FRAME + 1::2]
    return patterns - inverses


def decode(frames, columns: int, threshold: float,
           skip_bits: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(column per pixel int32, -1 where invalid; the per-bit differences used) from grey
    frames (N, H, W) scaled to [0, 1]. N must be frame_count(columns).

    `skip_bits` leaves out the finest bits (whose bands turbid water blurs first): the
    "column" is then a band of 2^skip_bits projector columns, numbered from 0."""
    frames = np.asarray(frames)
    if len(frames) != frame_count(columns):
        raise ValueError(f"frames: {len(frames)} images for {columns} projector columns, "
                         f"which need {frame_count(columns)} (white, black, then "
                         f"{bit_count(columns)} patterns each with its inverse)")
    return decode_differences(bit_differences(frames), columns, threshold, skip_bits)


def decode_differences(differences, columns: int, threshold: float,
                       skip_bits: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """decode from the per-bit differences (bits, H, W), most significant first: what an
    active run computes straight from each camera's pattern pairs."""
    if len(differences) != bit_count(columns):
        raise ValueError(f"differences: {len(differences)} bits for {columns} projector "
                         f"columns, which need {bit_count(columns)}")
    if not 0 <= skip_bits < bit_count(columns):
        raise ValueError(f"skip_bits: {skip_bits!r}; {columns} columns have "
                         f"{bit_count(columns)} bits, of which at least one must be used")
    differences = np.asarray(differences)[:bit_count(columns) - skip_bits]
    columns = -(-columns // 2 ** skip_bits)       # bands of 2^skip_bits columns
    code = np.zeros(differences.shape[1:], np.int32)
    valid = np.ones(differences.shape[1:], bool)
    for difference in differences:
        code = (code << 1) | (difference > 0)
        valid &= np.abs(difference) > threshold
    column = gray_to_binary(code)
    valid &= column < columns
    return np.where(valid, column, -1).astype(np.int32), differences
