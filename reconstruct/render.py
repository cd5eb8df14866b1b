"""Pictures of a mesh: one ray per pixel through Open3D's raycasting scene, the hit face's
colour (its texture at the interpolated UV, else its interpolated vertex colours) shaded by
Lambert's law, and the photographs' camera centres drawn on top as small markers.

Open3D's own renderer needs an EGL or X display, which a headless machine lacks; casting rays
needs neither and gives, per pixel, the face hit, the barycentric coordinates of the hit and
the face's normal — all a flat-shaded picture takes. A 50 000-face mesh at 640×480 casts in a
fraction of a second on two cores.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .exports import texture_colours
from .texture import raycaster
from .viewpoints import Viewpoint

BACKGROUND = (246, 246, 246)
GREY = (180, 180, 180)            # a mesh without colours
AMBIENT = 0.35                    # the rest of the light falls along the normal
MARKER = (220, 40, 30)            # camera centres: red, outlined in white to stand out
MARKER_EDGE = (255, 255, 255)


@dataclass(frozen=True)
class Surface:
    """A triangle mesh (vertices (N, 3), faces (M, 3)) and its colours: a texture (H, W, 3)
    uint8 with the UVs of each face's corners (M, 3, 2), v up as in OBJ; else vertex colours
    (N, 3) uint8; else neither (grey)."""

    vertices: np.ndarray
    faces: np.ndarray
    corner_uv: np.ndarray | None = None
    texture: np.ndarray | None = None
    vertex_rgb: np.ndarray | None = None


def surface_colours(surface: Surface, faces: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(k, 3) float RGB at points of `faces` (k,) given by Open3D's barycentric (u, v) (k, 2):
    the point is (1 − u − v)·corner0 + u·corner1 + v·corner2."""
    weights = np.column_stack([1 - bary.sum(axis=1), bary])             # (k, 3)
    if surface.texture is not None:
        uv = np.einsum("kc,kcd->kd", weights, surface.corner_uv[faces])
        return texture_colours(surface.texture, uv).astype(np.float64)
    if surface.vertex_rgb is not None:
        corners = surface.vertex_rgb[surface.faces[faces]].astype(np.float64)  # (k, 3, 3)
        return np.einsum("kc,kcd->kd", weights, corners)
    return np.broadcast_to(np.asarray(GREY, np.float64), (len(faces), 3))


def _light(viewpoint: Viewpoint) -> np.ndarray:
    """A light from behind the viewer's left shoulder (so slopes facing it differ from those
    facing away), as a unit vector towards the light in world coordinates."""
    right, down, forward = viewpoint.rotation
    towards = -forward - 0.5 * down - 0.3 * right
    return towards / np.linalg.norm(towards)


def _shade(surface: Surface, viewpoint: Viewpoint, hits: dict) -> np.ndarray:
    """The picture (H, W, 3) uint8 of one view's ray hits."""
    ids = hits["primitive_ids"].numpy().reshape(-1)
    hit = np.isfinite(hits["t_hit"].numpy().reshape(-1))
    picture = np.empty((len(ids), 3), np.float64)
    picture[:] = BACKGROUND
    faces = ids[hit].astype(np.int64)
    colours = surface_colours(surface, faces,
                              hits["primitive_uvs"].numpy().reshape(-1, 2)[hit])
    normals = hits["primitive_normals"].numpy().reshape(-1, 3)[hit].astype(np.float64)
    # |cos|: a Poisson mesh is not consistently oriented everywhere, and a face seen from its
    # back is still the surface
    lambert = np.abs(normals @ _light(viewpoint))
    picture[hit] = colours * (AMBIENT + (1 - AMBIENT) * lambert)[:, None]
    return np.clip(picture, 0, 255).astype(np.uint8).reshape(viewpoint.height,
                                                             viewpoint.width, 3)


def draw_markers(picture: np.ndarray, viewpoint: Viewpoint, centres: np.ndarray,
                 surface_depth: np.ndarray) -> np.ndarray:
    """The camera centres (n, 3) as dots on `picture` (a copy): filled where the camera is in
    front of the surface, a ring where the model hides it; none behind the viewer or outside.
    `surface_depth` (H, W): the depth of the surface hit at each pixel (inf: none)."""
    picture = picture.copy()
    radius = max(3, viewpoint.width // 160)
    pixels, depth = viewpoint.project(centres)
    for (x, y), z in zip(pixels, depth):
        col, row = int(np.floor(x)), int(np.floor(y))
        if not (z > 0 and 0 <= col < viewpoint.width and 0 <= row < viewpoint.height):
            continue
        hidden = surface_depth[row, col] < z * (1 - 1e-3)
        if hidden:
            cv2.circle(picture, (col, row), radius, MARKER, 1, cv2.LINE_AA)
        else:
            cv2.circle(picture, (col, row), radius + 1, MARKER_EDGE, -1, cv2.LINE_AA)
            cv2.circle(picture, (col, row), radius, MARKER, -1, cv2.LINE_AA)
    return picture


def render_views(surface: Surface, viewpoints: list[Viewpoint],
                 cameras: np.ndarray | None = None) -> list[np.ndarray]:
    """One picture (H, W, 3) uint8 RGB per viewpoint, with the camera centres (n, 3) drawn
    when given. The mesh is centred before it goes into the float32 scene, so a model in a
    georeferenced frame keeps its millimetres."""
    import open3d as o3d

    origin = surface.vertices.mean(axis=0)
    scene = raycaster(surface.vertices - origin, surface.faces)
    pictures = []
    for viewpoint in viewpoints:
        rays = scene.create_rays_pinhole(
            o3d.core.Tensor(viewpoint.intrinsics), o3d.core.Tensor(viewpoint.extrinsics(origin)),
            viewpoint.width, viewpoint.height)
        hits = scene.cast_rays(rays)
        picture = _shade(surface, viewpoint, hits)
        if cameras is not None and len(cameras):
            # pinhole rays have a z of 1 in the camera frame: t_hit is the depth itself
            picture = draw_markers(picture, viewpoint, cameras, hits["t_hit"].numpy())
        pictures.append(picture)
    return pictures
