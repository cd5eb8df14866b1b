"""The submerged room as a list of textured planar quads, all determined by a seed.

World frame: x east, y north, z up, metres; the floor is z = 0. The room's interior is
4 m x 3 m, enclosed by walls 0.3 m thick and 0.5 m high with a doorway in the south wall; loose
blocks and bricks lie on the floor; outside, a sand seabed runs out to open water.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import cv2
import numpy as np

from . import charuco_plate as boards
from . import markers as plates
from . import textures

INTERIOR = (-2.0, -1.5, 2.0, 1.5)          # x0, y0, x1, y1 of the room's floor
WALL_THICKNESS, WALL_HEIGHT = 0.3, 0.5
FLOOR_RECT = (-3.5, -3.0, 3.5, 3.0)        # the detailed floor texture; seabed beyond
SEABED_RADIUS = 30.0
PPM = 320                                  # texels per metre of floor, walls and blocks
SEABED_PPM = 24


@dataclass
class Quad:
    """A planar rectangle: corner `origin`, edges `u` (texture columns) and `v` (texture rows).

    Seen from its front, u points right and v down, so the outward normal is v x u. `levels`
    is the texture's mip pyramid (uint8 sRGB, RGB order); `cell` (m) is the size of the pieces
    the renderer cuts it into, so each piece can pick its own mip level.
    """

    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    levels: list
    kind: str
    cell: float = 10.0
    normal: np.ndarray = field(init=False)

    def __post_init__(self):
        n = np.cross(self.v, self.u)
        self.normal = n / np.linalg.norm(n)

    def corners(self) -> np.ndarray:
        """The 4 corners (4, 3) in order origin, +u, +u+v, +v."""
        o, u, v = self.origin, self.u, self.v
        return np.array([o, o + u, o + u + v, o + v])


@dataclass
class Scene:
    quads: list
    extent: tuple            # (min xyz, max xyz) of the room itself
    walls: dict              # wall face name -> (centre xyz, outward normal, length)
    markers: dict = field(default_factory=dict)   # marker id -> its 4 true corners (4, 3)
    board: dict = field(default_factory=dict)     # ChArUco corner id -> its true point (3,)


def mip_pyramid(texture: np.ndarray, relief=1.0, min_side: int = 8) -> list:
    """uint8 RGBA levels, each half the previous, so minified quads sample without aliasing;
    the 4th channel is the material's relief in [0, 1] (a scalar or an (H, W) map)."""
    relief = np.broadcast_to(np.asarray(relief, np.float32), texture.shape[:2])
    texture = np.dstack([texture, relief])
    levels = [np.ascontiguousarray((np.clip(texture, 0, 1) * 255 + 0.5).astype(np.uint8))]
    while min(levels[-1].shape[:2]) >= 2 * min_side:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels


def _rotation_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def box_faces(centre, size, yaw: float) -> dict:
    """(origin, u, v) of the top and the four sides of a box standing on z = 0."""
    sx, sy, sz = size
    rot = _rotation_z(yaw)
    X, Y, Z = rot[:, 0], rot[:, 1], rot[:, 2]
    base = np.array([centre[0], centre[1], 0.0])

    def at(fx, fy, fz):
        return base + X * fx * sx / 2 + Y * fy * sy / 2 + Z * fz * sz

    return {
        "top": (at(-1, 1, 1), X * sx, -Y * sy),
        "north": (at(1, 1, 1), -X * sx, -Z * sz),
        "south": (at(-1, -1, 1), X * sx, -Z * sz),
        "east": (at(1, -1, 1), Y * sy, -Z * sz),
        "west": (at(-1, 1, 1), -Y * sy, -Z * sz),
    }


def _texture_shape(u, v, ppm) -> tuple[int, int]:
    return max(int(round(np.linalg.norm(v) * ppm)), 4), max(int(round(np.linalg.norm(u) * ppm)), 4)


