"""A D-optimal half of a real full grid: what its analysis finds, and what it misses.

The full grid (EN 2 × PYR 2 × CH 2 × SET 2 = 16 cells) of a tiny generated study is run through
real pycolmap once; its results table is analysed (main-effects ANOVA, Tukey means) on all 16 runs
and on the 8 runs of the study's own D-optimal design for that model (4 per set, the same cells in
both). Both analyses read the same real runs (same run ids): any difference comes from the design.

What agrees (asserted): for every response, every factor significant at 5 % in the full grid has
the same best level in the subset, and no factor is significant in the subset only; the
strongest effect on pct_oriented (the set) is significant in the full grid and is the strongest
of the four in the subset too.
Where it did not (measured on generator 5, printed by the test): with 8 runs the main-effects
model leaves 3 error df instead of 11. The set's p on pct_oriented goes from < 0.0001 to 0.066,
because three of the half's eight cells orient 2 of 6 images (one on the clear set, where the
others orient all 6, and two on the turbid set, where the others orient none); and the PYR × SET
interaction that the linear model ignores inflates the residual, so PYR and SET on
mean_features (full grid p = 0.005, 0.002) are not significant in the subset (p = 0.17, 0.13).
Same direction, less power: the price of half the runs, which `doe design --effect --sigma`
shows before running. Which runs of a six-image set register moves with any change of
the rendered bytes, so the test asserts the ranking, not a p-value of the half.
"""

from __future__ import annotations

import pytest

import doe.design.sequential  # noqa: F401  (registers the cell chooser)
from analysis.study import run_analysis
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import study_table
from runners.study_runner import run_study

STUDY = """\
name: subset
seed: 2
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 480x360, turbidity: clear, seed: 1}}
  b: {synthetic: {preset: aerial_sand, images: 6, size: 480x360, turbidity: T2, seed: 1}}
factors:
  EN: [OR, HIST]
  PYR: [0, 1]
  CH: [RGB, G]
  SET: [a, b]
"""
FACTORS = ["EN", "PYR", "CH", "SET"]
RESPONSES = ["pct_oriented", "mean_features", "num_points3D"]


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    root = tmp_path_factory.mktemp("subset")
    (root / "full.yaml").write_text(STUDY)
    # the designed study shares the full study's output folder: its runs are the same runs
    (root / "half.yaml").write_text(STUDY.replace("name: subset", "name: subset\noutput: "
                                                  "runs/subset") +
                                    "design: {type: optimal, runs: 8, model: linear}\n")
    full = load_study(root / "full.yaml")
    run_study(full, jobs=2)
    half = load_study(root / "half.yaml")
    assert half.output == full.output
    return study_table(full, expand(full)), study_table(half, expand(half))


def _summary(table, response):
    result = run_analysis(table, factors=FACTORS, responses=[response], model="linear")
    fit = result.results[response]
    p = fit.anova.table.set_index("source")["p"]
    best = {f: str(c.means.sort_values("mean").iloc[-1][f]) for f, c in fit.comparisons.items()}
    return {f: float(p[f]) for f in FACTORS}, best


def test_the_optimal_half_finds_the_full_grids_main_effects(tables):
    full_table, half_table = tables
    assert len(full_table) == 16 and len(half_table) == 8
    assert set(half_table["run_id"]) <= set(full_table["run_id"])
    assert (full_table["status"].isin(["ok", "no-model"])).all()  # no-model is a result
    for response in RESPONSES:
        p_full, best_full = _summary(full_table, response)
        p_half, best_half = _summary(half_table, response)
        print(response, {f: (round(p_full[f], 4), round(p_half[f], 4), best_full[f],
                             best_half[f]) for f in FACTORS})
        for factor in FACTORS:
            if p_full[factor] < 0.05:
                assert best_half[factor] == best_full[factor], (response, factor)
            if p_half[factor] < 0.05:
                assert p_full[factor] < 0.05, f"{factor} on {response}: only in the subset"
    p_full, _ = _summary(full_table, "pct_oriented")
    p_half, _ = _summary(half_table, "pct_oriented")
    strongest = min(p_full, key=p_full.get)
    assert p_full[strongest] < 0.001, (strongest, p_full)
    assert min(p_half, key=p_half.get) == strongest, (strongest, p_half)
