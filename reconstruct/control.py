"""Scale and control from triangulated markers (marker_points): scale bars and a GCP frame.

Scale: every side of every marker whose two corners were triangulated is a bar of the known
size; on a ChArUco board, every two neighbouring corners (one square apart) that were. Bar i gives the factor s_i = size / L_i (L_i its length in the model); the scale is
their mean, its spread their sample SD, and a bar's residual is s·L_i − size, what the scaled
model gets wrong about that side (metres).

Control: a CSV of marker id → x, y, z in the user's frame (any unit) names where the centres of
some markers are. The similarity (scale, R, t) that maps the model's marker centres onto them
in least squares (Umeyama, runners.steps.alignment) brings the model into that frame; a point's
residual is s·R·x + t − its given coordinates. Control stays with square markers: a board's
corners have ids of their own, not markers' (reconstruct.markers refuses a board with --gcp).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from doe.core.errors import DoeError
from runners.steps.alignment import umeyama

SIDES = ((0, 1), (1, 2), (2, 3), (3, 0))   # TL-TR, TR-BR, BR-BL, BL-TL
COLUMNS = ("id", "x", "y", "z")
COLLINEAR = 1e-3     # second/first singular value of the centred points below this: one line


def scale_bars(corners: dict, size: float) -> dict:
    """{factor, sd, sd_pct, size, bars: [{marker, side, model_length, residual_m}]}."""
    bars = [{"marker": marker_id, "side": side,
             "model_length": float(np.linalg.norm(points[a].xyz - points[b].xyz))}
            for marker_id, points in corners.items()
            for side, (a, b) in enumerate(SIDES) if points[a] and points[b]]
    if not bars:
        raise DoeError("--markers: no marker side could be measured (both corners of a side "
                       f"must each be seen in two images); markers seen: {_ids(corners)}")
    return _scale(bars, size)


def board_bars(points: dict, pairs, size: float) -> dict:
    """The same record from a ChArUco board: a bar {corners: [a, b], model_length,
    residual_m} for every neighbouring pair (a, b) (board_detect.neighbour_pairs, one square
    `size` apart) whose two corners `points` (id → Corner or None) holds."""
    bars = [{"corners": [a, b],
             "model_length": float(np.linalg.norm(points[a].xyz - points[b].xyz))}
            for a, b in pairs if points.get(a) and points.get(b)]
    if not bars:
        raise DoeError("--markers: no two neighbouring board corners could be measured (each "
                       "must be seen in two registered images); corners located: "
                       f"{_ids(i for i, p in points.items() if p)}")
    return _scale(bars, size)


def _scale(bars: list[dict], size: float) -> dict:
    """Bars of a known `size` → the record: each bar's factor size / L_i, their mean and SD,
    and each bar's residual (metres) under that mean."""
    factors = np.array([size / bar["model_length"] for bar in bars])
    factor = float(factors.mean())
    sd = float(factors.std(ddof=1)) if len(factors) > 1 else 0.0
    for bar in bars:
        bar["residual_m"] = factor * bar["model_length"] - size
    return {"factor": factor, "sd": sd, "sd_pct": 100.0 * sd / factor, "size": size,
            "bars": bars}


def _ids(found) -> str:
    return ", ".join(str(i) for i in sorted(found)) or "none"


def read_control(path: Path, option: str = "--gcp") -> dict[int, np.ndarray]:
    """id → (3,) coordinates from a CSV with a header naming id, x, y, z (other columns are
    ignored; blank lines and lines starting with # are skipped). DoeError naming the file and
    line for a missing column, a bad number, a repeated id or fewer than three points."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as error:
        raise DoeError(f"{option} {path}: cannot read it ({error.strerror or error})") from None
    rows = [(n, line) for n, line in enumerate(lines, 1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise DoeError(f"{option} {path}: the file is empty; expected a header id,x,y,z")
    header = [h.strip().lower() for h in next(csv.reader([rows[0][1]]))]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise DoeError(f"{option} {path} line {rows[0][0]}: the header needs the columns "
                       f"id, x, y, z; missing {', '.join(missing)}")
    points, first = {}, {}
    for number, values in ((n, next(csv.reader([line]))) for n, line in rows[1:]):
        marker_id, xyz = _row(dict(zip(header, values)), f"{option} {path} line {number}")
        if marker_id in points:
            raise DoeError(f"{option} {path} line {number}: marker {marker_id} is given twice "
                           f"(first on line {first[marker_id]})")
        points[marker_id], first[marker_id] = xyz, number
    if len(points) < 3:
        raise DoeError(f"{option} {path}: {len(points)} control point(s); the transform needs "
                       "at least 3, not on one line")
    return points


def _row(row: dict, where: str) -> tuple[int, np.ndarray]:
    text = (row.get("id") or "").strip()
    if not text.isdigit():
        raise DoeError(f"{where}: a marker id is a whole number >= 0, got {text!r}")
    xyz = []
    for axis in "xyz":
        value = (row.get(axis) or "").strip()
        try:
            xyz.append(float(value))
        except ValueError:
            raise DoeError(f"{where}: {axis} is not a number: {value!r}") from None
    return int(text), np.array(xyz)


def marker_centres(corners: dict) -> dict[int, np.ndarray]:
    """id → the mean of its 4 triangulated corners (markers with a corner missing are left out:
    the mean of three corners is not the centre)."""
    return {marker_id: np.mean([p.xyz for p in points], 0)
            for marker_id, points in corners.items() if all(points)}


def control_transform(centres: dict, control: dict, path, sightings: dict) -> dict:
    """{scale, rotation, translation, rms, points: [{marker, model, given, residual, error}]}.
    DoeError when the file names a marker the model has no centre for, saying why."""
    for marker_id in control:
        if marker_id not in centres:
            raise DoeError(f"--gcp {path}: marker {marker_id} {_why_missing(marker_id, sightings)}"
                           f"; markers located in the model: {_ids(centres)}")
    ids = sorted(control)
    model = np.array([centres[i] for i in ids])
    given = np.array([control[i] for i in ids])
    spread = np.linalg.svd(given - given.mean(0), compute_uv=False)
    if spread[1] <= COLLINEAR * spread[0]:
        raise DoeError(f"--gcp {path}: the control points lie on one line; the rotation about "
                       "it is unknown (give a point off that line)")
    scale, rotation, shift = umeyama(model, given)
    mapped = scale * model @ rotation.T + shift
    errors = np.linalg.norm(mapped - given, axis=1)
    return {"scale": float(scale), "rotation": rotation.tolist(), "translation": shift.tolist(),
            "rms": float(np.sqrt(np.mean(errors ** 2))),
            "points": [{"marker": i, "model": m.tolist(), "given": g.tolist(),
                        "residual": (p - g).tolist(), "error": float(e)}
                       for i, m, g, p, e in zip(ids, model, given, mapped, errors)]}


def _why_missing(marker_id: int, sightings: dict) -> str:
    seen = sightings.get(marker_id, [])
    if not seen:
        return "was not seen in any registered image"
    if len(seen) == 1:
        return f"is seen in one image only ({seen[0].image}), which gives it no depth"
    return f"is seen in {len(seen)} images but its corners could not all be triangulated"
