"""One run, start to finish, in the current process: dataset → SfM → metrics → a result row.

Everything the run needs is in its payload (plain JSON data), so the same function runs in a
forked child on this machine or on a Dask worker elsewhere.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import time
import traceback
from pathlib import Path

from doe.core.images import image_size

from .dataset import camera_prior, prepare_images, prepare_masks
from .metrics import NAN, accuracy_metrics, sfm_metrics
from .payload import GroundTruth, RunPayload
from .sfm import CameraPrior, cam_from_world_poses, load_model, run_sfm
from .stereo_run import execute_stereo, failed_stereo_columns
from .shared_work import COST_BASIS, Seconds, SharedLedger, lock_through_scheduler

ACCURACY_KEYS = ("center_error", "center_error_rel", "rotation_error_deg",
                 "pct_within_threshold", "num_aligned")


def base_row(payload: RunPayload) -> dict:
    """The columns every row has, whatever happened to the run."""
    spec = payload.spec
    return {"run_id": payload.run_id, "cell_id": payload.cell_id,
            "replicate": payload.replicate, "seed": spec.seed, **payload.levels,
            "set": spec.set, "method": spec.method.name, "channel": spec.channel,
            "pyramid": spec.pyramid, "num_images": len(payload.sources),
            "host": socket.gethostname()}


def failed_row(payload: RunPayload, status: str, error: str, wall: float = NAN) -> dict:
    if payload.spec.stereo is not None:
        return {**base_row(payload), "status": status, "error": error[-2000:],
                **failed_stereo_columns(), "wall_time_s": wall, "cost_basis": COST_BASIS}
    return {**base_row(payload), "status": status, "error": error[-2000:],
            "pct_oriented": 0.0, "pct_matched": 0.0, "mean_features": NAN,
            "reproj_error_px": NAN, "reproj_error_fullres_px": NAN, "wall_time_s": wall,
            "cost_basis": COST_BASIS}


def execute(payload: RunPayload) -> dict:
    """Run one dataset through SfM (a stereo capture through its technique: stereo_run) and
    return its result row (status ok or no-model)."""
    run_dir, spec = Path(payload.run_dir), payload.spec
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.json").write_text(json.dumps(payload.to_json(), indent=1, default=str))
    if spec.stereo is not None:
        return execute_stereo(payload, base_row(payload))
    own_start, started_at = Seconds.now(), time.time()
    sources = [Path(p) for p in payload.sources]
    image_dir = run_dir / "images"
    shared = SharedLedger()
    developed = Path(payload.developed_dir) if payload.developed_dir else None
    names = prepare_images(sources, spec, image_dir, Path(payload.cache_dir), shared, developed)
    prepared = Seconds.now() - own_start
    size = image_size(image_dir / names[0])
    camera = camera_prior(tuple(payload.camera), size)
    features = payload.shared_features
    masks = prepare_masks(payload.masks, names, image_dir, run_dir / "masks") \
        if payload.masks else None
    outcome = run_sfm(image_dir, run_dir, image_names=names, camera=camera, sfm=spec.sfm,
                      seed=spec.seed, camera_groups=_per_size_groups(spec, image_dir, names),
                      shared_features=Path(features) if features else None, mask_dir=masks)
    row = {**base_row(payload), **sfm_metrics(outcome, len(names), spec.pyramid),
           "error": "", "width": size[0], "height": size[1],
           **_prepare_columns(prepared, shared),
           **{f"{stage}_s": seconds for stage, seconds in outcome.stage_seconds.items()},
           **{f"{stage}_cpu_s": seconds for stage, seconds in outcome.stage_cpu_seconds.items()}}
    model = outcome.largest()
    if payload.ground_truth is not None:
        row.update(_accuracy(model, payload.ground_truth))
    _keep_largest(model, run_dir)
    row.update(_cost_columns(Seconds.now() - own_start, shared, outcome.saved_seconds))
    row["features_reused"] = outcome.features_reused
    row["started_at"], row["finished_at"] = started_at, time.time()
    return row


def _prepare_columns(own: Seconds, shared: SharedLedger) -> dict:
    """Pre-processing seconds as if the run had made every shared image itself: what it spent
    on its own, less what obtaining the shared images cost it, plus their recorded cost."""
    charged = shared.charged(own)
    return {"prepare_s": charged.wall, "prepare_cpu_s": charged.cpu,
            "enhance_s": shared.recorded.wall, "enhance_cpu_s": shared.recorded.cpu,
            "enhanced_here": shared.made}


def _per_size_groups(spec, image_dir: Path, names: list[str]):
    """With `camera: {per_size: true}`, one camera per image size (pycolmap guesses each
    focal length); otherwise None: one camera for the set."""
    if not (spec.camera and spec.camera.get("per_size")):
        return None
    by_size: dict[tuple[int, int], list[str]] = {}
    for name in names:
        by_size.setdefault(image_size(image_dir / name), []).append(name)
    return [(group, CameraPrior(model=spec.camera["model"], params=None))
            for group in by_size.values()]


def _cost_columns(own: Seconds, shared: SharedLedger, saved_features) -> dict:
    """The run's cost on its own (`wall_time_s`, `cpu_time_s`): its own seconds, with shared
    images and features counted at what they cost when they were made, whichever run made
    them; `elapsed_s` is what this run itself spent."""
    saved = Seconds(*saved_features) if saved_features else Seconds()
    charged = shared.charged(own) + saved
    return {"elapsed_s": own.wall, "elapsed_cpu_s": own.cpu, "wall_time_s": charged.wall,
            "cpu_time_s": charged.cpu, "cost_basis": COST_BASIS}


def _accuracy(model, ground_truth: GroundTruth) -> dict:
    truth = cam_from_world_poses(load_model(Path(ground_truth.model)))
    return accuracy_metrics(model, truth, ground_truth.extent)


def _keep_largest(model, run_dir: Path) -> None:
    """Keep the largest model (COLMAP binary); drop the other models and the database.

    The database (every keypoint, descriptor and match) is by far the largest file of a run —
    a few hundred MB for a few hundred photographs — and its counts are already in the row.
    """
    (run_dir / "database.db").unlink(missing_ok=True)
    sparse = run_dir / "sparse"
    shutil.rmtree(sparse, ignore_errors=True)
    if model is not None:
        sparse.mkdir()
        model.write(sparse)
    shutil.rmtree(run_dir / "sparse_all", ignore_errors=True)


def child_main(payload: RunPayload, connection) -> None:
    """Entry point of the per-run child process: log to the run's file, send back the row."""
    # Ctrl-C reaches the whole process group; the study's parent stops its runs itself (and
    # records nothing for them), so a run must not turn the signal into a "failed" row.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    run_dir = Path(payload.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    log = os.open(run_dir / "sfm.log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(log, 2)  # pycolmap (glog) writes to fd 2: this sends it to the run's own log
    os.dup2(log, 1)
    if payload.fail_for_test:
        os.abort()  # a stand-in for a crash inside pycolmap, used by the failure tests
    time.sleep(payload.sleep_for_test)  # a stand-in for a hung run (timeout tests)
    lock_through_scheduler(payload.lock_scheduler)
    try:
        row = execute(payload)
    except Exception as error:  # recorded as the run's status; the study goes on
        traceback.print_exc()
        row = failed_row(payload, "failed", f"{type(error).__name__}: {error}")
    connection.send(row)
    connection.close()
