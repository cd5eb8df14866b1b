"""Cleaning the dense cloud and the mesh: statistical outliers and small components (Open3D).

The cloud: a point whose mean distance to its `neighbours` nearest points is more than
`std_ratio` standard deviations above the cloud's mean of that distance is an outlier
(Open3D's statistical outlier removal); then the points are split into components, points
linked by gaps shorter than `LINK_SPACINGS` point spacings (Open3D's DBSCAN, every point a
core point), and the components holding less than `min_share` of the points are dropped: a
clump of particles in the water column, a reflection, a fish.

The mesh is built from the cleaned cloud, so its outliers are gone before Poisson sees them;
on the mesh itself statistical removal would only punch holes in an even surface, so it gets
the component test alone: the pieces with less than `min_share` of the faces (Poisson's blobs
around a lone leftover point) are dropped (Open3D's connected triangles).

Only the masks are computed here; the files keep every property they had (plyfile writes
them, see ply.py), so the colours and normals of the points that stay are untouched.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from doe.core.errors import DoeError

from .ply import read_vertices, write_vertex_subset, xyz
from .stages import atomic_file

OUTLIERS = (20, 2.0)   # Open3D's and PCL's usual neighbours and threshold
MIN_SHARE = 0.005      # components under 0.5 % of the points (faces) go
# Gaps narrower than this many point spacings join two parts of the surface (a cloud from
# stereo has holes of a few spacings in low texture); an outlier farther off stands alone.
LINK_SPACINGS = 8.0
# The components are found on the cloud thinned to one point per voxel of this many spacings:
# DBSCAN holds every point's neighbours within the link distance in memory, which at full
# density would be a few hundred per point.
VOXEL_SPACINGS = 2.0


@dataclass(frozen=True)
class Cleaning:
    """What to remove. outliers: (neighbours, std_ratio) or None for no statistical test;
    min_share: the smallest component kept, as a share of the points (faces), 0 keeps all."""

    outliers: tuple[int, float] | None = OUTLIERS
    min_share: float = MIN_SHARE


def parse_outliers(value) -> tuple[int, float] | None:
    """--outliers: "NB,STD" (e.g. "20,2.0"), a pair, or "none"/None for no statistical test."""
    if value is None or (isinstance(value, str) and value.strip().lower() == "none"):
        return None
    parts = value.split(",") if isinstance(value, str) else list(value)
    try:
        neighbours, ratio = int(str(parts[0]).strip()), float(str(parts[1]).strip())
        valid = len(parts) == 2 and neighbours >= 2 and ratio > 0
    except (ValueError, IndexError):
        valid = False
    if not valid:
        raise DoeError(f"--outliers: give NB,STD (neighbours >= 2, a ratio > 0, e.g. 20,2.0) "
                       f"or none, not {value!r}")
    return neighbours, ratio


def parse_share(value) -> float:
    """--min-component: a share in [0, 1) (0 keeps every component)."""
    try:
        share = float(value)
    except (TypeError, ValueError):
        share = -1.0
    if not 0 <= share < 1:
        raise DoeError(f"--min-component: give a share between 0 and 1 (e.g. 0.005; 0 keeps "
                       f"every component), not {value!r}")
    return share


def point_cloud(points: np.ndarray) -> o3d.geometry.PointCloud:
    """Open3D's cloud of the points (n, 3), as float64 in one contiguous block (its copy)."""
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
        np.ascontiguousarray(points, np.float64)))


def outlier_mask(points: np.ndarray, neighbours: int, std_ratio: float) -> np.ndarray:
    """Mask (n,) of the points (n, 3) that statistical outlier removal keeps."""
    keep = np.zeros(len(points), bool)
    if len(points) > neighbours:
        _, kept = point_cloud(points).remove_statistical_outlier(neighbours, std_ratio)
        keep[np.asarray(kept, dtype=np.int64)] = True
    else:  # too few points to have statistics: keep them
        keep[:] = True
    return keep


def component_labels(points: np.ndarray) -> np.ndarray:
    """A component label (n,) for each point (n, 3): points linked by gaps under
    LINK_SPACINGS point spacings share one."""
    cloud = point_cloud(points)
    gaps = np.asarray(cloud.compute_nearest_neighbor_distance()) if len(points) > 1 else []
    gaps = gaps[gaps > 0] if len(gaps) else gaps   # repeated points say nothing of the spacing
    if not len(gaps):
        return np.zeros(len(points), np.int64)
    spacing = float(np.median(gaps))
    thinned = cloud.voxel_down_sample(VOXEL_SPACINGS * spacing)
    centres = np.asarray(thinned.points)
    labels = np.asarray(thinned.cluster_dbscan(eps=LINK_SPACINGS * spacing, min_points=1))
    _, nearest = cKDTree(centres).query(points)   # each point joins its voxel's component
    return labels[nearest]


def small_component_mask(labels: np.ndarray, min_share: float) -> np.ndarray:
    """Mask of the elements whose component (labels, one per element) holds at least
    `min_share` of all elements."""
    if min_share <= 0 or len(labels) == 0:
        return np.ones(len(labels), bool)
    _, inverse, counts = np.unique(labels, return_inverse=True, return_counts=True)
    return counts[inverse] >= min_share * len(labels)


def clean_points(points: np.ndarray, cleaning: Cleaning) -> tuple[np.ndarray, dict]:
    """(mask of the points kept, record): the statistical test, then the component test on
    what is left. Shares are of the input points, in %."""
    total = len(points)
    keep = outlier_mask(points, *cleaning.outliers) if cleaning.outliers else \
        np.ones(total, bool)
    after_outliers = int(keep.sum())
    if cleaning.min_share > 0 and after_outliers:
        survivors = np.flatnonzero(keep)
        keep[survivors[~small_component_mask(component_labels(points[survivors]),
                                             cleaning.min_share)]] = False
    kept = int(keep.sum())
    share = 100.0 / max(total, 1)
    return keep, {"points_in": total, "points": kept,
                  "outliers": list(cleaning.outliers) if cleaning.outliers else None,
                  "min_component": cleaning.min_share,
                  "outliers_removed_pct": share * (total - after_outliers),
                  "components_removed_pct": share * (after_outliers - kept),
                  "removed_pct": share * (total - kept)}


def large_face_mask(vertices: np.ndarray, faces: np.ndarray, min_share: float) -> np.ndarray:
    """Mask (m,) of the faces (m, 3) that belong to a connected piece of the mesh holding at
    least `min_share` of the faces."""
    if min_share <= 0 or len(faces) == 0:
        return np.ones(len(faces), bool)
    mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, float)),
                                     o3d.utility.Vector3iVector(np.asarray(faces, np.int32)))
    clusters, _, _ = mesh.cluster_connected_triangles()
    return small_component_mask(np.asarray(clusters), min_share)


def clean_dense(folder: Path, cleaning: Cleaning) -> dict:
    """folder/dense.ply: the fused cloud the dense stage left in folder/dense/fused.ply,
    cleaned; the record of what was removed. Always from the fused cloud, so a changed
    option cleans the original again, not a cloud cleaned before."""
    fused = Path(folder) / "dense" / "fused.ply"
    if not fused.exists():
        raise DoeError(f"no fused cloud in {fused.parent}; run the dense stage again")
    keep, record = clean_points(xyz(read_vertices(fused)), cleaning)
    if not keep.any():
        raise DoeError("cleaning removed every point of the dense cloud; try --outliers none "
                       "or a lower --min-component")
    with atomic_file(Path(folder) / "dense.ply") as temp:
        write_vertex_subset(fused, temp, keep)
    return record
