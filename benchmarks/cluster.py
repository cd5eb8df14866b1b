"""Benchmark: the demo study on a one-node Slurm (2 worker jobs of 1 core) against `doe run
--jobs 2` on this machine — what job start-up and the scheduler cost.

    python benchmarks/cluster.py [--study studies/demo.yaml] [--jobs 2]

Starts the private one-node Slurm of the tests (tests/runners/one_node_slurm.py: needs root and
Debian's slurm-wlm and munge), runs the study from scratch in two temporary output folders, one
per backend, and prints both wall times, their ratio (target: at most 1.3) and whether the two
results tables agree (same run ids and metrics, apart from timings and hosts). The synthetic
image sets are made before the clock starts, so both times are the runs alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from doe.core.study import load_study  # noqa: E402
from doe.core.grid import expand  # noqa: E402
from runners.plan import materialize_sets  # noqa: E402
from runners.store import read_results  # noqa: E402
from runners.study_runner import run_study  # noqa: E402
from tests.runners.one_node_slurm import OneNodeSlurm, skip_reason  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SAME = ["run_id", "status", "num_images", "num_registered", "mean_features", "pct_matched",
        "pct_oriented", "reproj_error_px"]


def _timed_run(study, output: Path, backend: str, jobs: int) -> tuple[float, object]:
    study = dataclasses.replace(study, output=output)
    materialize_sets(study, expand(study), jobs=jobs)
    started = time.perf_counter()
    run_study(study, jobs=jobs, backend=backend)
    return time.perf_counter() - started, read_results(output)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=ROOT / "studies" / "demo.yaml")
    parser.add_argument("--jobs", type=int, default=2, help="worker jobs / local runs at once")
    args = parser.parse_args()
    reason = skip_reason()
    if reason:
        print(f"cannot start a one-node Slurm: {reason}")
        return 1
    with tempfile.TemporaryDirectory() as folder:
        slurm = OneNodeSlurm(Path(folder) / "slurm").start()
        os.environ["SLURM_CONF"] = str(slurm.conf)
        try:
            study = load_study(args.study)
            cluster = study.spec.cluster.model_copy(update={
                "backend": "slurm", "walltime": "01:00:00", "cores": 1, "memory": "2GB",
                "jobs": args.jobs, "minimum_jobs": args.jobs})
            on_slurm = dataclasses.replace(study, spec=study.spec.model_copy(
                update={"cluster": cluster}))
            local_s, local = _timed_run(study, Path(folder) / "local", "local", args.jobs)
            slurm_s, remote = _timed_run(on_slurm, Path(folder) / "slurm-out", "slurm", 1)
        finally:
            slurm.stop()
    a = local[SAME].sort_values("run_id").reset_index(drop=True)
    b = remote[SAME].sort_values("run_id").reset_index(drop=True)
    same = a.equals(b)
    if not same:
        differ = [c for c in SAME if not a[c].equals(b[c])]
        print(f"differing columns: {differ}")
        for c in differ[:3]:
            rows = a[c].ne(b[c])
            print(pd.DataFrame({"run_id": a.run_id[rows], "local": a[c][rows],
                                "slurm": b[c][rows]}).head(6).to_string())
    print(f"{study.name}: {len(local)} runs; local --jobs {args.jobs}: {local_s:.1f} s; "
          f"Slurm, {args.jobs} worker jobs of 1 core: {slurm_s:.1f} s; ratio "
          f"{slurm_s / local_s:.2f} (target <= 1.3); same results: {same} "
          f"(load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
