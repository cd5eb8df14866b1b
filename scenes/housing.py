"""A camera in an underwater housing: the port it looks through, traced ray by ray.

Each ray leaves the lens's centre of projection in air, crosses the port's glass and goes on
in the medium outside (air or water), bent at every surface by Snell's law. Written by hand:
OpenCV models a lens, not the refraction of a housing.

- FlatPort: a plane sheet of glass square to the optical axis, `distance_m` in front of the
  centre of projection. Its faces are parallel, so the direction a ray keeps outside depends
  on the two media only (sin θ_air = n sin θ_outside; the glass shifts the ray sideways): in
  water a flat port narrows the field, paraxially by the water's index n (the focal length
  looks n times longer), more towards the edges (pincushion distortion), and the rays no
  longer meet in one point, so no pinhole model fits it exactly.
- DomePort: a spherical shell whose centre of curvature is the centre of projection. Every ray
  meets both surfaces along their normal and is not bent: the camera keeps its intrinsics in
  air, in water too.

HousedCamera is a lens (scenes.checkerboard.CameraTruth) behind a port in a medium, with the
lens's own interface (sample_rays, project, truth), so the checkerboard renderer draws through
the housing as it draws through a bare lens.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np

from .checkerboard import CameraTruth

N_AIR = 1.0
N_ACRYLIC = 1.49     # PMMA at 589 nm, the usual port material
BISECTION_STEPS = 60  # halving a quarter turn 60 times: far below 1e-12 rad


def refract(directions: np.ndarray, normals: np.ndarray, n_from: float,
            n_to: float) -> np.ndarray:
    """Unit ray directions (…, 3) refracted at surfaces with unit normals (…, 3) that face the
    incoming rays, from index n_from into n_to; NaN where the ray is reflected totally.

    The vector form of Snell's law: with η = n_from / n_to and cos i = -N·d, the refracted ray
    is η d + (η cos i - cos t) N, cos t = sqrt(1 - η² (1 - cos² i))."""
    eta = n_from / n_to
    cos_in = -np.sum(directions * normals, axis=-1, keepdims=True)
    sin2_out = eta ** 2 * (1.0 - cos_in ** 2)
    cos_out = np.sqrt(np.maximum(1.0 - sin2_out, 0.0))
    refracted = eta * directions + (eta * cos_in - cos_out) * normals
    return np.where(sin2_out <= 1.0, refracted, np.nan)


@dataclass(frozen=True)
class FlatPort:
    distance_m: float = 0.03    # from the centre of projection to the glass's inner face
    glass_m: float = 0.01
    n_glass: float = N_ACRYLIC
    name: str = "flat"

    def trace(self, directions: np.ndarray, n_outside: float):
        """Rays from the centre of projection (unit directions (…, 3), camera frame) → the
        points where they leave the glass and their unit directions outside."""
        normal = np.array([0.0, 0.0, -1.0], directions.dtype)   # facing the camera
        inner = directions * (self.distance_m / directions[..., 2:])
        in_glass = refract(directions, normal, N_AIR, self.n_glass)
        outer = inner + in_glass * (self.glass_m / in_glass[..., 2:])
        return outer, refract(in_glass, normal, self.n_glass, n_outside)

    def paraxial_scale(self, n_outside: float) -> float:
        """How much longer the focal length looks near the axis: tan θ_air ≈ n tan θ_outside."""
        return n_outside / N_AIR

    def project(self, points: np.ndarray, n_outside: float) -> np.ndarray:
        """Normalised image coordinates (x/z, y/z in air, (…, 2)) of the rays that reach
        camera-frame points (…, 3) in front of the port.

        A ray stays in the plane through the axis and its point, so only its angle θ in air is
        unknown, and the distance from the axis at which it reaches the point's depth grows
        with θ: a bisection over θ in [0, 90°)."""
        points = np.asarray(points, float)
        radial = np.hypot(points[..., 0], points[..., 1])
        beyond = points[..., 2] - self.distance_m - self.glass_m   # depth past the glass
        low, high = np.zeros_like(radial), np.full_like(radial, np.pi / 2)
        for _ in range(BISECTION_STEPS):
            theta = (low + high) / 2
            short = self._radial_reach(theta, beyond, n_outside) < radial
            low, high = np.where(short, theta, low), np.where(short, high, theta)
        slope = np.tan((low + high) / 2)
        scale = np.where(radial > 0, slope / np.where(radial > 0, radial, 1.0), 0.0)
        return points[..., :2] * scale[..., None]

    def _radial_reach(self, theta, beyond, n_outside):
        sin_air = np.sin(theta)
        return (self.distance_m * np.tan(theta) + self.glass_m * _tan_of_sin(sin_air / self.n_glass)
                + beyond * _tan_of_sin(sin_air / n_outside))


@dataclass(frozen=True)
class DomePort:
    radius_m: float = 0.05      # the inner surface's radius, centred on the centre of projection
    glass_m: float = 0.008
    n_glass: float = N_ACRYLIC
    name: str = "dome"

    def trace(self, directions: np.ndarray, n_outside: float):
        """As FlatPort.trace, through both spherical surfaces (traced, though a ray from the
        centre meets them along their normals, so it comes out unbent)."""
        inner = directions * self.radius_m
        in_glass = refract(directions, -inner / self.radius_m, N_AIR, self.n_glass)
        outer = _leave_sphere(inner, in_glass, self.radius_m + self.glass_m)
        normal = -outer / np.linalg.norm(outer, axis=-1, keepdims=True)
        return outer, refract(in_glass, normal, self.n_glass, n_outside)

    def paraxial_scale(self, n_outside: float) -> float:
        return 1.0

    def project(self, points: np.ndarray, n_outside: float) -> np.ndarray:
        """Normalised image coordinates of camera-frame points (…, 3): the pinhole's, since
        the rays through the centre of curvature are not bent."""
        points = np.asarray(points, float)
        return points[..., :2] / points[..., 2:]


PORTS = {"flat": FlatPort(), "dome": DomePort()}


@dataclass(frozen=True)
class HousedCamera:
    """A lens behind a port, in a medium of index `n_outside` (N_AIR, or the water's)."""

    lens: CameraTruth
    port: FlatPort | DomePort
    n_outside: float = N_AIR

    @property
    def size(self) -> tuple[int, int]:
        return self.lens.size

    def sample_rays(self, samples: int) -> tuple[np.ndarray, np.ndarray]:
        """As CameraTruth.sample_rays: where every sample's ray leaves the port, and its
        direction outside (camera frame); read-only."""
        return _traced_rays(self, samples)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) of camera-frame points (N, 3)."""
        normalised = self.port.project(np.asarray(points, float).reshape(-1, 3), self.n_outside)
        rays = np.column_stack([normalised, np.ones(len(normalised))])
        pixels, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), self.lens.matrix,
                                      self.lens.distortion)
        return pixels.reshape(-1, 2)

    def truth(self) -> dict:
        """The lens's truth (camera_matrix: its intrinsics in air) and the housing's, with
        the camera matrix the port gives near the axis in its medium."""
        port = {key: value for key, value in vars(self.port).items() if key != "name"}
        paraxial = self.lens.matrix.copy()
        paraxial[:2, :2] *= self.port.paraxial_scale(self.n_outside)
        return {**self.lens.truth(), "paraxial_camera_matrix": paraxial.tolist(),
                "housing": {"port": self.port.name, **port, "n_outside": self.n_outside}}


@functools.lru_cache(maxsize=2)
def _traced_rays(camera: HousedCamera, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """The rays of one camera are the same in every view: traced once (about 1 s at
    640×480 with 3 × 3 samples), kept for the camera's next view."""
    _, directions = camera.lens.sample_rays(samples)
    directions = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    rays = camera.port.trace(directions, camera.n_outside)
    for array in rays:
        array.flags.writeable = False
    return rays


def _tan_of_sin(sine):
    return sine / np.sqrt(np.maximum(1.0 - sine ** 2, 1e-300))


def _leave_sphere(points: np.ndarray, directions: np.ndarray, radius: float) -> np.ndarray:
    """Where rays from points inside a sphere of `radius` about the origin leave it."""
    along = np.sum(points * directions, axis=-1, keepdims=True)
    inside = np.sum(points * points, axis=-1, keepdims=True) - radius ** 2
    return points + directions * (-along + np.sqrt(along ** 2 - inside))
