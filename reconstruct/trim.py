"""Trimming a Poisson surface to where the cloud is: the default of `doe reconstruct --mesh`.

Screened Poisson closes the surface everywhere, also across holes and far beyond the points;
COLMAP's own trim drops faces by the octree's point density, a number whose scale depends on
the cloud's size and density — its default (10) removed every face of a small model. Here a
face is kept when its three vertices lie within `SPACINGS` times the cloud's point spacing (the
median distance from a point to its nearest neighbour) of some point, which means the same on
any cloud: the surface the points support, and a margin of a few spacings around it.
Written by hand (a k-d tree query, scipy's): neither pycolmap nor plyfile trims by distance.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

# the margin: holes narrower than about twice this stay closed, and the rim of the surface
# keeps a band this wide beyond the outermost points
SPACINGS = 4.0


def point_spacing(points: np.ndarray) -> float:
    """The median distance from a point of `points` (n, 3) to its nearest other point."""
    distances, _ = cKDTree(points).query(points, k=2)
    return float(np.median(distances[:, 1]))


def faces_near_points(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray,
                      spacings: float = SPACINGS) -> np.ndarray:
    """Mask (m,) of the faces (m, 3 vertex indices) whose vertices (v, 3) all lie within
    `spacings` point spacings of a point (n, 3)."""
    reach = spacings * point_spacing(points)
    distances, _ = cKDTree(points).query(vertices, k=1, distance_upper_bound=reach)
    near = np.isfinite(distances)
    return near[faces].all(axis=1)
