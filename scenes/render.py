"""An exact renderer for textured planar quads: per-piece homography warps composited by depth.

For a plane seen by a pinhole camera, texture coordinates map to pixels by a homography and
inverse depth is an affine function of the pixel coordinates, so both are evaluated exactly per
pixel; nothing is tessellated into triangles. Cameras follow COLMAP: x = K (R X + t), pixel
centres at half-integers; OpenCV's routines put them at integers, hence the 0.5 shift below.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

NEAR = 0.02  # m; geometry closer than this to the camera is clipped away


@dataclass
class View:
    """A rendered frame: albedo (H, W, 3) uint8 RGB, inverse depth (H, W) float32 (0 where
    the ray meets no geometry), the index of the quad seen at each pixel (-1 for none) and the
    material's relief (H, W) uint8: how much millimetre detail it carries, 255 for rough stone
    (a texture's 4th channel; 255 for RGB textures)."""

    albedo: np.ndarray
    inv_depth: np.ndarray
    quad_id: np.ndarray
    relief: np.ndarray


def opencv_intrinsics(K: np.ndarray) -> np.ndarray:
    """COLMAP's K with the principal point moved to OpenCV's integer pixel-centre convention."""
    K = np.array(K, dtype=np.float64)
    K[0, 2] -= 0.5
    K[1, 2] -= 0.5
    return K


def clip_polygon(points: np.ndarray, normal, offset: float) -> np.ndarray:
    """The part of a convex polygon (N, D) where points @ normal >= offset (Sutherland-Hodgman)."""
    if len(points) == 0:
        return points
    side = points @ np.asarray(normal, dtype=np.float64) - offset
    if (side >= 0).all():                 # wholly kept: the common case, without the loop
        return points
    kept = []
    for i in range(len(points)):
        j = (i + 1) % len(points)
        if side[i] >= 0:
            kept.append(points[i])
        if (side[i] >= 0) != (side[j] >= 0):
            kept.append(points[i] + (points[j] - points[i]) * (side[i] / (side[i] - side[j])))
    return np.array(kept).reshape(-1, points.shape[1])


def _clip_to_frame(points: np.ndarray, width: int, height: int) -> np.ndarray:
    """Clip projected points to a slightly enlarged frame, keeping polygon coordinates small."""
    low, high = points.min(0), points.max(0)
    if low[0] >= -2.0 and low[1] >= -2.0 and high[0] <= width + 1.0 and high[1] <= height + 1.0:
        return points                     # wholly inside: nothing to clip
    for normal, offset in (((1, 0), -2.0), ((-1, 0), -(width + 1.0)),
                           ((0, 1), -2.0), ((0, -1), -(height + 1.0))):
        points = clip_polygon(points, normal, offset)
    return points


def _piece_grid(quad) -> np.ndarray:
    """The corners of the grid of rectangles the quad is cut into: (n_u + 1, n_v + 1, 3) world
    points, piece (i, j) having corners [i, j], [i + 1, j], [i + 1, j + 1], [i, j + 1]."""
    n_u = max(1, int(np.ceil(np.linalg.norm(quad.u) / quad.cell)))
    n_v = max(1, int(np.ceil(np.linalg.norm(quad.v) / quad.cell)))
    a = (np.arange(n_u + 1) / n_u)[:, None, None]
    b = (np.arange(n_v + 1) / n_v)[None, :, None]
    return quad.origin + a * quad.u + b * quad.v


def _piece_corners(grid: np.ndarray) -> np.ndarray:
    """Each piece's 4 corners in order (n_u, n_v, 4, D) from a grid of corners (n_u+1, n_v+1, D)."""
    return np.stack([grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]], axis=2)


def texel_homography(quad, K_cv, R, t) -> np.ndarray:
    """Homography from level-0 texel coordinates (OpenCV convention) to image pixels."""
    rows, cols = quad.levels[0].shape[:2]
    du, dv = quad.u / cols, quad.v / rows
    origin = quad.origin + 0.5 * du + 0.5 * dv   # texel centres sit half a texel inside
    return K_cv @ np.column_stack([R @ du, R @ dv, R @ origin + t])


def _mip_level(inv_H0: np.ndarray, point, levels: int) -> int:
    """The pyramid level whose texels are about one pixel in size around image point `point`;
    inv_H0 is the inverse of the level-0 texel homography (pixels to texels)."""
    p = np.array([[point[0], point[1], 1.0], [point[0] + 1, point[1], 1.0],
                  [point[0], point[1] + 1, 1.0]]) @ inv_H0.T
    p = p[:, :2] / p[:, 2:]
    (ax, ay), (bx, by) = p[1] - p[0], p[2] - p[0]
    area = abs(ax * by - ay * bx)
    level = int(np.floor(0.5 * np.log2(max(area, 1e-12)) + 0.3))
    return min(max(level, 0), levels - 1)


class _TexelMaps:
    """A quad's homographies from image pixels to the texels of each mip level, made once per
    level: a quad's pieces ask for the same few."""

    def __init__(self, H0: np.ndarray):
        self.H0, self.by_level = H0, {}

    def __call__(self, level: int) -> np.ndarray:
        if level not in self.by_level:
            scale = np.diag([2.0 ** level, 2.0 ** level, 1.0])  # pyrDown texel i sits at 2i below
            self.by_level[level] = np.linalg.inv(self.H0 @ scale)
        return self.by_level[level]


