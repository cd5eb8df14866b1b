"""A finished study's results table made in code, for any study file: no SfM run needed.

The table has the rows of the study's grid (`doe.core.grid.expand`) and the columns
`runners.store.study_table` gives them, with metrics drawn from a simple model of how the factors
act (enhancement helps, a coarser pyramid level trades features for time, a single channel costs a
little, sets differ), so a report made from it has effects to find, ties to break and a few runs
that failed or oriented nothing. Used by the report benchmark and the report tests of the
reference study.
"""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd

from analysis.report import ReportInput, from_study
from doe.core.grid import expand
from doe.core.study import load_study

# how much each enhancement helps (other names get an effect from their own name)
METHOD_EFFECT = {"OR": 0.0, "HIST": 0.4, "CLAHE": 0.9, "GW": 0.1, "ACE": 1.0, "PCA": 0.3}


def _level_effect(name: str) -> float:
    """A stable effect in [-0.5, 0.5) for a level with no modelled effect."""
    return (zlib.crc32(name.encode()) % 1000) / 1000 - 0.5


def _quality(levels: dict, roles: dict, set_names: list[str]) -> float:
    quality = 0.0
    for factor, level in levels.items():
        role = roles.get(factor)
        if role == "EN":
            quality += METHOD_EFFECT.get(level, _level_effect(level))
        elif role == "CH":
            quality -= 0.3 * (level != "RGB")
        elif role == "SET":
            quality += 0.4 * set_names.index(level) / max(1, len(set_names) - 1) - 0.2
        elif role != "PYR":
            quality += 0.3 * _level_effect(f"{factor}={level}")
    return quality


def _metrics(rng, quality: float, pyramid: int, images: int) -> dict:
    scale = 4.0 ** (pyramid - 1)
    registered = int(rng.binomial(images, 1 / (1 + np.exp(-(1.2 + 1.5 * quality - 0.4 * pyramid)))))
    reproj = max(0.2, 0.6 - 0.08 * quality + rng.normal(0, 0.04))
    center = max(0.001, 0.05 - 0.01 * quality + 0.03 * reproj + rng.normal(0, 0.004))
    wall = 14 / scale + rng.gamma(2, 0.5)
    return {"num_images": images, "num_registered": registered,
            "pct_oriented": 100 * registered / images,
            "mean_features": (5000 + 600 * quality) / scale + rng.normal(0, 80),
            "pct_matched": max(0.0, 5 + 0.8 * quality + rng.normal(0, 0.3)),
            "reproj_error_px": reproj, "reproj_error_fullres_px": reproj * 2 ** (pyramid - 1),
            "num_points3D": 1500 / scale, "mean_track_length": 3.8, "num_models": 1,
            "wall_time_s": wall, "cpu_time_s": 1.6 * wall, "center_error": center,
            "center_error_rel": center / 2.0, "rotation_error_deg": 20 * center,
            "pct_within_threshold": min(100.0, 100 - 400 * center)}


def results_for(study, seed: int = 0) -> pd.DataFrame:
    """The finished results table of `study` (a loaded Study): ~2 % failed, ~2 % no model."""
    rng = np.random.default_rng(seed)
    roles = {name: factor.role for name, factor in study.factors.items()}
    set_names = list(study.sets)
    rows = []
    for run in expand(study):
        row = {"run_id": run.run_id, **run.levels, "replicate": run.replicate, "status": "ok",
               "error": ""}
        images = int((run.spec.synthetic or {}).get("images") or 12)
        roll = rng.random()
        if roll < 0.02:
            row.update(status="failed", error="RuntimeError: feature extraction ran out of memory")
        elif roll < 0.04:
            row.update(status="no-model", num_images=images, num_registered=0, pct_oriented=0.0,
                       pct_matched=0.0, mean_features=900.0, wall_time_s=3.0, cpu_time_s=4.0)
        else:
            row.update(_metrics(rng, _quality(run.levels, roles, set_names),
                                int(run.spec.pyramid), images))
        rows.append(row)
    return pd.DataFrame(rows)


def study_input(path, seed: int = 0) -> ReportInput:
    """The ReportInput of the study file at `path` with a generated finished results table."""
    study = load_study(path, check_images=False)
    return from_study(study, results_for(study, seed))
