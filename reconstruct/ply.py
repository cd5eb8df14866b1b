"""PLY files of the reconstruction (COLMAP's fused cloud, Poisson's mesh), through plyfile:
the vertices as a structured array, element counts, and a copy with positions scaled."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from plyfile import PlyData


def read_vertices(path: Path) -> np.ndarray:
    """The vertex records (structured array with x, y, z and whatever else the file has)."""
    return PlyData.read(str(path))["vertex"].data


def element_count(path: Path, element: str) -> int:
    """How many records of `element` ("vertex", "face") the file holds; 0 when it has none."""
    ply = PlyData.read(str(path))
    return ply[element].count if element in [e.name for e in ply.elements] else 0


NORMALS = ("nx", "ny", "nz")


def write_similar(source: Path, target: Path, scale: float, rotation, shift) -> None:
    """A copy of `source` with its vertices moved by x' = scale·R·x + shift and its normals
    (if any) turned by R; every other property, element and the file format unchanged."""
    ply = PlyData.read(str(source))
    vertices = ply["vertex"].data
    moved = vertices.copy()
    rotation = np.asarray(rotation, float)
    for axis, values in zip("xyz", (scale * xyz(vertices) @ rotation.T + shift).T):
        moved[axis] = values
    if all(n in vertices.dtype.names for n in NORMALS):
        turned = np.stack([vertices[n] for n in NORMALS], 1).astype(np.float64) @ rotation.T
        for name, values in zip(NORMALS, turned.T):
            moved[name] = values
    ply["vertex"].data = moved
    ply.write(str(target))


def write_vertex_subset(source: Path, target: Path, keep: np.ndarray) -> None:
    """A copy of a point cloud `source` with only the vertices where `keep` (n,) is True,
    every property and the file format unchanged."""
    ply = PlyData.read(str(source))
    ply["vertex"].data = ply["vertex"].data[np.asarray(keep, bool)]
    ply.write(str(target))


def xyz(records) -> np.ndarray:
    """The positions (n, 3) of vertex records, as float64."""
    return np.stack([records[a] for a in "xyz"], axis=1).astype(np.float64)
