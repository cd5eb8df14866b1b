"""A texture for the final mesh baked from the photographs through the sparse model's cameras.

No installed library bakes a texture from calibrated photographs (Open3D's colour-map
optimisation recolours vertices, trimesh and xatlas only carry UVs), so the baking is written
here with numpy and OpenCV:

1. each face gets a score in each view: its projected area in pixels (the resolution it is
   seen at) times the cosine of the viewing angle, zero when it faces away, leaves the image
   or is hidden (a ray from the camera to its centre hits another face first);
2. each vertex keeps the `BLEND_VIEWS` best views of its faces, with their mean scores;
3. each texel of the atlas is a point of one face, and its colour is the mean of its views'
   colours weighted by the vertex weights interpolated across the face — the weights vary
   continuously over the surface, so there is no seam where neighbouring faces chose
   different photographs.

Cameras are projected through pycolmap's own camera model (its distortion included), so the
original images are sampled exactly where an undistorted copy would be: no resampled copy of
every photograph is written. Colours are blended in the images' 8-bit sRGB values.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .atlas import Atlas

BLEND_VIEWS = 3                  # views blended per vertex: enough to hide seams, few to blur
MIN_SIDE, MAX_SIDE = 512, 8192   # the texture's side, from the photos' resolution (texture_side)
REMAP_ROW = 1024


@dataclass
class View:
    """One registered photograph: `image` H×W×3 uint8 RGB, its pycolmap camera, and the pose
    x_cam = rotation·x_world + translation."""

    name: str
    image: np.ndarray
    camera: object
    rotation: np.ndarray
    translation: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return -self.rotation.T @ self.translation

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel positions (n, 2) in COLMAP's convention (0, 0 = a corner of the first pixel)
        and depths (n,) of world points (n, 3)."""
        cam = points @ self.rotation.T + self.translation
        pixels = self.camera.img_from_cam(np.ascontiguousarray(cam), check_cheirality=False)
        return np.asarray(pixels, np.float64), cam[:, 2]


def raycaster(vertices: np.ndarray, faces: np.ndarray):
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(faces, np.uint32)))
    return scene


def face_scores(vertices: np.ndarray, faces: np.ndarray, views: list[View]) -> np.ndarray:
    """(M faces, V views) float64: projected area × cos(viewing angle), 0 where unusable."""
    corners = vertices[faces]                                       # (m, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    centres = corners.mean(axis=1)
    scene = raycaster(vertices, faces)
    scores = np.zeros((len(faces), len(views)))
    for j, view in enumerate(views):
        pixels, depth = view.project(corners.reshape(-1, 3))
        pixels, depth = pixels.reshape(-1, 3, 2), depth.reshape(-1, 3)
        height, width = view.image.shape[:2]
        inside = np.all((depth > 0) & (pixels[..., 0] >= 0) & (pixels[..., 0] < width)
                        & (pixels[..., 1] >= 0) & (pixels[..., 1] < height), axis=1)
        edge1, edge2 = pixels[:, 1] - pixels[:, 0], pixels[:, 2] - pixels[:, 0]
        area = np.abs(edge1[:, 0] * edge2[:, 1] - edge1[:, 1] * edge2[:, 0]) / 2
        towards = view.centre - centres
        distance = np.linalg.norm(towards, axis=1)
        # Poisson meshes are not consistently oriented everywhere: the face's side is taken
        # from the view, so only grazing angles (|cos| small) score low
        cosine = np.abs(np.einsum("ij,ij->i", normals, towards)) / np.maximum(distance, 1e-300)
        seen = inside & _unoccluded(scene, view.centre, centres, distance)
        scores[:, j] = np.where(seen, area * cosine, 0.0)
    return scores


def _unoccluded(scene, centre: np.ndarray, points: np.ndarray,
                distance: np.ndarray) -> np.ndarray:
    """Whether the ray from `centre` reaches each point (n, 3) before hitting another face."""
    import open3d as o3d

    directions = (points - centre) / np.maximum(distance, 1e-300)[:, None]
    rays = np.hstack([np.broadcast_to(centre, points.shape), directions]).astype(np.float32)
    hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
    return hit >= distance * (1 - 1e-3)


def texture_side(scores: np.ndarray, coverage: float = 0.6) -> int:
    """The texture's side (a power of two in [MIN_SIDE, MAX_SIDE]) that gives each face about
    as many texels as pixels in its best view, with the charts covering `coverage` of it."""
    pixels = float(scores.max(axis=1).sum()) if scores.size else 0.0
    side = 2 ** int(np.ceil(np.log2(max(np.sqrt(pixels / coverage), 1.0))))
    return int(np.clip(side, MIN_SIDE, MAX_SIDE))


def vertex_weights(faces: np.ndarray, scores: np.ndarray, count: int) -> np.ndarray:
    """(N vertices, V) the mean score of each vertex's faces per view, all but the `count`
    best views of each vertex set to 0."""
    n = int(faces.max()) + 1
    sums = np.zeros((n, scores.shape[1]))
    hits = np.zeros(n)
    for k in range(3):
        np.add.at(sums, faces[:, k], scores)
        np.add.at(hits, faces[:, k], 1)
    weights = sums / np.maximum(hits, 1)[:, None]
    if scores.shape[1] > count:
        cut = np.partition(weights, -count, axis=1)[:, -count][:, None]
        weights = np.where(weights >= cut, weights, 0.0)
    return weights


