"""A ChArUco board lying flat on the synthetic room's floor: a scale target for the final model.

A set's `charuco: {squares: [5, 7], square: 0.06, marker: 0.045, dictionary: 4x4_50,
spread: 0.3}` lays one printed board (the board `doe calibrate` and `doe reconstruct --markers
charuco:…` build: doe.core.calibration_boards) on free floor within `spread` metres of the
surveyed area, at a random yaw, away from the blocks and the marker plates (scenes.markers),
with a white margin round its squares. It has its own seed stream and is drawn after
everything else, so a set without it is the scene it was. `corners` are its true inner
corners in the world, by the ids cv2.aruco gives them: the ground truth of its scale bars.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from doe.core.calibration_boards import CharucoBoard

from . import markers as plates
from .presets import SpecError

# White round the squares, in squares: the outer black squares need a white side for the
# detector to see their edges, and the floor's texture should not touch them.
MARGIN_SQUARES = 0.5
# Texels per square, drawn from the finest level only (as the marker plates are, see
# scenes.markers): a 6 cm square seen from 1.5 m spans about 37 px, so its texels are 0.3 px.
TEXELS_PER_SQUARE = 128


@dataclass(frozen=True)
class BoardPlaced:
    """Where the board goes: a hashable value, so the scene cache can key on it."""

    board: CharucoBoard
    spread: float                 # half-width (m) of the square around `centre` it lies in
    centre: tuple[float, float]


def placed_from(params: dict) -> BoardPlaced | None:
    """The board of a set's normalised parameters (scenes.presets), or None without one."""
    found = params.get("charuco")
    if found is None:
        return None
    board = CharucoBoard(tuple(found["squares"]), found["square"], found["marker"],
                         "DICT_" + found["dictionary"].upper())
    return BoardPlaced(board, found["spread"], tuple(params["area"]))


def plate_size(board: CharucoBoard) -> tuple[float, float]:
    """(width, height) in metres: the squares and the white margin round them."""
    cols, rows = board.squares
    return ((cols + 2 * MARGIN_SQUARES) * board.square_m,
            (rows + 2 * MARGIN_SQUARES) * board.square_m)


def plate_texture(board: CharucoBoard) -> np.ndarray:
    """The plate (H, W, 3) float32 sRGB albedo: cv2.aruco's board image (TEXELS_PER_SQUARE
    a square, so the squares' edges fall on texel boundaries) in its white margin."""
    cols, rows = board.squares
    image = board.board().generateImage((cols * TEXELS_PER_SQUARE, rows * TEXELS_PER_SQUARE),
                                        marginSize=0, borderBits=1)
    image = np.pad(image, round(MARGIN_SQUARES * TEXELS_PER_SQUARE), constant_values=255)
    albedo = np.where(image > 127, plates.WHITE, plates.BLACK).astype(np.float32)
    return np.repeat(albedo[..., None], 3, axis=2)


def plate_frame(centre, yaw: float, board: CharucoBoard):
    """(origin, u, v) of the plate facing up, u along the texture's columns (the board's x),
    v down its rows (the board's y); outward normal v × u = +z."""
    width, height = plate_size(board)
    c, s = np.cos(yaw), np.sin(yaw)
    u, v = width * np.array([c, s, 0.0]), height * np.array([s, -c, 0.0])
    return np.array([centre[0], centre[1], plates.LIFT]) - (u + v) / 2, u, v


def board_corners(origin, u, v, board: CharucoBoard) -> dict[int, np.ndarray]:
    """Corner id → its world point (3,): the board's own corner positions (x along a row,
    y down the rows, from the squares' outer corner) carried onto the plate."""
    width, height = plate_size(board)
    margin = MARGIN_SQUARES * board.square_m
    local = np.asarray(board.board().getChessboardCorners(), np.float64)
    world = (origin + (margin + local[:, :1]) * u / width
             + (margin + local[:, 1:2]) * v / height)
    return {corner_id: point for corner_id, point in enumerate(world)}


def place(rng, placed: BoardPlaced, taken: list, interior) -> tuple[np.ndarray, float]:
    """(centre xy, yaw) of the board: uniform in the spread square (inside the room), clear of
    the `taken` footprints (n, 2). Raises SpecError when the floor there has no room."""
    width, height = plate_size(placed.board)
    reach = np.hypot(width, height) / 2
    x0, y0, x1, y1 = interior
    cx, cy = placed.centre
    low = np.array([max(cx - placed.spread, x0 + reach), max(cy - placed.spread, y0 + reach)])
    high = np.array([min(cx + placed.spread, x1 - reach), min(cy + placed.spread, y1 - reach)])
    for _ in range(plates.MAX_TRIES):
        centre = rng.uniform(low, np.maximum(high, low))
        yaw = float(rng.uniform(0, 2 * np.pi))
        origin, u, v = plate_frame(centre, yaw, placed.board)
        plate = np.array([origin, origin + u, origin + u + v, origin + v])[:, :2]
        if all(plates._apart(plate, other, plates.CLEARANCE) for other in taken):
            return centre, yaw
    raise SpecError(f"charuco: no free floor for a {width:.2f} x {height:.2f} m board "
                           f"within {placed.spread:g} m of the area; raise charuco.spread or "
                           "lower blocks")
