"""The boards `doe calibrate` calibrates on, read from its options and found in an image.

Two boards share one interface (label, find, record):
- Checkerboard (`--board 9x6`, inner corners): cv2.findChessboardCorners, refined by
  cv2.cornerSubPix; all its corners are found or none.
- CharucoBoard (`--board charuco:5x7`, squares, with `--marker` and `--dictionary`):
  cv2.aruco.CharucoDetector, which decodes the markers and interpolates and refines the
  corners between them; a view may show part of the board, so a view with at least
  MIN_CHARUCO_CORNERS corners, not all on one line, counts as found.
A view's corners come back as BoardCorners, each with an id that names the same corner of the
board in every view (a checkerboard's: its index in OpenCV's order; a ChArUco board's: the id
cv2.aruco gives it), so the two cameras of a rig are matched corner by corner.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import cv2
import numpy as np

from .errors import DoeError

LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
CHARUCO_PREFIX = "charuco:"
DEFAULT_DICTIONARY = "DICT_4X4_50"
# fewer corners than this leave a view's pose poorly fixed (a homography needs 4, and the
# corners next to a partly seen marker are the least accurate)
MIN_CHARUCO_CORNERS = 6
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)


class CalibrationError(DoeError):
    """Bad calibration input: the message names the folder, file or option."""


@dataclass(frozen=True)
class BoardCorners:
    """The corners of a board found in one image."""

    image_points: np.ndarray    # N×1×2 float32, pixels (OpenCV: pixel centres at integers)
    object_points: np.ndarray   # N×3 float32, metres in the board's plane (z = 0)
    ids: np.ndarray             # N int, which corner of the board each one is

    def shared_with(self, other: BoardCorners) -> tuple[BoardCorners, BoardCorners]:
        """Both views cut to the corners they both show, in the same order."""
        common = np.intersect1d(self.ids, other.ids)
        return self._only(common), other._only(common)

    def _only(self, ids: np.ndarray) -> BoardCorners:
        keep = np.searchsorted(self.ids, ids)   # ids are sorted (see the boards' find)
        return BoardCorners(self.image_points[keep], self.object_points[keep], self.ids[keep])


@dataclass(frozen=True)
class Checkerboard:
    inner_corners: tuple[int, int]   # (columns, rows) of inner corners, OpenCV's pattern size
    square_m: float

    @property
    def label(self) -> str:
        cols, rows = self.inner_corners
        return f"{cols}x{rows} checkerboard"

    def object_points(self) -> np.ndarray:
        cols, rows = self.inner_corners
        grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * self.square_m
        return np.hstack([grid, np.zeros((len(grid), 1))]).astype(np.float32)

    def find(self, grey: np.ndarray) -> BoardCorners | None:
        """The board's inner corners to sub-pixel accuracy, or None."""
        flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        found, corners = cv2.findChessboardCorners(grey, self.inner_corners, flags=flags)
        if not found:
            return None
        # cornerSubPix's window must stay inside the squares next to a corner: a third of the
        # smallest corner spacing (the board's squares as seen), between 2 and 11 pixels
        cols, rows = self.inner_corners
        spacing = np.linalg.norm(np.diff(corners.reshape(rows, cols, 2), axis=1), axis=-1)
        half = int(np.clip(spacing.min() / 3, 2, 11))
        corners = cv2.cornerSubPix(grey, corners, (half, half), (-1, -1), SUBPIX_CRITERIA)
        return BoardCorners(corners, self.object_points(), np.arange(len(corners)))

    def record(self) -> dict:
        return {"inner_corners": list(self.inner_corners), "square_m": self.square_m}


