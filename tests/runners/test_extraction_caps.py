"""What bounds a run's features: extraction at the prepared size (no silent 3200 px resize), the
detection cap flagged where it is reached, and results stored under the old defaults re-run."""

from __future__ import annotations

import cv2
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pycolmap

from doe.core.grid import expand
from doe.core.study import load_study
from runners.steps.sfm import DEFAULT_MAX_FEATURES, CameraPrior, run_sfm
from runners.store import read_results, results_dir, stale_results, study_table
from runners.study_runner import pending_runs, run_study


def _wide_images(folder, count: int = 2, size=(4000, 600), sigma: float = 3.0):
    """Shifted crops of one contrast-stretched blurred-noise texture, 4000 px wide: more than
    pycolmap's 3200."""
    folder.mkdir(parents=True)
    rng = np.random.default_rng(4)
    noise = rng.integers(0, 256, (size[1], size[0] + 200 * count)).astype(np.float32)
    texture = cv2.normalize(cv2.GaussianBlur(noise, (0, 0), sigma), None, 0, 255,
                            cv2.NORM_MINMAX).astype(np.uint8)
    for i in range(count):
        cv2.imwrite(str(folder / f"wide_{i}.png"), texture[:, 200 * i:200 * i + size[0]])
    return folder


def _finest_scale(database) -> float:
    """The smallest keypoint scale (px of the original image) in a feature database."""
    db = pycolmap.Database.open(database)
    try:
        shapes = np.vstack([db.read_keypoints(image.image_id) for image in db.read_all_images()])
    finally:
        db.close()
    return float(np.sqrt(np.abs(shapes[:, 2] * shapes[:, 5] - shapes[:, 3] * shapes[:, 4])).min())


def test_a_run_extracts_an_image_wider_than_3200_px_at_full_size(tmp_path):
    """Under pycolmap's default (max_image_size -1: 3200 px) a 4000 px image is extracted at
    0.8 of its size, so its finest keypoints are 1.25 times coarser in its own pixels. (The
    cap is raised here: a capped extraction keeps the coarsest features and would hide it.)"""
    folder = _wide_images(tmp_path / "wide", count=1, size=(4000, 300), sigma=1.2)
    (tmp_path / "run").mkdir()
    uncapped = {"extraction": {"sift": {"max_num_features": 200000}}}
    outcome = run_sfm(folder, tmp_path / "run", image_names=["wide_0.png"],
                      camera=CameraPrior("SIMPLE_RADIAL", None), sfm=uncapped, seed=0)
    assert outcome.caps.image_size == 4000
    default_db = tmp_path / "default.db"
    options = pycolmap.FeatureExtractionOptions()
    options.num_threads, options.use_gpu = 1, False
    options.sift.max_num_features = 200000
    pycolmap.extract_features(default_db, folder, image_names=["wide_0.png"],
                              extraction_options=options, device=pycolmap.Device.cpu)
    assert _finest_scale(default_db) > 1.2 * _finest_scale(outcome.database)


def _run_rows(tmp_path, text: str, by: str):
    """The results of the study `text`, run in `tmp_path`, indexed by factor `by`."""
    (tmp_path / "s.yaml").write_text(text)
    study = load_study(tmp_path / "s.yaml")
    run_study(study, jobs=2)
    return study_table(study, expand(study)).set_index(by)


def test_each_pyramid_level_is_extracted_at_its_own_size(tmp_path):
    _wide_images(tmp_path / "wide", sigma=8.0)
    rows = _run_rows(tmp_path, "name: wide\nsets: {w: {path: wide}}\nfactors: {PYR: [0, 1]}\n",
                     "PYR")
    assert rows.loc["0", "extraction_max_image_size"] == 4000
    assert rows.loc["1", "extraction_max_image_size"] == 2000


def test_a_low_detection_cap_is_flagged_and_the_default_is_not(tmp_path, subvo_images):
    """Four real 1280x720 pool frames (../shared), linked where they are."""
    (tmp_path / "frames").mkdir()
    for frame in sorted(subvo_images.iterdir())[:4]:
        (tmp_path / "frames" / frame.name).symlink_to(frame)
    rows = _run_rows(tmp_path, "name: caps\nsets: {pool: {path: frames}}\nfactors:\n  EN: [OR]\n"
                     "  PYR: [0]\n  CAP:\n    levels:\n      low: {sfm: {extraction: {sift: "
                     "{max_num_features: 2000}}}}\n      default: {}\n", "CAP")
    assert rows.loc["low", "features_capped"] == 1.0
    assert rows.loc["default", "features_capped"] == 0.0
    assert rows.loc["default", "mean_features"] > 2 * rows.loc["low", "mean_features"]
    assert (rows["matches_capped"] == 0.0).all()
    print(f"mean features: cap 2000 {rows.loc['low', 'mean_features']:.0f}, default "
          f"{DEFAULT_MAX_FEATURES} {rows.loc['default', 'mean_features']:.0f}")


def _store(output, run_id: str, **columns) -> None:
    results_dir(output).mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist([{"run_id": run_id, **columns}]),
                   results_dir(output) / f"{run_id}.parquet")


def test_results_the_old_defaults_bounded_are_run_again_and_no_others(tmp_path):
    (tmp_path / "s.yaml").write_text(
        "name: old\nsets: {a: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, "
        "seed: 1}}}\nfactors: {EN: [OR, GW, HIST], PYR: [0]}\n")
    study = load_study(tmp_path / "s.yaml")
    runs = expand(study)
    old = dict(status="ok", width=320, height=240)
    _store(study.output, runs[0].run_id, mean_features=9000.0, **old)   # met the 8192 cap
    _store(study.output, runs[1].run_id, mean_features=1200.0, **old)   # clear of it
    _store(study.output, runs[2].run_id, mean_features=9000.0, extraction_max_image_size=320,
           **old)                                                        # stored since
    assert stale_results(study.output) == {runs[0].run_id}
    todo = pending_runs(study, runs, retry_failed=False)
    assert [run.run_id for run in todo] == [runs[0].run_id]
    assert len(read_results(study.output)) == 3
