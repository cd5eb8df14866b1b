"""Synthetic checkerboard views with known intrinsics, distortion and poses, for calibration.

A planar board of (cols+1) × (rows+1) squares (cols × rows inner corners, OpenCV's count) with
a white margin, on a grey background, seen by one camera or by a two-camera rig. Every output
pixel is rendered exactly: its supersampled sample points are undistorted to rays with
cv2.undistortPoints, each ray (from the centre of projection, or as it leaves a housing's port:
scenes.housing) meets the board's plane, and the board's colour there is averaged over the
samples (anti-aliased edges, so the corners sit where the geometry puts them, to well under a
tenth of a pixel). Mild
Gaussian noise is added. The truth (camera matrix, distortion, rig R, T, the board's poses) is
written beside the images as truth.json, in OpenCV's conventions (pixel centres at integer
coordinates; X_right = R · X_left + T, in metres).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from doe.core.atomic import atomic_folder, write_bytes_atomic

BLACK, WHITE, BACKGROUND = 0.08, 0.92, 0.45
MARGIN_SQUARES = 0.8   # white border round the squares: findChessboardCorners needs a quiet zone
# the light's colour, per channel (B, G, R): the channels differ like a slightly blue cast
CHANNEL_GAIN = (1.0, 0.9, 0.7)


@dataclass(frozen=True)
class CameraTruth:
    """A pinhole camera with OpenCV distortion, in pixels of an image of `size` (w, h)."""

    size: tuple[int, int] = (640, 480)
    focal_px: float = 600.0
    principal_point: tuple[float, float] | None = None   # default: the image centre (+ a shift)
    k1: float = 0.0

    @property
    def matrix(self) -> np.ndarray:
        width, height = self.size
        cx, cy = self.principal_point or (width / 2 + 6.5, height / 2 - 4.25)
        return np.array([[self.focal_px, 0, cx], [0, self.focal_px, cy], [0, 0, 1]], float)

    @property
    def distortion(self) -> np.ndarray:
        return np.array([self.k1, 0, 0, 0, 0], float)

    def sample_rays(self, samples: int) -> tuple[np.ndarray, np.ndarray]:
        """The rays of samples × samples points per pixel: origins (the centre of projection)
        and directions (x/z, y/z, 1), (h·s, w·s, 3) float32, in the camera's frame."""
        return np.zeros(3, np.float32), _sample_rays(self, samples)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of camera-frame points (N, 3)."""
        pixels, _ = cv2.projectPoints(np.asarray(points, float).reshape(-1, 3), np.zeros(3),
                                      np.zeros(3), self.matrix, self.distortion)
        return pixels.reshape(-1, 2)

    def truth(self) -> dict:
        return {"image_size": list(self.size), "camera_matrix": self.matrix.tolist(),
                "distortion": self.distortion.tolist()}


@dataclass(frozen=True)
class Board:
    inner_corners: tuple[int, int] = (9, 6)
    square_m: float = 0.008

    def object_points(self) -> np.ndarray:
        """Inner corners in the board's plane (z = 0), row by row, like OpenCV finds them."""
        cols, rows = self.inner_corners
        grid = np.mgrid[1:cols + 1, 1:rows + 1].T.reshape(-1, 2) * self.square_m
        return np.hstack([grid, np.zeros((len(grid), 1))])

    def outline(self) -> np.ndarray:
        """The four corners of the white margin, the part that must be in the image."""
        cols, rows = self.inner_corners
        low = -MARGIN_SQUARES * self.square_m
        high_x = (cols + 1 + MARGIN_SQUARES) * self.square_m
        high_y = (rows + 1 + MARGIN_SQUARES) * self.square_m
        return np.array([[low, low, 0], [high_x, low, 0], [high_x, high_y, 0], [low, high_y, 0]])

    def centre(self) -> np.ndarray:
        cols, rows = self.inner_corners
        return np.array([(cols + 1) / 2, (rows + 1) / 2, 0]) * self.square_m

    def shade(self, xy: np.ndarray) -> np.ndarray:
        """Reflectance at board coordinates (…, 2) in metres."""
        cols, rows = self.inner_corners
        u, v = xy[..., 0] / self.square_m, xy[..., 1] / self.square_m
        on_squares = (u >= 0) & (u < cols + 1) & (v >= 0) & (v < rows + 1)
        on_margin = ((u >= -MARGIN_SQUARES) & (u < cols + 1 + MARGIN_SQUARES)
                     & (v >= -MARGIN_SQUARES) & (v < rows + 1 + MARGIN_SQUARES))
        dark = (np.floor(u) + np.floor(v)) % 2 == 0
        shade = np.where(on_margin, WHITE, BACKGROUND)
        return np.where(on_squares & dark, BLACK, shade)

    def truth(self) -> dict:
        return {"inner_corners": list(self.inner_corners), "square_m": self.square_m}


