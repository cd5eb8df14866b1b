"""The final model of a stereo study: each object's cleaned cloud under the chosen technique,
and its mesh.

A stereo run already wrote its kept cloud (runners.steps.stereo_run: the object's mask, then
statistical outlier removal and the local-surface noise filter), so nothing is matched again:
for each set and each water (CLAY level, all of them unless --config names one) the run of the
chosen configuration gives OUTPUT/reconstruction/stereo/<set>/<clay>/cloud.ply, and its
screened Poisson surface (Open3D: the normals estimated from the neighbours and turned towards
the left camera, which sits at the rig's origin) trimmed to where the points are
(reconstruct.trim) and cleared of small pieces (reconstruct.clean) is mesh.ply beside it.
The configuration is the study's choice (best.json), per set where the report chose one per set
(`selection: {per: SET}`), or --config.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import open3d as o3d


from doe.core.atomic import atomic_file
from doe.core.best import read_configuration
from doe.core.errors import DoeError
from doe.core.grid import expand
from doe.core.levels import BLOCK_ROLES
from doe.core.paths import best_json, inside, run_dir
from runners.store import stored_statuses

from .clean import MIN_SHARE, large_face_mask
from .config import check_levels, parse_config, select_sets
from .stages import write_text_atomic
from .trim import faces_near_points

STEREO_FOLDER = "reconstruction/stereo"
POISSON_DEPTH = 8       # a 320-640 px rig's cloud holds a few 10⁴ points: depth 8 resolves them
NORMAL_NEIGHBOURS = 20
MIN_POINTS = 100        # fewer give no surface worth the name (a cloud lost in the water)


def is_stereo_study(study) -> bool:
    return any(image_set.is_stereo for image_set in study.sets.values())


def stereo_final(study, config: str | None = None, sets=None, depth: int = POISSON_DEPTH,
                 min_component: float = MIN_SHARE) -> dict:
    """Build every object's final cloud and mesh; returns the summary (also summary.json)."""
    named = parse_config(config) if config else None
    chosen = _chosen(study, named)
    runs, statuses = expand(study), stored_statuses(study.output)
    set_factor = next((f.name for f in study.factors.values() if f.role == "SET"), None)
    clay = next((f for f in study.factors.values() if f.role == "CLAY"), None)
    waters = [named[clay.name]] if clay and named and clay.name in named else \
        (clay.level_names if clay else [None])
    summary = []
    for set_name in select_sets(study, sets):
        levels = chosen.get(set_name, chosen.get(None))
        for water in waters:
            wanted = {**levels, **({set_factor: set_name} if set_factor else {}),
                      **({clay.name: water} if clay else {})}
            run = _run_of(study, runs, wanted, statuses)
            folder = inside(study.output, f"{STEREO_FOLDER}/{set_name}" +
                            (f"/{water}" if water is not None else ""))
            status = statuses[run.run_id]
            built = final_model(run_dir(study.output, run.run_id) / "cloud.ply", folder, depth,
                                min_component) if status == "ok" else \
                _empty(folder, f"the run {status}; see its sfm.log")
            summary.append({"set": set_name, "clay": water, "levels": levels,
                            "run_id": run.run_id, "folder": str(folder), **built})
    out = inside(study.output, STEREO_FOLDER)
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1) + "\n")
    return {"out_dir": str(out), "models": summary}


def _chosen(study, named: dict | None) -> dict:
    """{set name or None (every set): factor → level} of the configuration to build."""
    factors = {name: f for name, f in study.factors.items() if f.role not in BLOCK_ROLES}
    if named is not None:
        # checked as the SfM model's --config is (reconstruct.config); the water may be left
        # out, since every water is built unless it is named
        waters = {name: f.level_names[0] for name, f in study.factors.items()
                  if f.role == "CLAY" and name not in named}
        levels = check_levels(study, {**named, **waters})
        return {None: {name: level for name, level in levels.items() if name in factors}}
    path = best_json(study.output)
    configuration = read_configuration(path, study.file)   # names the file when it cannot
    # a factor the selection's analysis left out (held at one level there) at its first level
    first = {name: factor.level_names[0] for name, factor in factors.items()}
    chosen = {None: {**first, **{k: v for k, v in configuration.items() if k in factors}}}
    per = json.loads(path.read_text()).get("per") or {}
    for level, choice in per.get("levels", {}).items():
        if choice.get("configuration"):
            chosen[level] = {**first, **{k: str(v) for k, v in choice["configuration"].items()
                                         if k in factors}}
    return chosen


def _run_of(study, runs, wanted: dict, statuses: dict):
    text = ", ".join(f"{k}={v}" for k, v in wanted.items())
    run = next((r for r in runs if all(r.levels.get(k) == v for k, v in wanted.items())), None)
    if run is None:
        raise DoeError(f"no run of the study has {text} (a constraint excludes it)")
    if statuses.get(run.run_id) is None:
        raise DoeError(f"the run {run.run_id} ({text}) has no result yet: run `doe run "
                       f"{study.file}` first")
    return run


def final_model(cloud_ply: Path, folder: Path, depth: int = POISSON_DEPTH,
                min_component: float = MIN_SHARE) -> dict:
    """folder/cloud.ply (the run's kept cloud) and folder/mesh.ply; their counts. A run that
    kept no point (the object lost in the water) wrote no cloud: an empty model."""
    if not Path(cloud_ply).exists():
        return _empty(folder, "the run kept no points")
    cloud = o3d.io.read_point_cloud(str(cloud_ply))
    points = np.asarray(cloud.points)
    _write(folder / "cloud.ply", lambda path: o3d.io.write_point_cloud(path, cloud))
    if len(points) < MIN_POINTS:
        (folder / "mesh.ply").unlink(missing_ok=True)
        return {"points": len(points), "faces": 0,
                "mesh_error": f"{len(points)} points are too few for a surface"}
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(NORMAL_NEIGHBOURS))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(cloud, depth=depth)
    surface = len(mesh.triangles)
    _drop(mesh, ~faces_near_points(np.asarray(mesh.vertices), np.asarray(mesh.triangles),
                                   points))
    near = len(mesh.triangles)
    if near:
        _drop(mesh, ~large_face_mask(np.asarray(mesh.vertices), np.asarray(mesh.triangles),
                                     min_component))
    _write(folder / "mesh.ply", lambda path: o3d.io.write_triangle_mesh(path, mesh))
    return {"points": len(points), "faces": len(mesh.triangles),
            "surface_kept_pct": 100.0 * near / max(surface, 1)}


def _empty(folder: Path, why: str) -> dict:
    """No model: and none left from an earlier build of another configuration either."""
    for name in ("cloud.ply", "mesh.ply"):
        (folder / name).unlink(missing_ok=True)
    return {"points": 0, "faces": 0, "mesh_error": why}


def _drop(mesh, faces: np.ndarray) -> None:
    mesh.remove_triangles_by_mask(faces)
    mesh.remove_unreferenced_vertices()


def _write(path: Path, write) -> None:
    """Through a temporary file renamed at the end (doe.core.atomic): a killed build leaves
    the old file or none, never half of one."""
    with atomic_file(path) as temp:
        if not write(str(temp)):
            raise DoeError(f"cannot write {path}")
