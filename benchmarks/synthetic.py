"""Can SfM use the synthetic sets? Real pycolmap SfM (default options) on generated sets.

SfM runs as a study run does (runners.steps.sfm.run_sfm): one thread per stage and seeded, so
that a level's registered count is the same every time; with pycolmap's default threads the
same set registered 0 and 2 of 20 images in two runs.

Prints, for a clear-water aerial set of 20 images at 1024x768, the registered fraction (target
>= 95 %) and the camera-centre RMSE after a similarity alignment to the ground truth (target
<= 1 % of the scene extent); then, for the same layout from clear water to T4, features per image
and the registered fraction, which should fall gradually as turbidity rises (at least two levels
strictly between 0 % and 100 %). Also the render time per image, wall and CPU, with the load.

    python benchmarks/synthetic.py [--work DIR] [--images 20] [--size 1024x768] [--levels clear,T1,...]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pycolmap

from runners.steps.alignment import umeyama
from runners.steps.sfm import CameraPrior, database_counts
from runners.steps.sfm import run_sfm as study_sfm
from scenes import TURBIDITY, generate_set, validate_spec
from scenes.generate import _encode, _Set


def run_sfm(image_dir: Path, work: Path, seed: int):
    """Extract, match exhaustively, map, as a study run with one thread and `seed`; the largest
    model (or None) and keypoints per image. The camera: SIMPLE_RADIAL from the EXIF focal."""
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    names = sorted(path.name for path in image_dir.iterdir())
    outcome = study_sfm(image_dir, work, image_names=names, seed=seed, sfm={},
                        camera=CameraPrior(model="SIMPLE_RADIAL", params=None))
    counts = database_counts(outcome.database)
    return outcome.largest(), counts["total_keypoints"] / counts["num_images_db"]


def centre_rmse(model, truth_dir: Path) -> float:
    """RMSE (m) of registered camera centres after the best similarity onto the ground truth."""
    truth = pycolmap.Reconstruction(truth_dir)
    true_centres = {image.name: image.projection_center() for image in truth.images.values()}
    pairs = [(image.projection_center(), true_centres[image.name])
             for image in model.images.values() if image.has_pose]
    estimated, reference = (np.array(side) for side in zip(*pairs))
    s, R, t = umeyama(estimated, reference)
    residual = reference - (s * estimated @ R.T + t)
    return float(np.sqrt((residual ** 2).sum(1).mean()))


def evaluate(set_dir: Path, work: Path, seed: int) -> dict:
    scene = json.loads((set_dir / "scene.json").read_text())
    start = time.perf_counter()
    model, features = run_sfm(set_dir / "images", work, seed)
    images = len(scene["images"])
    row = {"features": features, "registered": 0, "images": images,
           "rmse": float("nan"), "extent": scene["extent"]["diagonal_m"],
           "sfm_s": time.perf_counter() - start}
    if model is not None:
        row["registered"] = model.num_reg_images()
        if row["registered"] >= 3:
            row["rmse"] = centre_rmse(model, set_dir / "ground_truth")
    return row


def render_seconds(size: str, frames: int = 5) -> tuple[float, float]:
    """Mean (wall, CPU) seconds to render one frame (scene and its relief tiles already built:
    frame 0 builds them, untimed), water and JPEG encoding included; CPU time is what the
    machine's load does not inflate. Target: <= 1 s CPU at 1024x768."""
    the_set = _Set(validate_spec({"preset": "aerial_clean", "size": size, "turbidity": "T2"}))
    the_set.image(0)
    start, cpu = time.perf_counter(), time.process_time()
    for index in range(1, frames + 1):
        _encode(the_set.image(index), the_set.params, the_set.K)
    return (time.perf_counter() - start) / frames, (time.process_time() - cpu) / frames


def graded(rows: list) -> bool:
    """At least two turbidity levels register a share strictly between none and all images."""
    return sum(0 < row["registered"] < row["images"] for _, row in rows) >= 2


def _line(label: str, row: dict) -> str:
    share = row["registered"] / row["images"]
    rmse = row["rmse"]
    relative = f"{100 * rmse / row['extent']:6.2f} %" if np.isfinite(rmse) else "     - "
    return (f"{label:<28} {row['features']:>9.0f} {row['registered']:>4d}/{row['images']:<3d}"
            f" {100 * share:6.1f} % {1000 * rmse if np.isfinite(rmse) else float('nan'):9.1f}"
            f" {relative} {row['sfm_s']:7.1f}")


def sweep(work: Path, preset: str, images: int, size: str, seed: int, levels) -> list:
    rows = []
    for level in levels:
        set_dir = generate_set(work / f"{preset}_{images}_{size}_{level}_{seed}", preset=preset,
                               images=images, size=size, turbidity=level, seed=seed)
        rows.append((level, evaluate(set_dir, work / "sfm" / set_dir.name, seed)))
        print(_line(f"  {level} ({TURBIDITY[level]['jerlov']})", rows[-1][1]), flush=True)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, help="folder for sets and models (default: a temp dir)")
    parser.add_argument("--images", type=int, default=20)
    parser.add_argument("--size", default="1024x768")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--small", default="12@640x480,12@320x240",
                        help="extra demo-sized sweeps, IMAGES@SIZE, comma separated ('' for none)")
    parser.add_argument("--levels", default=",".join(TURBIDITY),
                        help="turbidity levels, comma separated (the targets are checked on all)")
    args = parser.parse_args(argv)
    levels = [level for level in args.levels.split(",") if level]
    if any(level not in TURBIDITY for level in levels):
        parser.error(f"--levels: choose from {', '.join(TURBIDITY)}")
    work = args.work or Path(tempfile.mkdtemp(prefix="synthetic-bench-"))
    pycolmap.logging.minloglevel = 2   # warnings and errors only: the table is the output
    wall, cpu = render_seconds(args.size)
    print(f"render: {wall:.2f} s wall, {cpu:.2f} s CPU per {args.size} image (scene built once;"
          " target <= 1 s CPU at 1024x768);"
          f" load average {os.getloadavg()[0]:.2f}", flush=True)
    header = (f"{'set / water':<28} {'feat/img':>9} {'reg':>8} {'share':>8} {'RMSE mm':>9}"
              f" {'%extent':>8} {'SfM s':>7}")
    sweeps = [(args.images, args.size)] + [
        (int(n), size) for n, size in (item.split("@") for item in args.small.split(",") if item)]
    ok = True
    for images, size in sweeps:
        print(f"\naerial_clean, {images} images at {size}, seed {args.seed}")
        print(header, flush=True)
        rows = sweep(work, "aerial_clean", images, size, args.seed, levels)
        if (images, size) == (args.images, args.size) and levels == list(TURBIDITY):
            clear = rows[0][1]
            ok &= clear["registered"] / clear["images"] >= 0.95
            ok &= clear["rmse"] <= 0.01 * clear["extent"]
            ok &= rows[-1][1]["registered"] < clear["registered"] or \
                rows[-1][1]["features"] < 0.5 * clear["features"]
            ok &= graded(rows)
    if levels != list(TURBIDITY):
        print("\ntargets not checked: they need every turbidity level (--levels left out)")
        return 0
    print("\ntargets met (clear >= 95 % registered, RMSE <= 1 % extent, T4 worse, at least two"
          f" levels strictly between 0 % and 100 % registered): {ok}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