@dataclass(frozen=True)
class Rig:
    """The right camera relative to the left: X_right = R · X_left + T."""

    baseline_m: float = 0.06
    convergence_deg: float = 0.0   # the right camera turned towards the left's axis by it

    def extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        angle = np.radians(self.convergence_deg)
        rotation, _ = cv2.Rodrigues(np.array([0.0, -angle, 0.0]))
        centre = np.array([self.baseline_m, 0.0, 0.0])   # the right camera, in the left's frame
        return rotation, -rotation @ centre


@dataclass
class ViewSet:
    """What write_checkerboard_set made: where, and the truth it was made from."""

    folder: Path
    camera: CameraTruth
    board: Board
    names: list[str]
    rig: Rig | None = None
    poses: list[tuple[list, list]] = field(default_factory=list)


def render_view(camera: CameraTruth, board: Board, rvec, tvec, *, samples: int = 3,
                noise: float = 0.01, rng: np.random.Generator | None = None) -> np.ndarray:
    """The board at pose (rvec, tvec: board → camera) as a BGR uint8 image, each pixel the
    mean of samples × samples points. `camera` is anything with CameraTruth's size,
    sample_rays and project (scenes.housing.HousedCamera: a lens behind a port); `board`
    anything with Board's shade, outline and centre (scenes.charuco.CharucoTarget)."""
    width, height = camera.size
    origins, directions = camera.sample_rays(samples)
    xy, hit = _on_board(origins, directions, rvec, tvec)
    shade = np.where(hit, board.shade(xy), BACKGROUND)
    grey = shade.reshape(height, samples, width, samples).mean(axis=(1, 3))
    rng = rng or np.random.default_rng(0)
    colour = grey[..., None] * np.array(CHANNEL_GAIN)
    colour = colour + rng.normal(0.0, noise, colour.shape)
    return np.clip(np.rint(colour * 255), 0, 255).astype(np.uint8)


def _on_board(origins, directions, rvec, tvec) -> tuple[np.ndarray, np.ndarray]:
    """Where rays (origins + s · directions, camera frame, (…, 3)) meet the board's plane, in
    board coordinates (…, 2), and whether they meet it in front of their origin."""
    rotation = cv2.Rodrigues(np.asarray(rvec, float))[0].astype(np.float32)
    # in the board's axes (v @ rotation is rotationᵀ · v) a ray o + s d meets the board where
    # its z is the board centre's, and its x, y there, less the centre's, are board coordinates
    start, step = origins @ rotation, directions @ rotation
    centre = np.ravel(tvec).astype(np.float32) @ rotation
    facing = np.abs(step[..., 2]) > 1e-12
    reach = (centre[2] - start[..., 2]) / np.where(facing, step[..., 2], 1.0)
    hit = facing & (reach > 0)        # NaN rays (totally reflected) compare False: no hit
    xy = start[..., :2] - centre[:2] + step[..., :2] * np.where(hit, reach, 0.0)[..., None]
    return xy, hit


