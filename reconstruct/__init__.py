"""The final reconstruction with the chosen configuration, one module per step:

config (which levels, which sets) → prepare (the collection, enhanced and original) → sparse
(SfM via runners.steps.sfm, COLMAP + PLY) → markers (markers.py: marker_detect.py and
marker_edges.py find them, marker_points.py triangulates their corners, control.py gives the
scale bars and the control transform) → dense (fusion.py: a workspace; dense_cpu.py with
stereo.py and neighbours.py, or dense_patchmatch.py; a set's masks through dense_masks.py;
pycolmap's fusion) → clean (clean.py: outliers and small pieces, Open3D) → mesh (Poisson,
trimmed, small pieces dropped) → decimate (decimate.py, Open3D) → scale (scale.py or the
markers, metric.py) → gcp (metric.py) → texture (atlas.py, texture.py, textured.py) →
pictures (render.py, viewpoints.py, pictures.py: the mesh drawn from three views). pipeline.py runs them resumably; colmap_dense.py is the only one that calls
pycolmap's dense functions; summary.py is what the report shows.

Public API: reconstruct(study, Options(...)) -> dict, summarize_reconstruction(out_dir) -> dict;
against.py's comparison_rows and read_record: a baseline's model beside the chosen one
(Options(against=...)).

A study of stereo sets has no SfM to redo: stereo_final.py meshes the cloud each chosen stereo
run kept, per object and water.

A second pipeline above the runners (whose steps it reuses) and below the analysis (whose
report summarises it); the chosen configuration comes typed through doe.core.best.
"""

from .against import comparison_rows, format_gain, read_record
from .pipeline import Options, reconstruct
from .summary import summarize_reconstruction

__all__ = ["Options", "comparison_rows", "format_gain", "read_record", "reconstruct",
           "summarize_reconstruction"]
