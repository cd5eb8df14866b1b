"""Where the pictures of the final model are taken from: three views framed on the model and
its cameras.

The views are named for a survey of a floor: `top` looks the way the photographs looked on
average (straight down for an aerial survey, at the wall for a facade), `oblique` 40° above
the model's long side and 30° round from it, `front` at that side from 15° up. When the
cameras look every way (round an object) their mean direction says nothing, and the model's
thinnest axis, from the cameras' side, takes its place.

Each view is a pinhole camera in COLMAP's convention (x right, y down, z forward; pixel
centres at +0.5), set back until the model's bounding box and every camera centre are in the
picture, so the cameras' markers always land in it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenes.layouts import look

SIZE = (640, 480)            # width, height in pixels
FIELD_OF_VIEW = 45.0         # horizontal, degrees: little perspective distortion, some depth
MARGIN = 1.08                # room round the framed points
CONCENTRATED = 0.5           # |mean viewing direction| above this: the cameras agree on one


@dataclass(frozen=True)
class Viewpoint:
    """A pinhole camera: x_cam = rotation·(x_world − eye); pixels = focal·x/z + centre."""

    name: str
    rotation: np.ndarray
    eye: np.ndarray
    focal: float
    width: int
    height: int

    @property
    def intrinsics(self) -> np.ndarray:
        return np.array([[self.focal, 0.0, self.width / 2], [0.0, self.focal, self.height / 2],
                         [0.0, 0.0, 1.0]])

    def extrinsics(self, origin: np.ndarray) -> np.ndarray:
        """4×4 world-to-camera for world coordinates taken relative to `origin` (the renderer
        centres the mesh there, as Open3D's scene is float32)."""
        matrix = np.eye(4)
        matrix[:3, :3] = self.rotation
        matrix[:3, 3] = -self.rotation @ (self.eye - origin)
        return matrix

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel positions (n, 2), (0, 0) a corner of the first pixel, and depths (n,)."""
        cam = (np.asarray(points, float) - self.eye) @ self.rotation.T
        depth = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            pixels = self.focal * cam[:, :2] / depth[:, None] + [self.width / 2,
                                                                  self.height / 2]
        return pixels, depth


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)


def model_axes(vertices: np.ndarray, centres: np.ndarray,
               directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(down, long, side): unit vectors, down the way the pictures' `top` looks, long the
    model's longest extent across it, side = down × long."""
    spread = vertices - vertices.mean(axis=0)
    axes = np.linalg.svd(spread[:: max(len(spread) // 20000, 1)], full_matrices=False)[2]
    mean_direction = directions.mean(axis=0) if len(directions) else np.zeros(3)
    if np.linalg.norm(mean_direction) > CONCENTRATED:
        down = _unit(mean_direction)
    else:
        down = axes[2]
        if len(centres) and (centres.mean(axis=0) - vertices.mean(axis=0)) @ down > 0:
            down = -down               # the cameras are on the side the top view looks from
    # the longest axis that is not the down direction itself, made square to it
    long = next(a for a in axes if np.linalg.norm(np.cross(a, down)) > 0.3)
    long = _unit(long - (long @ down) * down)
    return down, long, np.cross(down, long)


def framed(name: str, forward: np.ndarray, up: np.ndarray, target: np.ndarray,
           points: np.ndarray, size=SIZE, fov: float = FIELD_OF_VIEW) -> Viewpoint:
    """A camera looking along `forward` at about `target`, image top towards `up`, set back
    just far enough that every one of `points` is in the picture (with MARGIN round them)."""
    width, height = size
    rotation, _ = look(np.zeros(3), forward, up)
    relative = (np.asarray(points, float) - target) @ rotation.T   # camera axes at the target
    # aim at the middle of the points across the view, not at `target`: cameras on one side
    # of the model would otherwise leave as much empty room on the other
    middle = (relative.min(axis=0) + relative.max(axis=0)) / 2
    middle[2] = 0.0
    target = target + middle @ rotation
    relative = relative - middle
    tan_x = np.tan(np.radians(fov) / 2)
    tan_y = tan_x * height / width
    # a point at (x, y, z) is in the picture from distance d when |x| <= tan_x·(d + z), …
    needed = np.maximum(np.abs(relative[:, 0]) * MARGIN / tan_x,
                        np.abs(relative[:, 1]) * MARGIN / tan_y) - relative[:, 2]
    # … and in front of the camera: nothing nearer than a tenth of the framed extent
    extent = float(np.ptp(relative, axis=0).max()) or 1.0
    needed = np.maximum(needed, 0.1 * extent - relative[:, 2])
    eye = target - rotation[2] * float(needed.max())
    return Viewpoint(name, rotation, eye, (width / 2) / tan_x, width, height)


def standard_views(vertices: np.ndarray, centres: np.ndarray, directions: np.ndarray,
                   size=SIZE) -> list[Viewpoint]:
    """top, oblique and front, framing the model's bounding box and the camera centres."""
    down, long, side = model_axes(vertices, centres, directions)
    # the bounding box in the model's own axes: a box along the world's axes is wider than a
    # model that lies diagonally in it, and frames it smaller
    axes = np.stack([long, side, down])
    along = vertices @ axes.T
    low, high = along.min(axis=0), along.max(axis=0)
    target = (low + high) / 2 @ axes
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                        for z in (low[2], high[2])]) @ axes
    points = np.vstack([corners, centres]) if len(centres) else corners

    def towards(elevation: float, azimuth: float = 0.0) -> np.ndarray:
        """The viewing direction from `elevation` degrees above the long side, turned
        `azimuth` degrees round the down axis."""
        e, a = np.radians(elevation), np.radians(azimuth)
        across = np.cos(a) * side + np.sin(a) * long
        return _unit(np.sin(e) * down + np.cos(e) * across)

    return [framed("top", down, -side, target, points, size),
            framed("oblique", towards(40, 30), -down, target, points, size),
            framed("front", towards(15), -down, target, points, size)]