def _sample_rays(camera: CameraTruth, samples: int, step: int = 4) -> np.ndarray:
    """Normalised image coordinates (x/z, y/z) of every sample point, (h·s, w·s, 2) float32.

    cv2.undistortPoints is iterative and costs about 0.1 µs a point, so it runs on a grid
    every `step` pixels only and cv2.remap interpolates it bilinearly to the samples: exact
    without distortion (the map is affine then), and with k1 = -0.15 at 640 px wide the
    interpolation is off by about 0.002 px."""
    width, height = camera.size
    coarse_x = np.arange(-step, width + 2 * step, step, dtype=np.float64)
    coarse_y = np.arange(-step, height + 2 * step, step, dtype=np.float64)
    grid = np.stack(np.meshgrid(coarse_x, coarse_y), -1)
    coarse = cv2.undistortPoints(grid.reshape(-1, 1, 2), camera.matrix, camera.distortion)
    coarse = coarse.reshape(len(coarse_y), len(coarse_x), 2).astype(np.float32)
    offsets = (np.arange(samples) + 0.5) / samples - 0.5
    fine_x = (np.arange(width)[:, None] + offsets).ravel()
    fine_y = (np.arange(height)[:, None] + offsets).ravel()
    map_x = np.broadcast_to(((fine_x + step) / step).astype(np.float32), (len(fine_y), len(fine_x)))
    map_y = np.broadcast_to(((fine_y + step) / step).astype(np.float32)[:, None],
                            (len(fine_y), len(fine_x)))
    rays = cv2.remap(coarse, np.ascontiguousarray(map_x), np.ascontiguousarray(map_y),
                     cv2.INTER_LINEAR)
    return np.concatenate([rays, np.ones(rays.shape[:2] + (1,), np.float32)], axis=-1)


