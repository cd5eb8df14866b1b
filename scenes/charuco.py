"""A synthetic ChArUco target: cv2.aruco's own board image, mapped onto the board's plane.

CharucoTarget has scenes.checkerboard.Board's interface (shade, outline, centre, truth), so
write_checkerboard_set renders it exactly as it renders the checkerboard: every sample ray
meets the board's plane and looks the board's reflectance up there — here in the texture
cv2.aruco.CharucoBoard.generateImage draws (bilinear, 60 texels a square: the squares' edges,
which give the corners, fall on texel boundaries). Board coordinates are OpenCV's: the origin
at the squares' outer corner where marker rows start, x along a row, y down the rows, z = 0.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from .checkerboard import BACKGROUND, BLACK, MARGIN_SQUARES, WHITE

TEXELS_PER_SQUARE = 60


@dataclass(frozen=True)
class CharucoTarget:
    squares: tuple[int, int] = (5, 7)   # (columns, rows) of squares, cv2.aruco's count
    square_m: float = 0.03
    marker_m: float = 0.022
    dictionary: str = "DICT_4X4_50"

    def board(self) -> cv2.aruco.CharucoBoard:
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(self.squares, self.square_m, self.marker_m, dictionary)

    def object_points(self) -> np.ndarray:
        """The inner corners (N, 3), in the order of their ids."""
        return np.asarray(self.board().getChessboardCorners(), float)

    def outline(self) -> np.ndarray:
        """The four corners of the white margin, the part that must be in the image."""
        cols, rows = self.squares
        low = -MARGIN_SQUARES * self.square_m
        high_x = (cols + MARGIN_SQUARES) * self.square_m
        high_y = (rows + MARGIN_SQUARES) * self.square_m
        return np.array([[low, low, 0], [high_x, low, 0], [high_x, high_y, 0], [low, high_y, 0]])

    def centre(self) -> np.ndarray:
        cols, rows = self.squares
        return np.array([cols / 2, rows / 2, 0]) * self.square_m

    def shade(self, xy: np.ndarray) -> np.ndarray:
        """Reflectance at board coordinates (…, 2) in metres: the board's texture, the white
        margin round it, the background beyond."""
        cols, rows = self.squares
        texels = xy.astype(np.float32) * np.float32(TEXELS_PER_SQUARE / self.square_m)
        # cv2.remap puts texel centres at integer coordinates; far rays are clipped so the
        # fixed-point maps stay in range (they land on the background anyway)
        limit = TEXELS_PER_SQUARE * (max(cols, rows) + 2 * MARGIN_SQUARES + 1)
        maps = np.clip(texels - 0.5, -limit, limit)
        looked_up = cv2.remap(_texture(self), np.ascontiguousarray(maps[..., 0]),
                              np.ascontiguousarray(maps[..., 1]), cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=WHITE)
        u, v = xy[..., 0] / self.square_m, xy[..., 1] / self.square_m
        on_margin = ((u >= -MARGIN_SQUARES) & (u < cols + MARGIN_SQUARES)
                     & (v >= -MARGIN_SQUARES) & (v < rows + MARGIN_SQUARES))
        return np.where(on_margin, looked_up, BACKGROUND)

    def truth(self) -> dict:
        return {"type": "charuco", "squares": list(self.squares), "square_m": self.square_m,
                "marker_m": self.marker_m, "dictionary": self.dictionary}


@functools.lru_cache(maxsize=4)
def _texture(target: CharucoTarget) -> np.ndarray:
    """The board's squares and markers, BLACK and WHITE, TEXELS_PER_SQUARE a square."""
    cols, rows = target.squares
    size = (cols * TEXELS_PER_SQUARE, rows * TEXELS_PER_SQUARE)
    image = target.board().generateImage(size, marginSize=0, borderBits=1)
    texture = BLACK + (WHITE - BLACK) * (image.astype(np.float32) / 255)
    texture.flags.writeable = False
    return texture
