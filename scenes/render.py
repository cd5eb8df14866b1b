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
    for normal, offset in (((1, 0), -2.0), ((-1, 0), -(width + 1.0)),
                           ((0, 1), -2.0), ((0, -1), -(height + 1.0))):
        points = clip_polygon(points, normal, offset)
    return points


def _pieces(quad):
    """The quad cut into a grid of rectangles, each as its 4 world corners (4, 3)."""
    n_u = max(1, int(np.ceil(np.linalg.norm(quad.u) / quad.cell)))
    n_v = max(1, int(np.ceil(np.linalg.norm(quad.v) / quad.cell)))
    for i in range(n_u):
        for j in range(n_v):
            a0, a1, b0, b1 = i / n_u, (i + 1) / n_u, j / n_v, (j + 1) / n_v
            corners = [quad.origin + a * quad.u + b * quad.v
                       for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]
            yield np.array(corners)


def texel_homography(quad, K_cv, R, t) -> np.ndarray:
    """Homography from level-0 texel coordinates (OpenCV convention) to image pixels."""
    rows, cols = quad.levels[0].shape[:2]
    du, dv = quad.u / cols, quad.v / rows
    origin = quad.origin + 0.5 * du + 0.5 * dv   # texel centres sit half a texel inside
    return K_cv @ np.column_stack([R @ du, R @ dv, R @ origin + t])


def _mip_level(H0: np.ndarray, point, levels: int) -> int:
    """The pyramid level whose texels are about one pixel in size around image point `point`."""
    inv = np.linalg.inv(H0)
    p = np.array([[point[0], point[1], 1.0], [point[0] + 1, point[1], 1.0],
                  [point[0], point[1] + 1, 1.0]]) @ inv.T
    p = p[:, :2] / p[:, 2:]
    (ax, ay), (bx, by) = p[1] - p[0], p[2] - p[0]
    area = abs(ax * by - ay * bx)
    level = int(np.floor(0.5 * np.log2(max(area, 1e-12)) + 0.3))
    return min(max(level, 0), levels - 1)


class _Frame:
    """The buffers of one frame being drawn, and the camera that draws it."""

    def __init__(self, K, R, t, size):
        self.K_cv, self.R, self.t = opencv_intrinsics(K), np.asarray(R, float), np.asarray(t, float)
        self.width, self.height = size
        self.albedo = np.zeros((self.height, self.width, 4), np.uint8)   # RGB + relief
        self.inv_depth = np.zeros((self.height, self.width), np.float32)
        self.quad_id = np.full((self.height, self.width), -1, np.int16)
        self.centre = -self.R.T @ self.t

    def draw(self, quad, index: int) -> None:
        if np.dot(self.centre - quad.origin, quad.normal) <= 1e-9:
            return                                          # seen from behind
        H0 = texel_homography(quad, self.K_cv, self.R, self.t)
        n_cam = self.R @ quad.normal
        e = float(n_cam @ (self.R @ quad.origin + self.t))  # plane: n_cam . X = e, with e < 0
        plane = np.linalg.inv(self.K_cv).T @ n_cam / e      # inverse depth = plane . (x, y, 1)
        for corners in _pieces(quad):
            self._draw_piece(quad, index, corners, H0, plane)

    def _draw_piece(self, quad, index, corners, H0, plane) -> None:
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
        ys, xs = np.mgrid[y0:y1, x0:x1].astype(np.float32)
        inv = plane[0] * xs + plane[1] * ys + plane[2]
        write = (mask > 0) & (inv > self.inv_depth[y0:y1, x0:x1])
        if not write.any():
            return
        level = _mip_level(H0, poly.mean(0), len(quad.levels))
        scale = np.diag([2.0 ** level, 2.0 ** level, 1.0])  # pyrDown texel i sits at 2i below
        to_texel = np.linalg.inv(H0 @ scale) @ np.array([[1, 0, x0], [0, 1, y0], [0, 0, 1.0]])
        texels = cv2.warpPerspective(quad.levels[level], to_texel, (x1 - x0, y1 - y0),
                                     flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                     borderMode=cv2.BORDER_REPLICATE)
        if texels.shape[2] == 3:
            texels = np.dstack([texels, np.full(texels.shape[:2], 255, np.uint8)])
        self.albedo[y0:y1, x0:x1][write] = texels[write]
        self.inv_depth[y0:y1, x0:x1][write] = inv[write]
        self.quad_id[y0:y1, x0:x1][write] = index


def render_view(scene, K, R, t, size) -> View:
    """Draw every quad of `scene` seen by camera (K, R, t) into a frame of size (W, H).

    K is in COLMAP's convention; R, t map world to camera (cam_from_world)."""
    frame = _Frame(K, R, t, size)
    for index, quad in enumerate(scene.quads):
        frame.draw(quad, index)
    return View(np.ascontiguousarray(frame.albedo[..., :3]), frame.inv_depth, frame.quad_id,
                np.ascontiguousarray(frame.albedo[..., 3]))