def texel_points(atlas: Atlas) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, face, barycentric (n, 3)) of every texel whose centre lies on a chart: the
    atlas's triangles are laid flat in texel space and hit by one ray per texel."""
    import open3d as o3d

    side = atlas.size
    flat = np.column_stack([atlas.uv[:, 0] * side, (1 - atlas.uv[:, 1]) * side,
                            np.zeros(len(atlas.uv))])
    scene = raycaster(flat, atlas.faces)
    rows, cols = np.mgrid[0:side, 0:side]
    origins = np.column_stack([cols.ravel() + 0.5, rows.ravel() + 0.5, np.ones(side * side)])
    rays = np.hstack([origins, np.tile([0.0, 0.0, -1.0], (side * side, 1))]).astype(np.float32)
    found = scene.cast_rays(o3d.core.Tensor(rays))
    face = found["primitive_ids"].numpy().astype(np.int64)
    hit = face != np.iinfo(np.uint32).max
    uv = found["primitive_uvs"].numpy()[hit].astype(np.float64)
    bary = np.column_stack([1 - uv.sum(axis=1), uv])
    return rows.ravel()[hit], cols.ravel()[hit], face[hit], bary


@dataclass
class Baked:
    """The atlas, the texture (side×side×3 uint8 RGB, row 0 at v = 1) and what was measured."""

    atlas: Atlas
    image: np.ndarray
    info: dict


def bake(vertices: np.ndarray, faces: np.ndarray, views: list[View],
         side: int | None = None) -> Baked:
    """Atlas and texture of the mesh (vertices (N, 3), faces (M, 3)) from `views`; `side`
    None: texture_side of the faces' best projected areas."""
    from .atlas import make_atlas

    vertices, faces = np.asarray(vertices, np.float64), np.asarray(faces, np.int64)
    scores = face_scores(vertices, faces, views)
    atlas = make_atlas(vertices, faces, side or texture_side(scores))
    rows, cols, face, bary = texel_points(atlas)
    corners = faces[face]                                        # mesh vertices of each texel
    weights = np.zeros((len(face), len(views)), np.float32)
    per_vertex = vertex_weights(faces, scores, BLEND_VIEWS).astype(np.float32)
    for k in range(3):
        weights += bary[:, k, None].astype(np.float32) * per_vertex[corners[:, k]]
    weights *= scores[face] > 0
    lone = weights.sum(axis=1) <= 0      # a face none of its vertices' best views sees whole
    weights[lone] = scores[face[lone]]
    points = np.einsum("nk,nkd->nd", bary, vertices[corners])
    colours = _blend(points, weights, views)
    image = np.zeros((atlas.size, atlas.size, 3), np.float32)
    filled = np.zeros((atlas.size, atlas.size), bool)
    image[rows, cols], filled[rows, cols] = colours, weights.sum(axis=1) > 0
    unseen = float(np.mean(scores.max(axis=1) <= 0))
    return Baked(atlas, _pad(image, filled), {
        "texture_px": atlas.size, "charts_share": round(atlas.utilisation, 4),
        "texels": int(filled.sum()), "views": len(views), "blend_views": BLEND_VIEWS,
        "faces_unseen_share": round(unseen, 4)})


def _blend(points: np.ndarray, weights: np.ndarray, views: list[View]) -> np.ndarray:
    """(n, 3) float32 the weighted mean colour of each point over the views (bilinear)."""
    total = np.zeros((len(points), 3), np.float32)
    for j, view in enumerate(views):
        use = np.flatnonzero(weights[:, j] > 0)
        if len(use) == 0:
            continue
        pixels, _ = view.project(points[use])
        # COLMAP puts pixel centres at +0.5, OpenCV at integers; remap wants a map under
        # 32767 rows, so the points go in rows of REMAP_ROW
        maps = np.zeros((-(-len(use) // REMAP_ROW) * REMAP_ROW, 2), np.float32)
        maps[:len(use)] = pixels - 0.5
        sampled = cv2.remap(view.image, maps.reshape(-1, REMAP_ROW, 2), None,
                            cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        sampled = sampled.reshape(-1, 3)[:len(use)]
        total[use] += weights[use, j, None] * sampled.astype(np.float32)
    return total / np.maximum(weights.sum(axis=1), 1e-30)[:, None]


def _pad(image: np.ndarray, filled: np.ndarray, rounds: int = 8) -> np.ndarray:
    """uint8 texture with each chart's colours spread a few texels past its border, so the
    sampling of a viewer's bilinear filter and mip levels at a chart's edge stays in colour."""
    weight = filled.astype(np.float32)
    image = image * weight[..., None]
    for _ in range(rounds):
        spread = cv2.blur(image, (3, 3))
        count = cv2.blur(weight, (3, 3))
        grow = (weight == 0) & (count > 0)
        image[grow] = spread[grow] / count[grow, None]
        weight[grow] = 1.0
    return np.clip(image + 0.5, 0, 255).astype(np.uint8)