def board_poses(views: int, board: Board, cameras: list[tuple[CameraTruth, np.ndarray,
                np.ndarray]], *, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """`views` poses (rvec, tvec in the first camera's frame) with tilts of up to about 50°
    about both axes, in-plane turns, distances from near to 1.5 times as far, offsets across
    the image; each is moved back until its margin lies inside every camera's image. Tilts
    and offsets are about the cameras' mean optical axis (a converging rig's bisector)."""
    rng = np.random.default_rng(seed)
    view = _mean_view(cameras)
    # steep tilts pin the principal point down: with tilts of up to 35° it came out up to
    # 1.3 px off over four seeds, with these 0.9 px
    tilts = [(0, 0), (42, 0), (-42, 0), (0, 42), (0, -42), (30, 30), (-30, 30), (30, -30),
             (-30, -30), (48, 14), (-14, 48), (17, -48)]
    poses = []
    for index in range(views):
        tilt_x, tilt_y = tilts[index % len(tilts)]
        angles = np.radians([tilt_x, tilt_y, rng.uniform(-20, 20)]) + rng.normal(0, 0.03, 3)
        rotation = view @ _rotation_xyz(angles)
        distance = 1.0 + (index % 3) / 4                      # relative to the nearest fit
        offset = rng.uniform(-0.25, 0.25, 2)
        poses.append(_fitted_pose(board, rotation, distance, offset, cameras, view))
    return poses


def _mean_view(cameras) -> np.ndarray:
    """A rotation (columns: axes in the first camera's frame) whose z is the cameras' mean
    optical axis and whose x is as near the first camera's x as that allows."""
    axis = np.mean([rotation[2] for _, rotation, _ in cameras], axis=0)
    z = axis / np.linalg.norm(axis)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def write_checkerboard_set(out_dir, *, camera: CameraTruth = CameraTruth(),
                           board: Board = Board(), views: int = 12, rig: Rig | None = None,
                           noise: float = 0.01, seed: int = 0, samples: int = 3) -> ViewSet:
    """Render `views` board poses into out_dir (view_00.png…; with a rig, left/ and right/
    with the same names) with truth.json; the folder appears complete or not at all.
    `camera`, `board` are as render_view takes them; `rig` anything with Rig's extrinsics()
    and baseline_m (both cameras are `camera`)."""
    out_dir = Path(out_dir)
    cameras = [(camera, np.eye(3), np.zeros(3))]
    if rig is not None:
        cameras.append((camera, *rig.extrinsics()))
    poses = board_poses(views, board, cameras, seed=seed)
    names = [f"view_{index:02d}.png" for index in range(views)]
    rng = np.random.default_rng(seed + 1)
    with atomic_folder(out_dir) as partial:
        for (rvec, tvec), name in zip(poses, names):
            for folder, (_, rotation, translation) in zip(_camera_folders(partial, rig), cameras):
                cam_rvec, cam_tvec = _in_camera(rvec, tvec, rotation, translation)
                image = render_view(camera, board, cam_rvec, cam_tvec, samples=samples,
                                    noise=noise, rng=rng)
                folder.mkdir(exist_ok=True)
                cv2.imwrite(str(folder / name), image)
        truth = _truth(camera, board, rig, poses, names)
        write_bytes_atomic(partial / "truth.json", json.dumps(truth, indent=1).encode())
    return ViewSet(folder=out_dir, camera=camera, board=board, names=names, rig=rig,
                   poses=[(list(map(float, r)), list(map(float, t))) for r, t in poses])


def _camera_folders(folder: Path, rig: Rig | None) -> list[Path]:
    return [folder] if rig is None else [folder / "left", folder / "right"]


def _in_camera(rvec, tvec, rotation, translation):
    """A pose in the first camera's frame, moved into a camera at (rotation, translation)."""
    board_rotation, _ = cv2.Rodrigues(rvec)
    rvec_here, _ = cv2.Rodrigues(rotation @ board_rotation)
    return rvec_here.ravel(), rotation @ np.ravel(tvec) + translation


def _rotation_xyz(angles) -> np.ndarray:
    rx, _ = cv2.Rodrigues(np.array([angles[0], 0, 0], float))
    ry, _ = cv2.Rodrigues(np.array([0, angles[1], 0], float))
    rz, _ = cv2.Rodrigues(np.array([0, 0, angles[2]], float))
    return rx @ ry @ rz


def _fitted_pose(board: Board, rotation: np.ndarray, distance: float, offset, cameras,
                 view: np.ndarray):
    """The board's centre on the rig's middle axis (from the cameras' mean centre along the
    `view`'s z), pushed back from the nearest depth at which its outline fits every image
    (with a 12-pixel border) by the factor `distance`, then shifted across the view by
    `offset` (a share of the visible width) where it fits. Where it fits at no shift that
    far (converging cameras look past each other beyond their crossing), it comes nearer."""
    middle = np.mean([-r.T @ t for _, r, t in cameras], axis=0)   # the cameras' mean centre
    centre_in_board = board.centre()
    rvec, _ = cv2.Rodrigues(rotation)

    def pose(depth, shift):
        along = view @ np.array([shift[0], shift[1], 1.0]) * depth
        return rvec.ravel(), middle + along - rotation @ centre_in_board

    nearest = board.square_m * 2
    while not _fits(board, *pose(nearest, (0, 0)), cameras):
        nearest *= 1.05
        if nearest > 1000 * board.square_m:
            raise ValueError("the board fits no camera's image at any distance")
    depth = nearest * distance
    while depth > nearest and not _fits(board, *pose(depth, (0, 0)), cameras):
        depth = max(depth / 1.05, nearest)
    for scale in (1.0, 0.5):
        shifted = pose(depth, np.asarray(offset) * scale)
        if _fits(board, *shifted, cameras):
            return shifted
    return pose(depth, (0, 0))


def _fits(board: Board, rvec, tvec, cameras, border: float = 12.0) -> bool:
    for camera, rotation, translation in cameras:
        cam_rvec, cam_tvec = _in_camera(rvec, tvec, rotation, translation)
        board_rotation, _ = cv2.Rodrigues(cam_rvec)
        corners = board.outline() @ board_rotation.T + cam_tvec
        if np.any(corners[:, 2] <= 0):
            return False
        outline = camera.project(corners)
        width, height = camera.size
        if (outline.min() < border or outline[:, 0].max() > width - border
                or outline[:, 1].max() > height - border):
            return False
    return True


def _truth(camera: CameraTruth, board: Board, rig: Rig | None, poses, names) -> dict:
    truth = {**camera.truth(), "board": board.truth(),
             "views": {name: {"rvec": np.ravel(r).tolist(), "tvec": np.ravel(t).tolist()}
                       for name, (r, t) in zip(names, poses)}}
    if rig is not None:
        rotation, translation = rig.extrinsics()
        truth["rig"] = {"R": rotation.tolist(), "T": translation.tolist(),
                        "baseline_m": rig.baseline_m}
    return truth
