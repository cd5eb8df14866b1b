"""The objects of the tank, placed in the rig frame, with their painted textures.

- plane: the reference's flat accuracy sample, an A3 sheet (297 × 420 mm) in portrait, turned
  20° about the vertical so that neither camera sees it square on; matte white paint with a
  faint speckle (texture contrast 0.15), enough for a correlation window in clear water.
- cylinder: radius 150 mm, height 400 mm, the same paint.
- amphora: a surface of revolution 360 mm high, up to 140 mm in radius, terracotta with
  painted dark bands and blotches over a fine grain (a strongly textured ceramic).
- mask: a face mask's front, a convex egg-shaped surface of revolution 260 mm high and up to
  200 mm wide (narrower at the chin than at the brow), painted dark (reflectance 0.08) with
  only a faint broad mottle (texture contrast 0.05 over 15-30 mm patches, no fine grain): too
  little for passive matching to lock onto, while the projector's patterns still give active
  stereo its edges. Its axis is vertical like the amphora's: a horizontal axis would turn the
  profile's open ends towards cameras 0.31 m either side of the object (or need a profile
  closing to a point, whose infinite slope a spline cannot follow), while ends facing up and
  down stay out of the cameras' and the projector's view.
Each is centred on `centre` (the point the rig's axes cross), axis vertical.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.ndimage import map_coordinates

from . import textures
from .tank_shapes import Rectangle, Revolution

OBJECTS = ("plane", "cylinder", "amphora", "mask")
# the amphora's profile: (height, radius) in metres, toe to rim
AMPHORA_PROFILE = ((-0.18, 0.035), (-0.16, 0.055), (-0.12, 0.10), (-0.06, 0.133), (0.0, 0.14),
                   (0.05, 0.12), (0.09, 0.075), (0.12, 0.048), (0.15, 0.042), (0.18, 0.052))
# the mask's profile, chin to brow: concave (a convex surface), widest just above the middle
MASK_PROFILE = ((-0.13, 0.045), (-0.10, 0.075), (-0.05, 0.095), (0.0, 0.10), (0.05, 0.098),
                (0.09, 0.085), (0.13, 0.055))
WHITE_PAINT = (0.80, 0.80, 0.78)          # B, G, R reflectance
TERRACOTTA = (0.22, 0.36, 0.62)
DARK_PAINT = (0.06, 0.06, 0.07)
MASK_PAINT = (0.08, 0.08, 0.085)
MASK_CONTRAST = 0.05


@dataclass(frozen=True)
class TankObject:
    """A shape at pose X_rig = R · X_local + t, with a texture (h, w, 3) BGR reflectance over
    uv ∈ [0, 1]² (u wraps round a surface of revolution)."""

    name: str
    shape: Rectangle | Revolution
    R: np.ndarray
    t: np.ndarray
    texture: np.ndarray

    def intersect(self, origins, dirs):
        """(s, rig points, rig normals, BGR reflectance) for rays in the rig frame; s = inf and
        reflectance 0 on a miss."""
        local_o = (origins - self.t) @ self.R
        local_d = dirs @ self.R
        s, normal, uv = self.shape.intersect(local_o, local_d)
        hit = np.isfinite(s)
        points = origins + np.where(hit, s, 0.0)[..., None] * dirs
        albedo = np.where(hit[..., None], self._sample(uv), 0.0)
        return s, points, normal @ self.R.T, albedo

    def signed_distance(self, points):
        """Signed distance (m) of rig points (…, 3) to the surface, positive outside."""
        return self.shape.signed_distance((np.asarray(points, float) - self.t) @ self.R)

    def _sample(self, uv):
        height, width = self.texture.shape[:2]
        rows = np.clip(uv[..., 1], 0, 1) * (height - 1)
        cols = np.nan_to_num(uv[..., 0]) * width - 0.5
        coords = np.stack([rows.ravel(), cols.ravel()])
        planes = [map_coordinates(self.texture[..., c], coords, order=1, mode="grid-wrap")
                  for c in range(3)]
        return np.stack(planes, -1).reshape(uv.shape[:-1] + (3,))


def make_object(name: str, centre, seed: int = 0, painted: bool = True) -> TankObject:
    """One of OBJECTS, centred on `centre` (rig frame), its texture from `seed`. `painted`
    False leaves the texture out (one black texel): what measuring a cloud against the exact
    surface needs, without the second or so the amphora's paint takes to make."""
    if name not in SHAPES:
        raise ValueError(f"object: {name!r} is not one of {', '.join(OBJECTS)}")
    shape, yaw_deg = SHAPES[name]()
    texture = PAINTS[name](np.random.default_rng(seed)) if painted else \
        np.zeros((1, 1, 3), np.float32)
    # local y is up (rig -y), local z faces the cameras (rig -z), then the yaw
    flip = np.diag([1.0, -1.0, -1.0])
    return TankObject(name, shape, _yaw(np.radians(yaw_deg)) @ flip, np.asarray(centre, float),
                      texture)


def _yaw(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _paint(rng, shape, base, contrast: float, cell: float, octaves: int = 3) -> np.ndarray:
    grain = textures.fbm(rng, shape, cell, octaves=octaves)
    return np.clip(np.array(base)[None, None, :] * (1 + contrast * grain[..., None]), 0, 1)


def _plane_paint(rng):
    return _paint(rng, (840, 594), WHITE_PAINT, 0.15, 8)


def _cylinder_paint(rng):
    return _paint(rng, (800, 1885), WHITE_PAINT, 0.15, 8)


def _amphora_paint(rng):
    shape = (1024, 2048)
    body = _paint(rng, shape, TERRACOTTA, 0.35, 14)
    # painted decoration: broad bands round the body, broken up by blotches
    v = np.linspace(0, 1, shape[0])[:, None]
    bands = (np.sin(2 * np.pi * 7 * v + 1.5 * textures.fbm(rng, shape, 96)) > 0.55)
    blotches = textures.fbm(rng, shape, 40) > 0.9
    dark = (bands | blotches)[..., None]
    texture = np.where(dark, np.array(DARK_PAINT) * (1 + 0.3 * textures.fbm(rng, shape, 6)
                                                     [..., None]), body)
    return np.clip(texture, 0, 1).astype(np.float32)


def _mask_paint(rng):
    # 0.5 mm texels as on the plane: 260 mm high, 2π · 100 mm round; the paint's mottle is
    # broad (30 and 15 mm patches) with no finer grain: at 0.05 contrast a fine grain (4 mm
    # and below) still gave SGBM as many points as on the amphora, since the exposure lifts
    # the dark paint to the same signal as a bright one
    return _paint(rng, (520, 1257), MASK_PAINT, MASK_CONTRAST, 60, octaves=2).astype(np.float32)


def _profile(profile):
    heights, radii = zip(*profile)
    return Revolution(heights, radii)


# each object's exact shape and yaw (degrees), and its paint from a random generator: apart,
# so that the shape is had without the paint
SHAPES: dict[str, Callable] = {
    "plane": lambda: (Rectangle(0.297, 0.420), 20.0),
    "cylinder": lambda: (Revolution((-0.2, 0.2), (0.15, 0.15)), 0.0),
    "amphora": lambda: (_profile(AMPHORA_PROFILE), 0.0),
    "mask": lambda: (_profile(MASK_PROFILE), 0.0)}
PAINTS: dict[str, Callable] = {"plane": _plane_paint, "cylinder": _cylinder_paint,
                               "amphora": _amphora_paint, "mask": _mask_paint}
