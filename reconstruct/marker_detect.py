"""Finding markers (ArUco, AprilTag: doe.core.markers) in the images of the final model.

They are looked for in the original images (un-enhanced: an enhancement meant for matching may
bend a marker's edges), at full resolution where the file is one OpenCV reads (a marker twice
as many pixels across is located twice as well, and downscaling in sRGB would move its edges),
else in `colour/`, the originals at the size SfM saw. Corners are found in linear light, as the
intersections of the marker's four fitted edges (marker_edges), then scaled to the model's
image size and moved to COLMAP's pixel convention (OpenCV puts pixel centres on integers,
COLMAP at +0.5).

Why linear light and edges: the optics blur an edge in linear intensity, and the sRGB curve
then lifts the dark side of the blur more than the bright side, so in the encoded image the
black square looks smaller; corner refiners, looking where two blurred edges meet, add their
own pull inwards. On rendered markers OpenCV's refinement on the encoded image put the corners
0.7 px inside (a scale 1 % off); cornerSubPix on the linear image 0.06 px in clear water but
0.4 px in T1; the fitted edges 0.06 px outwards in both.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from doe.core.errors import DoeError
from doe.core.markers import dictionary

from .marker_edges import edge_corners


@dataclass(frozen=True)
class Sighting:
    """One marker in one image: the model's image name and its 4 corners (4, 2), COLMAP
    pixels, in OpenCV's order (the marker's top-left, top-right, bottom-right, bottom-left);
    for a ChArUco board's corner (board_detect), its one point (1, 2)."""

    image: str
    corners: np.ndarray


# The fallback where a side gives no line (a marker at the frame's edge): cornerSubPix, its
# window (half-size, px) 0.4 of a marker cell, so that it holds only the black border and the
# white quiet zone; 2 to 5 px (cells of 15 px did best at 5, cells of 8 px at 3).
WINDOW_CELLS, WINDOW_PX = 0.4, (2, 5)
REFINE_STOP = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-3)


def detector(name: str):
    """OpenCV's detector, its own corner refinement off (ours is in linear light)."""
    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
    return cv2.aruco.ArucoDetector(dictionary(name), parameters)


def linear_grey(grey: np.ndarray) -> np.ndarray:
    """uint8 sRGB-encoded grey → float32 linear intensity in [0, 1] (the sRGB curve)."""
    x = grey.astype(np.float32) / 255.0
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)


def refine_corners(linear: np.ndarray, corners: np.ndarray, cells: int) -> np.ndarray:
    """A marker's sub-pixel corners (4, 2) by cornerSubPix on the linear image, OpenCV's
    convention; `cells` across the marker, its black border included."""
    cell = np.mean(np.linalg.norm(corners - np.roll(corners, 1, axis=0), axis=1)) / cells
    half = int(np.clip(round(WINDOW_CELLS * cell), *WINDOW_PX))
    points = np.ascontiguousarray(corners, np.float32).reshape(-1, 1, 2)
    return cv2.cornerSubPix(linear, points, (half, half), (-1, -1), REFINE_STOP).reshape(-1, 2)


def locate_corners(linear: np.ndarray, corners: np.ndarray, cells: int) -> np.ndarray:
    """The fitted edges' corners, or cornerSubPix's where a side gives no line."""
    found = edge_corners(linear, corners, cells)
    return refine_corners(linear, corners, cells) if found is None else found


def detect(grey: np.ndarray, name: str) -> dict[int, np.ndarray]:
    """id → corners (4, 2) float64 of each marker of dictionary `name` found in a uint8 grey
    image, in COLMAP's pixel convention. An id found twice in one image is left out there:
    which of the two is the marker cannot be told (a textured floor can mimic a 4×4 code;
    such a false find seen once is dropped later, having no second view)."""
    found = detector(name)
    corners, ids, _ = found.detectMarkers(grey)
    ids = [] if ids is None else ids.ravel().tolist()
    linear = linear_grey(grey) if ids else None
    cells = found.getDictionary().markerSize + 2
    return {marker_id: locate_corners(linear, points.reshape(4, 2).astype(np.float64), cells)
            + 0.5 for marker_id, points in zip(ids, corners) if ids.count(marker_id) == 1}


def grey_and_factor(colour_dir: Path, image: str, info: dict) -> tuple[np.ndarray, float]:
    """The image to look in, and the factor from its pixels to the model's: the full-size
    original where OpenCV reads it at its recorded size (not a RAW file), else colour/."""
    original = cv2.imread(str(info["source"]), cv2.IMREAD_GRAYSCALE)
    if original is not None and list(original.shape[1::-1]) == list(info["original_size"]):
        return original, info["size"][0] / info["original_size"][0]
    grey = cv2.imread(str(Path(colour_dir) / image), cv2.IMREAD_GRAYSCALE)
    if grey is None:
        raise DoeError(f"markers: cannot read {Path(colour_dir) / image}")
    return grey, 1.0


def find_in_images(colour_dir: Path, manifest: dict, image_names, detect_one) -> dict:
    """id → its sightings (list of Sighting, points in the model's pixels) in the named images
    (model names, as in the manifest, images.json); `detect_one(grey)` gives id → points
    (k, 2) in COLMAP's convention at the grey image's size."""
    seen: dict[int, list[Sighting]] = {}
    for image in sorted(image_names):
        grey, factor = grey_and_factor(colour_dir, image, manifest["images"][image])
        for found_id, points in detect_one(grey).items():
            seen.setdefault(found_id, []).append(Sighting(image, points * factor))
    return dict(sorted(seen.items()))


def find_markers(colour_dir: Path, manifest: dict, image_names, name: str) -> dict:
    """id → its sightings of the markers of dictionary `name` (find_in_images)."""
    return find_in_images(colour_dir, manifest, image_names, lambda grey: detect(grey, name))
