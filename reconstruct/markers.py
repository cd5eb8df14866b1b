"""The markers stage: find the markers in the model's images, triangulate their corners, and
derive the scale (when their size is known) and the ground-control transform (when a CSV of
their coordinates is given); or find a ChArUco board's corners and derive the scale from them.
Writes markers.json; the scale and gcp stages use what it found.

It runs right after the sparse model, before the dense stage, so a control file that names a
marker the model never saw fails in seconds, not after the dense cloud.
"""

from __future__ import annotations

import json
from pathlib import Path

import pycolmap

from doe.core.errors import DoeError
from doe.core.markers import BoardSpec, MarkerSpec

from .board_detect import find_board, neighbour_pairs
from .control import board_bars, control_transform, marker_centres, read_control, scale_bars
from .marker_detect import find_markers
from .marker_points import triangulate_markers, triangulate_points
from .stages import write_text_atomic

# Bump when detection, triangulation or the scale and control maths change: part of the key.
MARKERS_VERSION = "3"


def check_control(spec: MarkerSpec | BoardSpec, gcp) -> None:
    """Control points name square markers' centres: a ChArUco board with --gcp is an error
    (checked before any work by the pipeline, and again by the stage)."""
    if isinstance(spec, BoardSpec) and gcp is not None:
        raise DoeError(f"--gcp is for square markers (--markers DICT[:SIZE]), whose centres it "
                       f"names; the ChArUco board {spec.text()} gives the scale only")


def run_markers(out_dir: Path, spec: MarkerSpec | BoardSpec, gcp: Path | None) -> dict:
    """The stage record: markers seen and located, the scale bars, the control transform."""
    check_control(spec, gcp)
    model = pycolmap.Reconstruction(out_dir / "sparse")
    registered = [image.name for image in model.images.values() if image.has_pose]
    manifest = json.loads((out_dir / "images.json").read_text())
    found = _board if isinstance(spec, BoardSpec) else _squares
    record = {"markers": spec.text(), "gcp": str(gcp) if gcp else None,
              **found(out_dir, spec, gcp, model, manifest, registered)}
    write_text_atomic(out_dir / "markers.json", json.dumps(record, indent=1) + "\n")
    return {key: value for key, value in record.items() if key != "corners"}


def _squares(out_dir, spec: MarkerSpec, gcp, model, manifest, registered) -> dict:
    """Square markers: their 4 corners each, their sides as bars, their centres as GCPs."""
    sightings = find_markers(out_dir / "colour", manifest, registered, spec.dictionary)
    corners = triangulate_markers(model, sightings)
    record = {"seen": {str(i): [s.image for s in seen] for i, seen in sightings.items()},
              "located": sorted(marker_centres(corners)),
              "corners": {str(i): [_corner(c) for c in points] for i, points in corners.items()}}
    if spec.size is not None:
        record["scale"] = scale_bars(corners, spec.size)
    if gcp is not None:
        record["control"] = control_transform(marker_centres(corners), read_control(gcp), gcp,
                                              sightings)
    return record


def _board(out_dir, spec: BoardSpec, gcp, model, manifest, registered) -> dict:
    """A ChArUco board: its corners by id ("seen", "located" and "corners" name corner ids,
    not marker ids; "board" says so), every two neighbouring ones a bar."""
    board = spec.board()
    sightings = find_board(out_dir / "colour", manifest, registered, board)
    points = triangulate_points(model, sightings)
    return {"board": board.record(),
            "seen": {str(i): [s.image for s in seen] for i, seen in sightings.items()},
            "located": sorted(i for i, point in points.items() if point),
            "corners": {str(i): [_corner(point)] for i, point in points.items()},
            "scale": board_bars(points, neighbour_pairs(board), spec.size)}


def _corner(corner) -> dict | None:
    if corner is None:
        return None
    return {"xyz": corner.xyz.tolist(), "images": list(corner.images), "rms_px": corner.rms_px}
