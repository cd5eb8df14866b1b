"""The report's section on the final model, when `doe reconstruct` has produced one."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from doe.core.labels import join_pairs
from doe.core.paths import reconstruction_dir
from reconstruct import summarize_reconstruction

from .document import Figure, Paragraph, Section
from .final_against import against_table
from .final_pictures import picture_figures
from .formatting import table

LABELS = {
    "configuration": "configuration", "sets": "image sets", "images": "images",
    "registered_images": "registered images", "coverage_pct": "registered (%)",
    "sparse_points": "sparse points", "mean_reprojection_error_px": "reprojection error (px)",
    "dense_method": "dense method", "dense_points": "dense points",
    "depth_coverage_pct": "images with a depth map (%)",
    "cleaning_removed_pct": "dense points removed by cleaning (%)", "mesh_faces": "mesh faces",
    "mesh_pieces_removed_pct": "mesh faces in small pieces removed (%)",
    "decimated_faces": "decimated mesh faces",
    "decimation_rms_pct": "decimation RMS deviation (% of extent)",
    "decimation_hausdorff_pct": "decimation Hausdorff deviation (% of extent)",
    "scale_factor": "scale factor (metric)",
    "markers_located": "markers located", "scale_bars": "marker sides used as scale bars",
    "scale_sd_pct": "SD of the scale bars' factors (%)",
    "control_rms": "control points: RMS residual (their units)",
    "surface_median_mm": "dense cloud to the true surface: median (mm)",
    "surface_p90_mm": "dense cloud to the true surface: 90th percentile (mm)",
    "surface_within_pct": "dense points within 1 % of the scene extent of it (%)",
    "mesh_surface_median_mm": "mesh vertices to the true surface: median (mm)",
}


def latest_reconstruction(output: Path | None) -> Path | None:
    """The most recently finished reconstruction under OUTPUT/reconstruction, if any."""
    if output is None:
        return None
    done = [p for p in reconstruction_dir(output).glob("*") if (p / "stages" / "sparse.json").exists()]
    return max(done, key=lambda p: (p / "stages" / "sparse.json").stat().st_mtime, default=None)


def _value(value) -> str:
    if isinstance(value, dict):
        return join_pairs(value, ", ")
    if isinstance(value, list):
        return ", ".join(map(str, value))
    return value


def final_model_section(output: Path | None) -> Section | None:
    folder = latest_reconstruction(output)
    if folder is None:
        return None
    summary = summarize_reconstruction(folder)
    rows = pd.DataFrame([(LABELS[k], _value(summary[k])) for k in LABELS
                         if summary.get(k) is not None], columns=["", "value"])
    section = Section("Final model", anchor="final-model")
    section.add(Paragraph(f"The reconstruction in {folder}, made by `doe reconstruct` with the "
                          f"configuration below.", "lead"),
                table(rows, "The final sparse and dense model."))
    against = against_table(folder, summary)
    if against is not None:
        section.add(against)
    if summary.get("blocks"):
        blocks = pd.DataFrame(summary["blocks"])
        unplaced = summary.get("unplaced_images") or []
        section.add(table(blocks, f"SfM split the images into {len(blocks)} blocks that no "
                                  f"match connects (block_1 is the model above; the others are "
                                  f"in blocks/ of the output); {len(unplaced)} images are in "
                                  f"none. Blocks that no match connects share no image, so they "
                                  f"cannot be merged afterwards: images that see both would "
                                  f"join them."))
    if summary.get("control_points"):
        section.add(table(pd.DataFrame(summary["control_points"]),
                          "Control points (doe reconstruct --gcp): each marker's given "
                          "coordinates and the residual of the similarity that maps the "
                          "model's marker centres onto them (gcp/ holds the model in that "
                          "frame)."))
    if summary.get("view_png"):
        section.add(Figure(Path(summary["view_png"]).read_bytes(),
                           "The final point cloud seen along its thinnest direction, in the "
                           "colours of the original images.", "rendered view of the final model"))
    section.add(*picture_figures(summary.get("pictures")))
    return section
