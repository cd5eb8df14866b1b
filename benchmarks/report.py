"""Benchmark: the full report (HTML, PDF, tables, best.json) of three studies' results.

    python benchmarks/report.py [--case demo|reference|synthetic ...] [--runs 1000] [--out DIR]

- demo: studies/demo.yaml (28 runs, 4 analyses), target 5 s;
- reference: studies/baiae.yaml (273 runs, 12 analyses), target 20 s;
- synthetic: a 1 000-run table over five sets with ground truth, target 10 s.

The results tables are made in code with the columns `runners.store.study_table` produces (the
study files' own grids for demo and reference; see tests/report/study_results.py), with a few
failed and no-model runs, so no SfM runs are needed. Each report is timed cold (no cache), then
— for the two studies — again after one analysis is edited, with the fits of the cold report
in the cache (what `doe report` does after an edit). Prints wall and CPU seconds and the load.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.report import ReportInput, write_report  # noqa: E402
from analysis.report.cache import ResultCache  # noqa: E402
from tests.report.study_results import study_input  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
STUDIES = {"demo": (ROOT / "studies" / "demo.yaml", 5.0),
           "reference": (ROOT / "studies" / "baiae.yaml", 20.0)}
SYNTHETIC_TARGET = 10.0

FACTORS = {"EN": ["OR", "HIST", "CLAHE", "GW", "ACE"], "PYR": ["1", "2"],
           "CH": ["RGB", "R", "G", "B"], "SET": ["s1", "s2", "s3", "s4", "s5"]}
EFFECT = {"OR": 0.0, "HIST": 0.4, "CLAHE": 0.9, "GW": 0.1, "ACE": 1.0}


def _metrics(rng, en, pyr, ch, set_index):
    scale = 4.0 ** (int(pyr) - 1)
    quality = EFFECT[en] - 0.3 * (ch != "RGB") + 0.2 * set_index + rng.normal(0, 0.25)
    reproj = max(0.2, 0.6 - 0.08 * quality + rng.normal(0, 0.04))
    center = max(0.001, 0.05 - 0.01 * quality + 0.03 * reproj + rng.normal(0, 0.004))
    return {"mean_features": (5000 + 600 * quality) / scale + rng.normal(0, 80),
            "pct_matched": 5 + 0.8 * quality + rng.normal(0, 0.3),
            "pct_oriented": min(100.0, 80 + 8 * quality + rng.normal(0, 4)),
            "reproj_error_px": reproj, "reproj_error_fullres_px": reproj * 2 ** int(pyr),
            "num_points3D": 1500 / scale, "mean_track_length": 3.8, "num_models": 1,
            "wall_time_s": 14 / scale + rng.gamma(2, 0.5), "center_error": center,
            "center_error_rel": center / 2.0, "rotation_error_deg": 20 * center,
            "pct_within_threshold": min(100.0, 100 - 400 * center)}


def results_table(runs: int = 1000, seed: int = 0) -> pd.DataFrame:
    """A finished study's table: the factor grid repeated to `runs` rows, ~2 % failures."""
    rng = np.random.default_rng(seed)
    grid = pd.MultiIndex.from_product(list(FACTORS.values()), names=list(FACTORS)).to_frame(
        index=False)
    rows = []
    for i in range(runs):
        cell = grid.iloc[i % len(grid)]
        row = {**cell.to_dict(), "run_id": f"{i:016x}", "replicate": i // len(grid),
               "status": "ok", "error": ""}
        roll = rng.random()
        if roll < 0.01:
            row.update(status="failed", error="RuntimeError: feature extraction ran out of memory")
        elif roll < 0.03:
            row.update(status="no-model", pct_oriented=0.0, pct_matched=0.0, mean_features=900.0)
        else:
            row.update(_metrics(rng, cell.EN, cell.PYR, cell.CH, FACTORS["SET"].index(cell.SET)))
        rows.append(row)
    return pd.DataFrame(rows)


def report_input(runs: int) -> ReportInput:
    return ReportInput(name="bench", table=results_table(runs), factors=FACTORS,
                       roles={f: f for f in FACTORS}, replicates=max(1, runs // 200),
                       sets=[{"name": s, "kind": "synthetic", "images": 12, "ground_truth": True}
                             for s in FACTORS["SET"]])


def _cpu_seconds() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(
        resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _timed(data: ReportInput, out: Path, cache=None):
    start, cpu = time.perf_counter(), _cpu_seconds()
    written = write_report(data, out, cache=cache)
    return time.perf_counter() - start, _cpu_seconds() - cpu, written


def _line(name: str, wall: float, cpu: float, target: float | None, extra: str = "") -> str:
    verdict = "" if target is None else (
        f" (target {target:g} s: {'met' if wall <= target else 'MISSED'})")
    # CPU time of this process and its workers: on a shared machine the wall time also counts
    # whatever else is running, the CPU time does not
    return (f"{name:<34} {wall:6.2f} s wall, {cpu:6.2f} s CPU{verdict}; "
            f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores{extra}")


def _edited(data: ReportInput) -> ReportInput:
    """The same study with its last analysis' alpha changed (a researcher's typical edit)."""
    analyses = list(data.analyses)
    analyses[-1] = analyses[-1].model_copy(update={"alpha": 0.1})
    return ReportInput(**{**data.__dict__, "analyses": analyses})


def study_case(name: str, out: Path) -> bool:
    path, target = STUDIES[name]
    data = study_input(path)
    wall, cpu, written = _timed(data, out / name)
    pages = written.pages
    print(_line(f"{name} ({len(data.table)} runs), cold", wall, cpu, target,
                f"; PDF {pages['total']} pages (summary {pages['summary']}, body "
                f"{pages['body']}, appendix {pages['appendix']})"))
    with tempfile.TemporaryDirectory() as folder:
        cache = ResultCache(Path(folder))
        write_report(data, out / f"{name}-warm", cache=cache)
        warm_wall, warm_cpu, again = _timed(_edited(data), out / f"{name}-edited", cache)
    print(_line(f"{name}, one analysis edited", warm_wall, warm_cpu, None,
                f"; {again.reused} jobs reused, {again.computed} run"))
    return wall <= target


def synthetic_case(runs: int, out: Path) -> bool:
    wall, cpu, _ = _timed(report_input(runs), out / "synthetic")
    print(_line(f"synthetic ({runs} runs), cold", wall, cpu, SYNTHETIC_TARGET))
    return wall <= SYNTHETIC_TARGET


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", choices=["demo", "reference", "synthetic"],
                        help="which reports to time (default: all three)")
    parser.add_argument("--runs", type=int, default=1000, help="runs of the synthetic case")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="doe-report-bench-"))
    met = []
    for case in args.case or ["demo", "reference", "synthetic"]:
        met.append(synthetic_case(args.runs, out) if case == "synthetic" else
                   study_case(case, out))
    print(f"reports in {out}")
    return 0 if all(met) else 1


if __name__ == "__main__":
    sys.exit(main())
