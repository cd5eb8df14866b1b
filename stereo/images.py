"""Turning the images the techniques get into grey float32 in [0, 1]: one place for dtypes.

uint8 and uint16 are scaled by their full range, floats taken as they are. Colour images are
BGR (OpenCV's order); `channel` picks B, G or R, None takes the luminance (BT.709 weights
on the stored values).
"""

from __future__ import annotations

import cv2
import numpy as np

CHANNELS = {"B": 0, "G": 1, "R": 2}
LUMINANCE = np.array([0.0722, 0.7152, 0.2126], np.float32)


def to_float(image: np.ndarray) -> np.ndarray:
    image = np.asarray(image)
    if image.dtype == np.uint8:
        return image.astype(np.float32) / 255
    if image.dtype == np.uint16:
        return image.astype(np.float32) / 65535
    return image.astype(np.float32)


def grey(image: np.ndarray, channel: str | None = None) -> np.ndarray:
    """(H, W) float32 from a grey (H, W) or BGR (H, W, 3) image."""
    image = to_float(image)
    if image.ndim == 2:
        return image
    if channel is None:
        return image[..., :3] @ LUMINANCE
    if channel not in CHANNELS:
        raise ValueError(f"channel: {channel!r} is not one of B, G, R or None (luminance)")
    return np.ascontiguousarray(image[..., CHANNELS[channel]])


def grey_difference(first: np.ndarray, second: np.ndarray, channel: str | None = None):
    """grey(first) - grey(second) as (H, W) float32, without converting either image: the
    difference is taken on the stored values (OpenCV, straight into float32), then weighted
    and scaled, both linear. An active run takes one per bit and camera (a 2 MP sequence:
    0.6 s for the whole of it instead of 4 s through grey)."""
    first, second = np.asarray(first), np.asarray(second)
    if first.dtype != second.dtype or first.shape != second.shape:
        raise ValueError(f"images of {first.shape} {first.dtype} and {second.shape} "
                         f"{second.dtype} have no difference")
    scale = {np.dtype(np.uint8): 1 / 255, np.dtype(np.uint16): 1 / 65535}.get(first.dtype, 1.0)
    if first.ndim == 3 and channel is not None:
        if channel not in CHANNELS:
            raise ValueError(f"channel: {channel!r} is not one of B, G, R or None (luminance)")
        first = cv2.extractChannel(first, CHANNELS[channel])
        second = cv2.extractChannel(second, CHANNELS[channel])
    difference = cv2.subtract(first, second, dtype=cv2.CV_32F)
    if difference.ndim == 3:
        weights = (LUMINANCE * np.float32(scale)).reshape(1, 3)
        return cv2.transform(difference[..., :3], weights)
    return difference * np.float32(scale)
