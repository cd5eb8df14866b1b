"""`space_filling` and `response_surface` designs in the study file: where the continuous
factors' values go, how the categorical factors are crossed or dealt out, the centre's
replicates, `doe design`, and one-line errors naming the key (grid level: nothing runs here)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import doe.design.sequential  # noqa: F401  (registers the cell chooser and the design points)
from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from doe.design.cells import describe_design

BASE = """\
name: placed
seed: 1
sets:
  clean: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, turbidity: T1, seed: 1}}
  sand: {synthetic: {preset: aerial_sand, images: 6, size: 320x240, turbidity: T2, seed: 1}}
factors:
  EN: [OR, HIST]
  CH: [RGB, G]
  SET: [clean, sand]
  PEAK: {range: [0.002, 0.01], sfm: extraction.sift.peak_threshold}
  RATIO: {range: [0.6, 0.9], sfm: matching.sift.max_ratio}
"""
SETS_ONLY = BASE.replace("  EN: [OR, HIST]\n  CH: [RGB, G]\n", "")


def _study(tmp_path, text, name="study.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _coded(study, run, names=("PEAK", "RATIO")):
    return tuple(round(study.factors[n].coded(run.levels[n]), 3) for n in names)


def _by_combo(study, runs, names=("PEAK", "RATIO")):
    groups = {}
    for run in runs:
        combo = tuple(v for k, v in run.levels.items() if k not in names)
        groups.setdefault(combo, set()).add(_coded(study, run, names))
    return groups


def test_latin_hypercube_crossed_with_the_categorical_factors(tmp_path):
    path = _study(tmp_path, BASE + "design: {type: space_filling, runs: 8, method: lhs, "
                                   "seed: 3}\n")
    study = load_study(path)
    runs = expand(study)
    assert len(runs) == 8 * 2 * 2 * 2  # every point with every EN x CH x SET combination
    groups = _by_combo(study, runs)
    assert len(groups) == 8 and len({frozenset(points) for points in groups.values()}) == 1
    for name in ("PEAK", "RATIO"):
        u = (np.array([study.factors[name].coded(level) for level in
                       study.factors[name].level_names]) + 1) / 2
        # a Latin hypercube: exactly one of the 8 values in each eighth of the range
        assert sorted(np.floor(u * 8 - 1e-9).astype(int)) == list(range(8)), name
    run = runs[0]
    assert run.spec.sfm["extraction"]["sift"]["peak_threshold"] == float(run.levels["PEAK"])
    assert run.spec.sfm["matching"]["sift"]["max_ratio"] == float(run.levels["RATIO"])
    again = expand(load_study(_study(tmp_path, path.read_text(), "again.yaml")))
    assert [r.run_id for r in again] == [r.run_id for r in runs]
    other = load_study(_study(tmp_path, path.read_text().replace("seed: 3}", "seed: 4}"),
                              "other.yaml"))
    assert other.design_points != study.design_points


def test_maximin_spreads_the_points_at_least_as_far_as_one_draw(tmp_path):
    one = describe_design(load_study(_study(
        tmp_path, BASE + "design: {type: space_filling, runs: 8, method: lhs, seed: 3}\n")))
    best = describe_design(load_study(_study(
        tmp_path, BASE + "design: {type: space_filling, runs: 8, seed: 3}\n", "m.yaml")))
    assert best.min_distance >= one.min_distance and best.min_distance > 0.1
    assert "Latin hypercube (maximin of 200 seeded draws, seed 3) of 8 points over PEAK, " \
           "RATIO" in best.notes[0]


def test_balanced_deals_the_points_out_over_the_combinations(tmp_path):
    study = load_study(_study(tmp_path, BASE + "design: {type: space_filling, runs: 8, "
                                                 "discrete: balanced}\n"))
    runs = expand(study)
    assert len(runs) == 8 * 2  # each point once per set
    groups = _by_combo(study, runs)
    inner = {}
    for (en, ch, set_name), points in groups.items():
        assert len(points) == 2  # 8 points over the 4 EN x CH combinations
        inner.setdefault(set_name, []).append(points)
    for set_name, parts in inner.items():  # together the combinations hold every point once
        assert len(set().union(*parts)) == 8, set_name
    assert groups[("OR", "RGB", "clean")] == groups[("OR", "RGB", "sand")]  # SET crossed


def test_central_composite_design_over_two_factors_crossed_with_sets(tmp_path):
    study = load_study(_study(tmp_path, SETS_ONLY
                              + "design: {type: response_surface, kind: ccd, center: 4}\n"))
    runs = expand(study)
    a = round(2 ** 0.5, 3)
    ccd = {(-1, -1), (1, -1), (-1, 1), (1, 1), (-a, 0), (a, 0), (0, -a), (0, a), (0, 0)}
    groups = _by_combo(study, runs)
    assert {combo: points for combo, points in groups.items()} == \
        {("clean",): ccd, ("sand",): ccd}
    assert len(runs) == 2 * (8 + 4)  # the centre point runs 4 times in each set
    centre = [r for r in runs if _coded(study, r) == (0, 0)]
    assert len({r.run_id for r in centre}) == 8 and {r.seed for r in centre} == {1, 2, 3, 4}
    assert study.factors["PEAK"].level_names == ["0.000343146", "0.002", "0.006", "0.01",
                                                 "0.0116569"]
    described = describe_design(study)
    assert described.model == "quadratic" and described.n_params == 9  # SET and SET x
    assert described.runs == 24 and described.block == "SET"


def test_box_behnken_face_centred_and_other_alpha(tmp_path):
    three = SETS_ONLY + \
        "  EDGE: {range: [5, 15], sfm: extraction.sift.edge_threshold}\n"
    bbd = load_study(_study(tmp_path, three + "design: {type: response_surface, kind: bbd}\n"))
    runs = expand(bbd)
    points = {_coded(bbd, r, ("PEAK", "RATIO", "EDGE")) for r in runs}
    edges = {p for p in points if p != (0, 0, 0)}
    assert len(edges) == 12 and all(sorted(map(abs, p)) == [0, 1, 1] for p in edges)
    assert len(runs) == 2 * (12 + 3)  # three centre runs by default
    face = load_study(_study(tmp_path, BASE + "design: {type: response_surface, alpha: face}\n",
                             "face.yaml"))
    assert face.factors["PEAK"].level_names == ["0.002", "0.006", "0.01"]
    wide = load_study(_study(tmp_path, BASE + "design: {type: response_surface, alpha: 2}\n",
                             "wide.yaml"))
    assert wide.factors["RATIO"].level_names == ["0.45", "0.6", "0.75", "0.9", "1.05"]


def test_a_method_parameter_moves_the_other_methods_points_to_its_pinned_value(tmp_path):
    text = BASE.replace("EN: [OR, HIST]", "EN: [OR, ACE]").replace(
        "RATIO: {range: [0.6, 0.9], sfm: matching.sift.max_ratio}",
        "ALPHA: {range: [2, 12], applies_to: {EN: ACE, param: alpha}}")
    study = load_study(_study(tmp_path, text + "design: {type: response_surface, alpha: face, "
                                               "center: 2}\n"))
    runs = expand(study)
    ace = {_coded(study, r, ("PEAK", "ALPHA")) for r in runs if r.levels["EN"] == "ACE"}
    other = {_coded(study, r, ("PEAK", "ALPHA")) for r in runs if r.levels["EN"] == "OR"}
    assert len(ace) == 9 and other == {(-1, 0), (0, 0), (1, 0)}  # ALPHA acts on ACE only
    assert len({r.run_id for r in runs}) == len(runs)
    assert any("moved to the nearest cell" in note for note in describe_design(study).notes)


def test_doe_design_prints_the_placement(tmp_path, capsys):
    path = _study(tmp_path, SETS_ONLY
                  + "design: {type: response_surface, center: 3}\n")
    assert main(["design", str(path), "--effect", "10", "--sigma", "8"]) == 0
    out = capsys.readouterr().out
    assert "Design response_surface: 18 of 50 cells (22 of 54 runs" in out
    assert "Model 'quadratic': 9 parameters" in out
    assert "Central composite design over PEAK, RATIO: 4 factorial points, 4 axial points at " \
           "±1.414 (rotatable) and the centre, run 3 times." in out
    assert "The axial points lie outside the ranges: PEAK 0.000343146 and 0.0116569" in out
    assert "Smallest distance between design points: 0.541" in out
    assert "  PEAK: " in out and "(0.002 vs 0.01, linear; F(1, 13))" in out


ERRORS = [
    (BASE, "design: {type: space_filling, method: lhs}",
     "design: a space_filling design needs `runs`, its number of points"),
    (BASE, "design: {type: space_filling, runs: 1}",
     "design.runs: a Latin hypercube needs n >= 2 points and k >= 1 factors, got 1, 2"),
    (BASE, "design: {type: space_filling, runs: 3, discrete: balanced}",
     "design.runs: 3 points cannot be dealt out over the 4 combinations of the categorical "
     "factors; `discrete: balanced` needs runs >= 4"),
    (BASE, "design: {type: space_filling, runs: 4, keep: [{EN: OR}]}",
     "design.keep: `keep` belongs to optimal designs; a space_filling design places its own "
     "points"),
    (BASE, "design: {type: response_surface, kind: bbd}",
     "design.kind: Box-Behnken designs are tabulated here for 3 to 7 factors, got 2"),
    (BASE, "design: {type: response_surface, kind: bbd, alpha: face}",
     "design.alpha: a Box-Behnken design has no axial points, so no alpha"),
    (BASE, "design: {type: response_surface, alpha: -1.5}",
     "design.alpha: alpha is the axial distance in coded units, a number > 0 (or rotatable, "
     "face), got -1.5"),
    (BASE.replace("RATIO: {range: [0.6, 0.9]", "RATIO: {range: [0.9, 0.6]"),
     "design: {type: response_surface}",
     "factors.RATIO.range: a range needs low < high, got [0.9, 0.6]"),
    (BASE.replace("RATIO: {range:", "RATIO: {steps: 5, range:"),
     "design: {type: response_surface}",
     "factors.RATIO.steps: the response_surface design chooses the values of RATIO; `steps` "
     "belongs to full and optimal designs"),
    (BASE.replace("  PEAK: {range: [0.002, 0.01], sfm: extraction.sift.peak_threshold}\n", "")
     .replace("  RATIO: {range: [0.6, 0.9], sfm: matching.sift.max_ratio}\n", ""),
     "design: {type: response_surface}",
     "design.type: a response_surface design places continuous factors (`range: [low, high]`);"
     " this study has none"),
]


@pytest.mark.parametrize("base, extra, message", ERRORS)
def test_placed_design_errors_name_the_key(tmp_path, capsys, base, extra, message):
    path = _study(tmp_path, base + extra + "\n")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"Error: {path}:") and err.endswith(message) and "\n" not in err


def test_full_and_optimal_designs_keep_their_levels_and_ids(tmp_path):
    """The continuous levels of other designs are still `steps` equally spaced values."""
    study = load_study(_study(tmp_path, BASE))
    assert study.factors["PEAK"].level_names == ["0.002", "0.006", "0.01"]
    assert study.design_points == []
    cells = {tuple(r.levels.values()) for r in expand(study)}
    assert cells == set(itertools.product(["OR", "HIST"], ["RGB", "G"], ["clean", "sand"],
                                          ["0.002", "0.006", "0.01"], ["0.6", "0.75", "0.9"]))
