"""Bringing a model into its reference's frame before measuring it: ICP through Open3D.

ICP only refines; where it starts decides whether it finds the right pose. The start, in order:
- cameras: a `doe reconstruct` model of a synthetic set starts from the similarity that maps
  its cameras onto the set's true cameras (reconstruct.accuracy), the frame of the generator's
  true surface; ICP then stays rigid, since the cameras' spread fixes the scale better than a
  partial view of an open surface does (free, ICP shrank a small Poisson mesh by 8 %);
- as given: a model that already overlaps the reference (scaled and put into the user's frame
  by control points) starts where it is, and ICP stays rigid so the known scale is kept;
- principal axes: otherwise centroids, spreads and principal axes are matched, and of the four
  proper rotations that match axes the one ICP fits best is kept (a model of the same object).

`--align cameras` is the cameras' similarity alone, as benchmarks/reconstruct.py measures: the
error of the model's pose and scale as well as of its shape, which ICP would fit away.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from doe.core.errors import DoeError

from .clean import point_cloud
from .reference import Geometry

ICP_POINTS = 100_000       # model points ICP uses; more only slows it
CANDIDATE_POINTS = 3_000   # model points that choose between the principal-axes starts
TARGET_POINTS = 300_000    # reference samples near the model: finer than a dense cloud's noise
START_REACH = 0.05         # first ICP pass: pairs within 5 % of the model's diagonal
OVERLAP = 0.5              # share of model points near the reference for "as given"


@dataclass
class Alignment:
    """The similarity (4×4, x_ref = M · x_model) applied to the model, how it was found, and
    ICP's fitness (share of model points paired) and RMS of the paired distances."""

    method: str
    start: str
    matrix: np.ndarray
    fitness: float | None = None
    rmse: float | None = None

    @property
    def scale(self) -> float:
        return float(np.cbrt(np.linalg.det(self.matrix[:3, :3])))

    def apply(self, points: np.ndarray) -> np.ndarray:
        return points @ self.matrix[:3, :3].T + self.matrix[:3, 3]

    def to_dict(self) -> dict:
        return {"method": self.method, "start": self.start, "scale": self.scale,
                "matrix": self.matrix.round(9).tolist(), "fitness": self.fitness,
                "rmse": self.rmse}


def align(model: Geometry, reference: Geometry, method: str) -> Alignment:
    """The model's alignment to the reference by `method`: icp, cameras, markers or none."""
    if method == "none":
        return Alignment("none", "as given", np.eye(4))
    if method == "cameras":
        cameras = camera_start(model.path)
        if cameras is None:
            raise DoeError(f"--align cameras: {model.path} is not a `doe reconstruct` model "
                           "of one synthetic set (sparse/ and images.json beside it, a "
                           "ground_truth/ in the set); use icp or none")
        return Alignment("cameras", "cameras", cameras)
    if method == "markers":
        # A reference mesh or cloud carries no marker positions; the markers' frame is the
        # control points' one, which `doe reconstruct --gcp` already puts the model in.
        raise DoeError("--align markers needs marker positions in the reference, which a "
                       "mesh or cloud does not carry: compare the copy `doe reconstruct "
                       "--markers DICT --gcp FILE` writes in the control points' frame "
                       "(gcp/dense.ply) with --align none, or icp to refine it")
    if method != "icp":
        raise DoeError(f"--align: give icp, cameras, markers or none, not {method!r}")
    rng = np.random.default_rng(0)
    source = model.points[rng.choice(len(model.points), min(ICP_POINTS, len(model.points)),
                                     replace=False)]
    cameras = camera_start(model.path)
    if cameras is not None:
        return _refine(source, reference, cameras, "cameras", scaling=False)
    if _overlap(source, reference) >= OVERLAP:
        return _refine(source, reference, np.eye(4), "as given", scaling=False)
    # each candidate is tried on a few model points; only the best is refined on all
    few = source[:CANDIDATE_POINTS]
    fits = [_refine(few, reference, start, "principal axes", scaling=True, passes=1)
            for start in _axis_starts(source, reference.points)]
    best = max(fits, key=lambda fit: (fit.fitness, -fit.rmse))
    return _refine(source, reference, best.matrix, "principal axes", scaling=True)