# name -> (centre x, y), size (x, y), the face of that box looking into the room, looking out.
_WALLS = {
    "north": ((0.0, 1.65), (4.6, 0.3), "south", "north"),
    "south_w": ((-1.35, -1.65), (1.9, 0.3), "north", "south"),
    "south_e": ((1.35, -1.65), (1.9, 0.3), "north", "south"),
    "east": ((2.15, 0.0), (0.3, 3.0), "west", "east"),
    "west": ((-2.15, 0.0), (0.3, 3.0), "east", "west"),
}

# The faces oblique passes follow: centre at mid-height, outward normal, length (m).
WALL_FACES = {
    "north_inner": ((0.0, 1.5, 0.25), (0, -1, 0), 4.0), "north_outer": ((0.0, 1.8, 0.25), (0, 1, 0), 4.6),
    "south_inner": ((0.0, -1.5, 0.25), (0, 1, 0), 4.0), "south_outer": ((0.0, -1.8, 0.25), (0, -1, 0), 4.6),
    "east_inner": ((2.0, 0.0, 0.25), (-1, 0, 0), 3.0), "east_outer": ((2.3, 0.0, 0.25), (1, 0, 0), 3.6),
    "west_inner": ((-2.0, 0.0, 0.25), (1, 0, 0), 3.0), "west_outer": ((-2.3, 0.0, 0.25), (-1, 0, 0), 3.6),
}


def _floor_quad(rng, sand_cover, algae_cover) -> Quad:
    x0, y0, x1, y1 = FLOOR_RECT
    cols, rows = int(round((x1 - x0) * PPM)), int(round((y1 - y0) * PPM))
    x = (x0 + (np.arange(cols, dtype=np.float32) + 0.5) / PPM)[None, :].repeat(rows, 0)
    y = (y1 - (np.arange(rows, dtype=np.float32) + 0.5) / PPM)[:, None].repeat(cols, 1)
    centre = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
    panel = (centre[0] - 1.0, centre[1] - 0.7, centre[0] + 1.0, centre[1] + 0.7)
    texture, relief = textures.floor(rng, x, y, interior=INTERIOR, panel=panel,
                                     sand_cover=sand_cover, algae_cover=algae_cover, ppm=PPM)
    return Quad(np.array([x0, y1, 0.0]), np.array([x1 - x0, 0, 0.0]), np.array([0, y0 - y1, 0.0]),
                mip_pyramid(texture, relief), "floor", cell=0.6)


def _seabed_quads(rng) -> list:
    """Sand out to SEABED_RADIUS around the detailed floor, so far views fade into open water."""
    x0, y0, x1, y1 = FLOOR_RECT
    r = SEABED_RADIUS
    rects = [(-r, y1, r, r), (-r, -r, r, y0), (x1, y0, r, y1), (-r, y0, x0, y1)]
    quads = []
    for a, b, c, d in rects:
        u, v = np.array([c - a, 0, 0.0]), np.array([0, b - d, 0.0])
        texture = textures.sand(rng, _texture_shape(u, v, SEABED_PPM), SEABED_PPM)
        quads.append(Quad(np.array([a, d, 0.0]), u, v, mip_pyramid(texture, textures.RELIEF["sand"]),
                          "seabed", cell=3.0))
    return quads


def _wall_quads(rng) -> list:
    quads = []
    for (cx, cy), (sx, sy), _, _ in _WALLS.values():
        for name, (origin, u, v) in box_faces((cx, cy), (sx, sy, WALL_HEIGHT), 0.0).items():
            shape = _texture_shape(u, v, PPM)
            texture = (textures.stone(rng, shape, PPM, "tuff") if name == "top"
                       else textures.wall(rng, shape, PPM))
            quads.append(Quad(origin, u, v, mip_pyramid(texture), "wall", cell=0.8))
    return quads


