"""Finding a ChArUco board's chessboard corners, by id, in the images of the final model.

The detector is `doe calibrate`'s (doe.core.calibration_boards.CharucoBoard.find): cv2.aruco
decodes the board's markers, interpolates the corners between them and refines each one on
the image. Unlike a marker's edge, a chessboard corner needs no linear light: the two black and
two white squares meeting there are symmetric about it, and the optics' blur and the sRGB
curve keep that symmetry, so the saddle the refinement finds stays on the corner. The images
are read as the markers' are (marker_detect.find_in_images: full-size originals where OpenCV
reads them), and the corners moved to COLMAP's pixel convention (+0.5).

The scale bars are neighbouring corners, one square apart along a row or a column: the
shortest distances on the board, and the ones a detected corner is refined against.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from doe.core.calibration_boards import CharucoBoard

from .marker_detect import find_in_images

# two corners are neighbours when their distance on the board is the square within this share
# (getChessboardCorners gives float32 positions)
NEIGHBOUR_TOLERANCE = 1e-3


def detect_board(grey: np.ndarray, board: CharucoBoard) -> dict[int, np.ndarray]:
    """Corner id → its point (1, 2) float64 in COLMAP's pixel convention, for the corners
    found in a uint8 grey image; {} where the board is not found (or too little of it)."""
    found = board.find(grey)
    if found is None:
        return {}
    points = found.image_points.reshape(-1, 2).astype(np.float64) + 0.5
    return {int(corner_id): point[None] for corner_id, point in zip(found.ids, points)}


def find_board(colour_dir: Path, manifest: dict, image_names, board: CharucoBoard) -> dict:
    """Corner id → its sightings (marker_detect.Sighting, one point each) in the named
    images."""
    return find_in_images(colour_dir, manifest, image_names,
                          lambda grey: detect_board(grey, board))


def neighbour_pairs(board: CharucoBoard) -> list[tuple[int, int]]:
    """(a, b), a < b, for every two corner ids one square apart on the board."""
    corners = np.asarray(board.board().getChessboardCorners(), np.float64)
    gaps = np.linalg.norm(corners[:, None, :] - corners[None, :, :], axis=-1)
    a, b = np.nonzero(np.abs(gaps - board.square_m) <= NEIGHBOUR_TOLERANCE * board.square_m)
    return [(int(i), int(j)) for i, j in zip(a, b) if i < j]
