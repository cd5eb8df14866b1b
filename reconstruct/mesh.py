"""Surface mesh of the dense cloud (screened Poisson, through pycolmap)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from plyfile import PlyData, PlyElement

from doe.core.errors import DoeError
from doe.core.schema import POISSON_DEPTH

from . import colmap_dense
from .ply import element_count, read_vertices
from .stages import atomic_file
from .trim import faces_near_points


def run_mesh(dense_ply: Path, out_dir: Path, *, trim="auto",
             depth: int = POISSON_DEPTH) -> dict:
    """out_dir/mesh.ply from out_dir/dense.ply. `trim`: "auto" keeps the faces within a few
    point spacings of the cloud (reconstruct.trim); a number is COLMAP's density trim. A
    trim that leaves no face is an error that says which way to move it."""
    if not Path(dense_ply).exists():
        raise DoeError("--mesh needs the dense cloud; run without --dense none")
    with atomic_file(out_dir / "mesh.ply") as temp:
        colmap_dense.poisson(dense_ply, temp, trim=0.0 if trim == "auto" else trim, depth=depth)
        surface = element_count(temp, "face")
        if trim == "auto":
            _trim_to_cloud(temp, dense_ply)
        faces = element_count(temp, "face")
        if faces == 0:
            raise DoeError(f"the Poisson mesh is empty after trimming at {trim}; "
                           "try a lower --trim (0 keeps every face)")
        vertices = element_count(temp, "vertex")
    return {"faces": faces, "vertices": vertices, "trim": trim, "depth": depth,
            "kept_pct": 100.0 * faces / max(surface, 1)}


def _trim_to_cloud(mesh_ply: Path, dense_ply: Path) -> None:
    """Rewrite `mesh_ply` with only the faces near the dense cloud (and their vertices)."""
    mesh = PlyData.read(str(mesh_ply))
    vertices, faces = mesh["vertex"].data, mesh["face"].data
    corners = np.vstack(faces["vertex_indices"]).astype(np.int64)
    cloud = read_vertices(dense_ply)
    kept = faces_near_points(_xyz(vertices), corners, _xyz(cloud))
    used = np.unique(corners[kept])
    renumber = np.full(len(vertices), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    new_faces = np.empty(int(kept.sum()), dtype=faces.dtype)
    new_faces["vertex_indices"] = list(renumber[corners[kept]].astype(np.int32))
    PlyData([PlyElement.describe(vertices[used], "vertex"),
             PlyElement.describe(new_faces, "face")], text=mesh.text).write(str(mesh_ply))


def _xyz(records) -> np.ndarray:
    return np.stack([records[a] for a in "xyz"], axis=1).astype(np.float64)
