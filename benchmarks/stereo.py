"""Active against passive stereo in the synthetic tank, per clay level: density, deletions,
error and seconds per pair.

    python benchmarks/stereo.py [--object plane] [--clay air,0,5,10,15,20] [--size 640x480]
                                [--block 5] [--level 0] [--threshold 0.02] [--skip-bits 0]
                                [--seed 0]

Each clay level is rendered once (not timed); each technique then runs on the true rig's
calibration and its cloud goes through stereo.responses: points per 100 object pixels,
the % deleted (object mask, statistical outliers, local-surface noise), coverage, the signed
error to the true surface (mean, SD) and the mean absolute error, in mm. Seconds are the
technique's own (rectification, decoding or matching, triangulation) per pair or sequence,
on one core as numpy and OpenCV use it here, with the 1-minute load average printed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

# This file is named like the package it times: keep its own folder off the import path.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402


def arguments():
    from scenes.tank_objects import OBJECTS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="plane", choices=OBJECTS)
    parser.add_argument("--clay", default="air,0,5,10,15,20")
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--block", type=int, default=5)
    parser.add_argument("--level", type=int, default=0)
    parser.add_argument("--threshold", type=float, default=0.02)
    parser.add_argument("--skip-bits", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    return parser.parse_args()


def run_technique(name, capture, rect, args):
    from stereo.active import ActiveParams, active_cloud
    from stereo.passive import PassiveParams, passive_cloud

    start = time.perf_counter()
    if name == "active":
        points = active_cloud(*capture.active, rect, capture.rig.projector.size[0],
                              ActiveParams(threshold=args.threshold, skip_bits=args.skip_bits))
    else:
        points = passive_cloud(*capture.passive, rect,
                               PassiveParams(block=args.block, level=args.level))
    return points, time.perf_counter() - start


def row(clay, name, capture, points, seconds):
    from stereo.responses import stereo_responses

    sample = capture.spec.object if capture.spec.object in ("plane", "cylinder") else None
    result = stereo_responses(points, capture.surface, capture.object_mask, capture.rig.left.K,
                              sample=sample)
    return (f"{clay:>5} {name:>8} {result.points_per_100px:8.1f} {result.deleted_pct:8.1f} "
            f"{result.coverage_pct:7.1f} {result.error_mean_mm:8.3f} {result.error_sd_mm:7.3f} "
            f"{result.error_abs_mm:7.3f} {result.fit_rms_mm:7.3f} {seconds:6.2f}")


def main():
    from scenes.tank import TankSpec, render_tank
    from scenes.tank_rig import RigSpec
    from stereo.rig import StereoCalibration, rectify

    args = arguments()
    size = tuple(int(v) for v in args.size.lower().split("x"))
    print(f"object {args.object}, {size[0]}x{size[1]}, passive block {args.block} level "
          f"{args.level}, active threshold {args.threshold} skip_bits {args.skip_bits}; "
          f"load {os.getloadavg()[0]:.2f}")
    print(f"{'clay':>5} {'tech':>8} {'pts/100':>8} {'del %':>8} {'cov %':>7} {'mean mm':>8} "
          f"{'sd mm':>7} {'|e| mm':>7} {'fit mm':>7} {'s':>6}")
    for text in args.clay.split(","):
        clay = None if text == "air" else float(text)
        capture = render_tank(TankSpec(object=args.object, clay_mg_l=clay,
                                       rig=RigSpec(size=size), seed=args.seed))
        rig = capture.rig
        calibration = StereoCalibration(rig.left.K, np.zeros(5), rig.right.K, np.zeros(5),
                                        rig.right.R, rig.right.t, rig.left.size)
        rect = rectify(calibration)
        for name in ("active", "passive"):
            points, seconds = run_technique(name, capture, rect, args)
            print(row(text, name, capture, points, seconds), flush=True)
    print(f"load at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