@dataclass(frozen=True)
class CharucoBoard:
    squares: tuple[int, int]   # (columns, rows) of squares, cv2.aruco.CharucoBoard's size
    square_m: float
    marker_m: float
    dictionary: str = DEFAULT_DICTIONARY

    @property
    def label(self) -> str:
        cols, rows = self.squares
        return f"{cols}x{rows} ChArUco board"

    def board(self) -> cv2.aruco.CharucoBoard:
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(self.squares, self.square_m, self.marker_m, dictionary)

    def find(self, grey: np.ndarray) -> BoardCorners | None:
        """The corners between the markers found (CharucoDetector refines them itself: a
        window sized on the squares, as the checkerboard's, would reach into the markers),
        or None where there are too few, or all on one line."""
        board = self.board()
        corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(grey)
        if ids is None or len(ids) < MIN_CHARUCO_CORNERS or \
                board.checkCharucoCornersCollinear(ids):
            return None
        ids = ids.ravel()
        order = np.argsort(ids)
        objects = np.asarray(board.getChessboardCorners(), np.float32)[ids[order]]
        return BoardCorners(corners[order].astype(np.float32), objects, ids[order])

    def record(self) -> dict:
        return {"type": "charuco", "squares": list(self.squares), "square_m": self.square_m,
                "marker_m": self.marker_m, "dictionary": self.dictionary}


def board_from_options(board: str, square: str, marker: str | None = None,
                       dictionary: str | None = None) -> Checkerboard | CharucoBoard:
    """The board `doe calibrate`'s --board, --square, --marker and --dictionary describe."""
    square_m = parse_length(square, "--square")
    text = str(board).strip()
    if not text.lower().startswith(CHARUCO_PREFIX):
        if marker is not None or dictionary is not None:
            option = "--marker" if marker is not None else "--dictionary"
            raise CalibrationError(f"{option} is for a ChArUco board (--board charuco:COLSxROWS)"
                                   f"; --board {board!r} is a checkerboard")
        return Checkerboard(parse_board(text), square_m)
    squares = _grid(text[len(CHARUCO_PREFIX):])
    if squares is None:
        raise CalibrationError(f"--board {board!r}: give a ChArUco board's squares as "
                               f"charuco:COLSxROWS, e.g. charuco:5x7")
    inner = (squares[0] - 1) * (squares[1] - 1)
    if inner < MIN_CHARUCO_CORNERS:
        raise CalibrationError(f"--board {board!r}: {inner} inner corner(s); a view needs "
                               f"{MIN_CHARUCO_CORNERS}, so give at least 3x4 squares")
    if marker is None:
        raise CalibrationError(f"--board {board!r}: give the markers' side with --marker, "
                               f"e.g. --marker 22mm")
    marker_m = parse_length(marker, "--marker")
    if marker_m >= square_m:
        raise CalibrationError(f"--marker {marker}: a marker lies inside a square, so it must "
                               f"be smaller than --square {square}")
    return CharucoBoard(squares, square_m, marker_m, _dictionary(dictionary, squares))


def parse_board(text: str) -> tuple[int, int]:
    """'9x6' → (9, 6): inner corners per row and per column."""
    corners = _grid(text)
    if corners is None:
        raise CalibrationError(f"--board {text!r}: give the inner corners as COLSxROWS, e.g. "
                               f"9x6, or a ChArUco board as charuco:COLSxROWS")
    return corners


def parse_length(text: str, option: str = "--square") -> float:
    """'8mm', '0.8cm', '0.008m' → metres."""
    match = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*(mm|cm|m)\s*", str(text))
    if not match or float(match[1]) <= 0:
        raise CalibrationError(f"{option} {text!r}: give a length with its unit, e.g. 8mm, "
                               f"2.5cm or 0.025m")
    return float(match[1]) * LENGTH_UNITS[match[2]]


def _grid(text: str) -> tuple[int, int] | None:
    """'9x6' → (9, 6); None unless both are at least 2."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", str(text))
    if not match or min(int(match[1]), int(match[2])) < 2:
        return None
    return int(match[1]), int(match[2])


def _dictionary(name: str | None, squares: tuple[int, int]) -> str:
    """A predefined cv2.aruco dictionary large enough for the board's markers."""
    name = (name or DEFAULT_DICTIONARY).strip().upper()
    known = sorted(key for key in dir(cv2.aruco) if key.startswith("DICT_"))
    if name not in known:
        raise CalibrationError(f"--dictionary {name!r}: not one of cv2.aruco's dictionaries "
                               f"({', '.join(known)})")
    size = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0]
    markers = squares[0] * squares[1] // 2   # every other square holds one
    if markers > size:
        raise CalibrationError(f"--dictionary {name}: a {squares[0]}x{squares[1]} board holds "
                               f"{markers} markers, the dictionary {size}")
    return name
