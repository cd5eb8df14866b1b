"""A response-surface study end to end: a face-centred central composite design over two SfM
options (SIFT's peak threshold, the matcher's ratio test) on one small generated image set, run
through real pycolmap (11 runs: the centre three times, each with its own seed), then the
report's "Response surface" section (coefficients with standard errors, lack of fit against
the centre runs' pure error, the stationary point and its kind, a contour plot with the runs)
and the surface's optimum beside the best grid cell. Crossing with image sets (blocks) is
checked at grid level in test_placed_designs.py and, for the fit, against rsm's blocked
ChemReact output in test_surface_fit.py: one set keeps this test short.
"""

from __future__ import annotations

import numpy as np
import pytest

import doe.design.sequential  # noqa: F401  (registers the cell chooser and the design points)
from analysis.report.document import Figure, Paragraph, Table
from analysis.report.best import choose
from analysis.report.inputs import from_study
from analysis.report.surface import contour, surface_choice, surface_rows, surface_section
from analysis.rsm import fit_surface
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import study_table
from runners.study_runner import run_study

STUDY = """\
name: surface
seed: 5
sets:
  a: {synthetic: {preset: aerial_clean, images: 4, size: 320x240, turbidity: clear, seed: 1}}
factors:
  PEAK: {range: [0.002, 0.02], sfm: extraction.sift.peak_threshold}
  RATIO: {range: [0.75, 0.95], sfm: matching.sift.max_ratio}
design: {type: response_surface, kind: ccd, alpha: face, center: 3}
analyses:
  - {name: main, model: linear, responses: [num_points3D, pct_matched]}
"""
RANGES = {"PEAK": (0.002, 0.02), "RATIO": (0.75, 0.95)}
POINTS = {(p, r) for p in (0.002, 0.011, 0.02) for r in (0.75, 0.85, 0.95)}


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    root = tmp_path_factory.mktemp("surface")
    (root / "study.yaml").write_text(STUDY)
    study = load_study(root / "study.yaml")
    run_study(study, jobs=1)
    return study, study_table(study, expand(study))


def test_the_design_runs_the_face_centred_ccd(ran):
    study, table = ran
    assert len(table) == 8 + 3 and (table["status"] == "ok").all()
    assert {(float(p), float(r)) for p, r in zip(table["PEAK"], table["RATIO"])} == POINTS
    centre = table[(table["PEAK"] == "0.011") & (table["RATIO"] == "0.85")]
    assert len(centre) == 3 and centre["run_id"].nunique() == 3  # three seeds
    assert sorted(centre["seed"]) == [5, 6, 7]


def test_the_report_fits_and_draws_the_surface(ran):
    study, table = ran
    report = from_study(study, table)
    section = surface_section(report)
    texts = [b.text for b in section.blocks if isinstance(b, Paragraph)]
    coefficients = [b for b in section.blocks if isinstance(b, Table)]
    assert coefficients and coefficients[0].columns[:3] == ["term", "estimate", "se"]
    terms = [row[0] for row in coefficients[0].rows]
    assert terms == ["1", "PEAK", "RATIO", "PEAK*RATIO", "PEAK^2", "RATIO^2"]
    se = [float(row[2]) for row in coefficients[0].rows]
    assert all(np.isfinite(se)) and all(value > 0 for value in se)
    assert any(t.startswith("Lack of fit: SS") and "on 3 df against pure error" in t and
               "on 2 df" in t for t in texts)  # 9 points - 6 terms; 3 - 1 centre runs
    assert any(t.startswith("Stationary point: PEAK = ") and
               any(kind in t for kind in (", a maximum;", ", a minimum;", ", a saddle;"))
               for t in texts)
    assert any(isinstance(b, Figure) and b.png.startswith(b"\x89PNG") for b in section.blocks)


def test_the_fit_matches_least_squares_and_the_contour_shows_the_runs(ran):
    study, table = ran
    rows = surface_rows(from_study(study, table))
    fit = fit_surface(rows, "num_points3D", RANGES)
    # the same quadratic by numpy least squares on hand-made coded columns
    x = (rows["PEAK"].astype(float).to_numpy() - 0.011) / 0.009
    z = (rows["RATIO"].astype(float).to_numpy() - 0.85) / 0.1
    X = np.column_stack([np.ones_like(x), x, z, x * z, x ** 2, z ** 2])
    beta = np.linalg.lstsq(X, rows["num_points3D"].astype(float).to_numpy(), rcond=None)[0]
    assert np.allclose(fit.coefficients["estimate"].to_numpy(), beta, rtol=1e-8, atol=1e-8)
    figure = contour(fit, "PEAK", "RATIO", RANGES, rows)
    dots = figure.axes[0].collections[-1].get_offsets()
    assert {(round(a, 6), round(b, 6)) for a, b in dots} == POINTS


def test_the_best_configuration_reports_the_surface_optimum_beside_the_best_cell(ran):
    study, table = ran
    report = from_study(study, table)
    best, _ = choose(report, surface_rows(report))
    assert best.configuration is not None and set(best.configuration) == {"PEAK", "RATIO"}
    [paragraph] = surface_choice(report, best)
    text = paragraph.text
    assert text.startswith("Continuous factors: the quadratic of the runs' overall desirability")
    peak = float(text.split("PEAK = ")[1].split(",")[0])
    ratio = float(text.split("RATIO = ")[1].split(" ")[0])
    assert 0.002 <= peak <= 0.02 and 0.75 <= ratio <= 0.95  # within the ranges
    assert f"the best grid cell has PEAK = {best.best_cell['PEAK']}, RATIO = " in text