def _place_blocks(rng, count: int) -> list:
    """Non-overlapping footprints (centre, size, yaw, material) inside the room."""
    placed, tries = [], 0
    x0, y0, x1, y1 = INTERIOR
    while len(placed) < count and tries < 50 * count:
        tries += 1
        material = rng.choice(["tuff", "tuff", "marble", "brick"])
        if material == "brick":
            size = (0.28, 0.14, 0.06)
        else:
            size = (rng.uniform(0.22, 0.55), rng.uniform(0.16, 0.38), rng.uniform(0.08, 0.25))
        radius = 0.5 * np.hypot(size[0], size[1])
        centre = (rng.uniform(x0 + radius, x1 - radius), rng.uniform(y0 + radius, y1 - radius))
        if all(np.hypot(centre[0] - c[0], centre[1] - c[1]) > radius + r + 0.05
               for c, r, *_ in placed):
            placed.append((centre, radius, size, rng.uniform(0, np.pi), str(material)))
    return placed


def _block_quads(rng, count: int) -> list:
    quads = []
    for centre, _, size, yaw, material in _place_blocks(rng, count):
        for origin, u, v in box_faces(centre, size, yaw).values():
            texture = textures.stone(rng, _texture_shape(u, v, PPM), PPM, material)
            quads.append(Quad(origin, u, v, mip_pyramid(texture), "block", cell=1.0))
    return quads


def _marker_quads(seed: int, placed: plates.Placed, quads: list) -> tuple[list, dict]:
    """The marker plates (after every other quad, so the others keep their indices) and each
    marker's true corners. Their own seed stream: the rest of the scene is drawn as without."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 5]))
    made, corners = [], {}
    side = plates.plate_side(placed)
    for marker_id, (centre, yaw) in enumerate(plates.place(rng, placed, quads, INTERIOR)):
        origin, u, v = plates.plate_frame(centre, yaw, side)
        texture = plates.marker_texture(placed.dictionary, marker_id)
        levels = mip_pyramid(texture, 0.0)[:1]     # finest level only (see scenes.markers)
        made.append(Quad(origin, u, v, levels, "marker", cell=1.0))
        corners[marker_id] = plates.marker_corners(origin, u, v, placed)
    return made, corners


def _board_quad(seed: int, placed: boards.BoardPlaced, quads: list) -> tuple[list, dict]:
    """The ChArUco plate (after the marker plates, clear of them and of the blocks) and its
    true corners. Its own seed stream, as the markers have theirs."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 6]))
    taken = plates._footprints(quads) + [q.corners()[:, :2] for q in quads if q.kind == "marker"]
    centre, yaw = boards.place(rng, placed, taken, INTERIOR)
    origin, u, v = boards.plate_frame(centre, yaw, placed.board)
    levels = mip_pyramid(boards.plate_texture(placed.board), 0.0)[:1]   # see scenes.markers
    return ([Quad(origin, u, v, levels, "marker", cell=1.0)],
            boards.board_corners(origin, u, v, placed.board))


@functools.lru_cache(maxsize=4)
def build_scene(seed: int, sand_cover: float, algae: float, blocks: int,
                markers: plates.Placed | None = None,
                board: boards.BoardPlaced | None = None) -> Scene:
    """The room for these parameters. Cached: sets that differ only in camera or water share it."""
    floor_rng, seabed_rng, wall_rng, block_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence([seed, 4]).spawn(4))
    quads = [_floor_quad(floor_rng, sand_cover, algae), *_seabed_quads(seabed_rng),
             *_wall_quads(wall_rng), *_block_quads(block_rng, blocks)]
    placed, corners = _marker_quads(seed, markers, quads) if markers else ([], {})
    plate, board_points = _board_quad(seed, board, quads + placed) if board else ([], {})
    low = (INTERIOR[0] - WALL_THICKNESS, INTERIOR[1] - WALL_THICKNESS, 0.0)
    high = (INTERIOR[2] + WALL_THICKNESS, INTERIOR[3] + WALL_THICKNESS, WALL_HEIGHT)
    return Scene(quads + placed + plate, (low, high), WALL_FACES, corners, board_points)


def scene_for(params: dict) -> Scene:
    """The scene of a set's normalised parameters (scenes.presets.validate_spec)."""
    markers = params.get("markers")
    placed = None if markers is None else plates.Placed(
        markers["count"], markers["dictionary"], markers["size"], markers["spread"],
        tuple(params["area"]))
    return build_scene(params["seed"], params["sand_cover"], params["algae"], params["blocks"],
                       placed, boards.placed_from(params))