class _Frame:
    """The buffers of one frame being drawn, and the camera that draws it."""

    def __init__(self, K, R, t, size):
        self.K_cv, self.R, self.t = opencv_intrinsics(K), np.asarray(R, float), np.asarray(t, float)
        self.width, self.height = size
        self.albedo = np.zeros((self.height, self.width, 4), np.uint8)   # RGB + relief
        self.inv_depth = np.zeros((self.height, self.width), np.float32)
        self.quad_id = np.full((self.height, self.width), -1, np.int16)
        self.centre = -self.R.T @ self.t
        self.inv_K_cv = np.linalg.inv(self.K_cv)

    def draw(self, quad, index: int) -> None:
        if np.dot(self.centre - quad.origin, quad.normal) <= 1e-9:
            return                                          # seen from behind
        if not self._may_show(quad.corners()[None, None])[0, 0]:
            return            # the whole quad off-frame, so each of its (convex) pieces too
        H0 = texel_homography(quad, self.K_cv, self.R, self.t)
        n_cam = self.R @ quad.normal
        e = float(n_cam @ (self.R @ quad.origin + self.t))  # plane: n_cam . X = e, with e < 0
        plane = self.inv_K_cv.T @ n_cam / e                 # inverse depth = plane . (x, y, 1)
        inv_H0, texel_maps = np.linalg.inv(H0), _TexelMaps(H0)
        corners = _piece_corners(_piece_grid(quad))
        for i, j in zip(*np.nonzero(self._may_show(corners))):
            self._draw_piece(quad, index, corners[i, j], texel_maps, inv_H0, plane)

    def _may_show(self, corners: np.ndarray) -> np.ndarray:
        """Which pieces (n_u, n_v) of corners (n_u, n_v, 4, 3) can reach the frame: all but
        those wholly closer than NEAR or wholly in front but beyond one side of the enlarged
        frame, exactly the pieces the clipping in _draw_piece would empty. Tested for all
        pieces at once, since most are off-frame and clipping them one by one is slow. Both
        tests are half-spaces in camera space (z < NEAR, x + 2 z < 0, ...), so what fails for a
        polygon's corners fails for every point inside it."""
        cam = corners @ self.R.T + self.t
        behind = (cam[..., 2] < NEAR).all(-1)
        in_front = (cam[..., 2] >= NEAR).all(-1)
        pix = cam @ self.K_cv.T
        with np.errstate(divide="ignore", invalid="ignore"):
            x, y = pix[..., 0] / pix[..., 2], pix[..., 1] / pix[..., 2]
        outside = ((x < -2.0).all(-1) | (x > self.width + 1.0).all(-1)
                   | (y < -2.0).all(-1) | (y > self.height + 1.0).all(-1))
        return ~behind & ~(in_front & outside)

    def _draw_piece(self, quad, index, corners, texel_maps, inv_H0, plane) -> None:
        cam = clip_polygon(corners @ self.R.T + self.t, (0, 0, 1), NEAR)
        if len(cam) < 3:
            return
        pix = cam @ self.K_cv.T
        poly = _clip_to_frame(pix[:, :2] / pix[:, 2:], self.width, self.height)
        if len(poly) < 3:
            return
        x0, y0 = np.maximum(np.floor(poly.min(0)).astype(int), 0)
        x1, y1 = np.minimum(np.ceil(poly.max(0)).astype(int) + 1, (self.width, self.height))
        if x1 <= x0 or y1 <= y0:
            return
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillConvexPoly(mask, np.round((poly - (x0, y0)) * 256).astype(np.int32), 1,
                           lineType=cv2.LINE_8, shift=8)
        # inverse depth is affine in (x, y): a row plus a column, no coordinate grids needed
        inv = ((plane[0] * np.arange(x0, x1, dtype=np.float32))[None, :]
               + (plane[1] * np.arange(y0, y1, dtype=np.float32))[:, None] + plane[2])
        write = (mask > 0) & (inv > self.inv_depth[y0:y1, x0:x1])
        if not write.any():
            return
        level = _mip_level(inv_H0, poly.mean(0), len(quad.levels))
        to_texel = texel_maps(level) @ np.array([[1, 0, x0], [0, 1, y0], [0, 0, 1.0]])
        texels = cv2.warpPerspective(quad.levels[level], to_texel, (x1 - x0, y1 - y0),
                                     flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                     borderMode=cv2.BORDER_REPLICATE)
        if texels.shape[2] == 3:
            texels = np.dstack([texels, np.full(texels.shape[:2], 255, np.uint8)])
        # an RGBA texel as one uint32: a masked copy of whole texels, 4x fewer elements
        np.copyto(self.albedo[y0:y1, x0:x1].view(np.uint32)[..., 0],
                  np.ascontiguousarray(texels).view(np.uint32)[..., 0], where=write)
        np.copyto(self.inv_depth[y0:y1, x0:x1], inv, where=write, casting="same_kind")
        self.quad_id[y0:y1, x0:x1][write] = index


def render_view(scene, K, R, t, size) -> View:
    """Draw every quad of `scene` seen by camera (K, R, t) into a frame of size (W, H).

    K is in COLMAP's convention; R, t map world to camera (cam_from_world)."""
    frame = _Frame(K, R, t, size)
    for index, quad in enumerate(scene.quads):
        frame.draw(quad, index)
    return View(cv2.cvtColor(frame.albedo, cv2.COLOR_RGBA2RGB), frame.inv_depth, frame.quad_id,
                cv2.extractChannel(frame.albedo, 3))