def similarity_matrix(scale: float, rotation: np.ndarray, shift: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = scale * rotation, shift
    return matrix


def synthetic_source(model_path: Path) -> tuple[Path, Path] | None:
    """(sparse model folder, synthetic set folder) when `model_path` is a model of a `doe
    reconstruct` output folder (sparse/ beside it, images.json there or up to two folders up)
    whose images all come from one synthetic set with a ground truth; else None."""
    folder = Path(model_path).resolve().parent
    manifest = next((f / "images.json" for f in (folder, *folder.parents[:2])
                     if (f / "images.json").is_file()), None)
    if not (folder / "sparse").is_dir() or manifest is None:
        return None
    sources = {Path(entry["source"]).parents[1]
               for entry in json.loads(manifest.read_text())["images"].values()}
    if len(sources) != 1 or not (next(iter(sources)) / "ground_truth").is_dir():
        return None
    return folder / "sparse", next(iter(sources))


def camera_start(model_path: Path) -> np.ndarray | None:
    """The camera similarity into the ground-truth frame for a model of one synthetic set
    (synthetic_source), or None."""
    import pycolmap

    from .accuracy import alignment

    found = synthetic_source(model_path)
    if found is None:
        return None
    sparse, set_dir = found
    try:
        similarity = alignment(pycolmap.Reconstruction(sparse), set_dir / "ground_truth")
    except ValueError:   # too few cameras match: start as if there were none
        return None
    return similarity_matrix(*similarity)


def _diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(0) - points.min(0)))


def _target(reference: Geometry, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Reference points inside the box [low, high]: the cloud's own, or a mesh sampled evenly
    there (a pilot sample says what share of the surface lies in the box, so one large
    triangle, a floor or a seabed, still gets TARGET_POINTS samples where the model is)."""
    import open3d as o3d

    if reference.is_mesh:
        mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(reference.points),
                                         o3d.utility.Vector3iVector(reference.triangles))
        o3d.utility.random.seed(0)
        pilot = np.asarray(mesh.sample_points_uniformly(20_000).points)
        share = np.mean(np.all((pilot >= low) & (pilot <= high), axis=1))
        count = int(min(5_000_000, TARGET_POINTS / max(share, 1e-3)))
        points = np.asarray(mesh.sample_points_uniformly(count).points)
    else:
        points = reference.points
    inside = points[np.all((points >= low) & (points <= high), axis=1)]
    if len(inside) < 10:
        raise DoeError(f"the model does not overlap the reference {reference.path} after "
                       "the initial alignment; try --align none on a model in its frame")
    return inside


def _overlap(source: np.ndarray, reference: Geometry) -> float:
    """Share of model points within START_REACH of the model's diagonal of the reference."""
    reach = START_REACH * _diagonal(source)
    margin = np.full(3, reach)
    try:
        target = _target(reference, source.min(0) - margin, source.max(0) + margin)
    except DoeError:
        return 0.0
    distances = np.asarray(point_cloud(source).compute_point_cloud_distance(
        point_cloud(target)))
    return float(np.mean(distances <= reach))


def _refine(source: np.ndarray, reference: Geometry, start: np.ndarray, name: str, *,
            scaling: bool, passes: int = 2) -> Alignment:
    """ICP passes from `start`: pairs within START_REACH of the diagonal, then within three
    times the 90th-percentile distance the pass before left (outliers stay unpaired)."""
    import open3d as o3d

    registration = o3d.pipelines.registration
    moved = source @ start[:3, :3].T + start[:3, 3]
    diagonal = _diagonal(moved)
    margin = np.full(3, 0.1 * diagonal)
    target = point_cloud(_target(reference, moved.min(0) - margin, moved.max(0) + margin))
    cloud, matrix, result = point_cloud(source), start, None
    reach = START_REACH * diagonal
    for _ in range(passes):
        result = registration.registration_icp(
            cloud, target, reach, matrix,
            registration.TransformationEstimationPointToPoint(with_scaling=scaling),
            registration.ICPConvergenceCriteria(max_iteration=60))
        matrix = np.asarray(result.transformation)
        placed = point_cloud(source @ matrix[:3, :3].T + matrix[:3, 3])
        reach = 3 * float(np.percentile(placed.compute_point_cloud_distance(target), 90))
    return Alignment("icp", name, matrix, float(result.fitness), float(result.inlier_rmse))


def _axis_starts(source: np.ndarray, target: np.ndarray) -> list[np.ndarray]:
    """Similarities matching centroid, RMS spread and principal axes of the model to the
    reference's, one per proper rotation that maps axes onto axes (signs of two axes)."""
    def frame(points):
        centre = points.mean(0)
        axes = np.linalg.svd(points - centre, full_matrices=False)[2]
        spread = np.sqrt(np.mean(np.sum((points - centre) ** 2, axis=1)))
        return centre, axes, spread

    (c_s, a_s, s_s), (c_t, a_t, s_t) = frame(source), frame(target)
    starts = []
    for signs in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        flipped = a_s * np.array([signs[0], signs[1], 1])[:, None]
        flipped[2] = np.cross(flipped[0], flipped[1])
        rotation = a_t.T @ flipped
        if np.linalg.det(rotation) < 0:
            rotation = a_t.T @ np.diag([1, 1, -1]) @ flipped
        scale = s_t / s_s
        starts.append(similarity_matrix(scale, rotation, c_t - scale * rotation @ c_s))
    return starts
