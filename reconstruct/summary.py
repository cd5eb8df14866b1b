"""What the report says about the final model: counts, coverage, a rendered view of the
cloud and the pictures of the mesh that `doe reconstruct` drew (reconstruct.pictures).

`summarize_reconstruction(out_dir)` reads only the output folder, so the report can call it
on any finished (or partly finished) reconstruction.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .pictures import recorded_pictures
from .ply import read_vertices
from .surface_accuracy import true_surface_accuracy

VIEW_POINTS = 60000   # points drawn in the rendered view; more only blurs the scatter


def _record(out_dir: Path, stage: str) -> dict:
    try:
        return json.loads((out_dir / "stages" / f"{stage}.json").read_text())
    except (OSError, ValueError):
        return {}


def render_view(ply_path: Path, png_path: Path, seed: int = 0) -> Path:
    """The cloud seen along its thinnest direction (top-down for a survey of a floor),
    coloured with its own RGB; matplotlib with the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vertices = read_vertices(ply_path)
    xyz = np.stack([vertices[a] for a in "xyz"], 1).astype(np.float64)
    rgb = (np.stack([vertices[c] for c in ("red", "green", "blue")], 1) / 255.0
           if "red" in vertices.dtype.names else None)
    if len(xyz) > VIEW_POINTS:
        keep = np.random.default_rng(seed).choice(len(xyz), VIEW_POINTS, replace=False)
        xyz, rgb = xyz[keep], (rgb[keep] if rgb is not None else None)
    centred = xyz - np.median(xyz, 0)
    axes = np.linalg.svd(centred[:5000], full_matrices=False)[2]   # principal directions
    plane = centred @ axes[:2].T
    figure, ax = plt.subplots(figsize=(6, 6), dpi=110)
    ax.scatter(plane[:, 0], plane[:, 1], c=rgb if rgb is not None else "k", s=0.4,
               linewidths=0)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(f"{len(vertices):,} points")
    figure.savefig(png_path, bbox_inches="tight")
    plt.close(figure)
    return png_path


def summarize_reconstruction(out_dir, view: bool = True) -> dict:
    """Counts, coverage and the path of a rendered PNG view of the dense cloud (or of the
    sparse one when there is no dense cloud). Keys that a missing stage would give are None.

    coverage_pct: registered images / images of the collection; depth_coverage_pct: images
    with a depth map / registered images; dense_points: after cleaning, whose removed share
    is cleaning_removed_pct; decimation_*_pct: the decimated mesh's deviation from mesh.ply,
    in % of its extent; surface_*: distances to a synthetic set's true surface after the
    cameras' similarity (what `doe compare --align cameras` and benchmarks/reconstruct.py
    measure); pictures: the PNGs of the mesh the pictures stage drew, {"views": [(name,
    path)], "blocks": [(block, path)]}, each inside out_dir/pictures.
    """
    out_dir = Path(out_dir)
    sparse, dense = _record(out_dir, "sparse"), _record(out_dir, "dense")
    mesh, scale = _record(out_dir, "mesh"), _record(out_dir, "scale")
    clean, decimate = _record(out_dir, "clean"), _record(out_dir, "decimate")
    decimated = decimate if decimate.get("decimated") else {}  # no target: nothing decimated
    images, registered = sparse.get("images"), sparse.get("registered")
    cloud = out_dir / ("dense.ply" if dense else "sparse.ply")
    # view=False: a caller that reads only the numbers (the --against table) draws no picture
    view = render_view(cloud, out_dir / "view.png") if view and cloud.exists() else None
    config = json.loads((out_dir / "config.json").read_text()) if (
        out_dir / "config.json").exists() else {}
    return {
        "out_dir": str(out_dir), "configuration": config.get("levels"), "sets": config.get(
            "sets"), "images": images, "registered_images": registered,
        "coverage_pct": 100.0 * registered / images if images else None,
        "sparse_points": sparse.get("points"),
        "mean_reprojection_error_px": sparse.get("mean_reprojection_error_px"),
        "dense_method": dense.get("method"),
        "dense_points": clean.get("points", dense.get("points")),
        "cleaning_removed_pct": clean.get("removed_pct"),
        "depth_coverage_pct": (100.0 * dense["depth_maps"] / registered
                               if dense and registered else None),
        "mesh_faces": mesh.get("faces"),
        "mesh_pieces_removed_pct": mesh.get("components_removed_pct"),
        "decimated_faces": decimated.get("faces"),
        "decimation_rms_pct": decimated.get("rms_pct"),
        "decimation_hausdorff_pct": decimated.get("hausdorff_pct"),
        "scale_factor": scale.get("factor"),
        **marker_rows(_record(out_dir, "markers")),
        **_true_surface(out_dir),
        "view_png": str(view) if view else None,
        "pictures": recorded_pictures(out_dir, _record(out_dir, "pictures")),
        "blocks": block_rows(sparse, _record(out_dir, "blocks")),
        "unplaced_images": sparse.get("unplaced_images", []),
    }


def marker_rows(markers: dict) -> dict:
    """What the markers stage found: the markers located, the scale bars' count and SD (%),
    the control transform's RMS residual and one row per control point (empty without)."""
    scale, control = markers.get("scale", {}), markers.get("control", {})
    return {"markers_located": markers.get("located"), "scale_bars": (
        len(scale["bars"]) if scale else None), "scale_sd_pct": scale.get("sd_pct"),
        "control_rms": control.get("rms"),
        "control_points": [{"marker": p["marker"], **dict(zip("xyz", p["given"])),
                            **{f"d{a}": d for a, d in zip("xyz", p["residual"])},
                            "residual": p["error"]} for p in control.get("points", [])]}


def _true_surface(out_dir: Path) -> dict:
    """Median and 90th percentile of the dense cloud's distances to a synthetic set's true
    surface (mm), its share within 1 % of the scene extent, the mesh's median; None each
    where the set has no true surface (reconstruct.surface_accuracy)."""
    found = true_surface_accuracy(out_dir)

    def get(model, key, factor=1000.0):
        return factor * found[model][key] if model in found else None

    return {"surface_median_mm": get("dense", "median_abs"),
            "surface_p90_mm": get("dense", "p90_abs"),
            "surface_within_pct": get("dense", "within_pct", 1.0),
            "mesh_surface_median_mm": get("mesh", "median_abs")}


def block_rows(sparse: dict, dense_blocks: dict) -> list[dict]:
    """One row per block SfM made (name, images, points, dense points, mesh faces or why it
    has no dense model); empty when the images formed one block."""
    blocks = sparse.get("blocks", [])
    if len(blocks) < 2:
        return []
    extra = {b["name"]: b for b in dense_blocks.get("blocks", [])}
    return [{"block": b["name"], "images": b["images"], "sparse points": b["points"],
             **{k: v for k, v in extra.get(b["name"], {}).items() if k != "name"}}
            for b in blocks]
