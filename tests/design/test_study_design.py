"""The `design:` section wired into the study: which cells run, their ids, errors naming the key,
`doe design` and `doe augment` (grid level: no run is executed here)."""

from __future__ import annotations

import itertools
import json

import pytest

import doe.design.sequential  # noqa: F401  (registers the cell chooser, as the CLI and runner do)
from doe.cli import main
from doe.core.grid import expand, iter_cells
from doe.core.study import load_study
from doe.design.cells import augment_cells, describe_design

BASE = """\
name: d
seed: 1
sets:
  clean: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, turbidity: T1, seed: 1}}
  sand: {synthetic: {preset: aerial_sand, images: 6, size: 320x240, turbidity: T2, seed: 1}}
factors:
  EN: [OR, ACE, HIST, PCA]
  PYR: [1, 2]
  CH: [RGB, G]
  SET: [clean, sand]
  PEAK: {range: [0.002, 0.01], sfm: extraction.sift.peak_threshold}
  ALPHA: {range: [2, 12], applies_to: {EN: ACE, param: alpha}}
constraints:
  - {when: {EN: PCA}, then: {CH: [RGB]}}
"""
TWO_LEVEL = """\
name: f
sets:
  s1: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, seed: 1}}
  s2: {synthetic: {preset: aerial_sand, images: 6, size: 320x240, seed: 1}}
factors:
  EN: [OR, ACE]
  PYR: [1, 2]
  CH: [RGB, G]
  SET: [s1, s2]
"""


def _study(tmp_path, text, name="study.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _ids(runs):
    return {tuple(run.levels.items()): run.run_id for run in runs}


def test_optimal_design_is_a_balanced_deterministic_subset_with_the_grids_ids(tmp_path):
    full = _ids(expand(load_study(_study(tmp_path, BASE, "full.yaml"))))
    text = BASE + "design: {type: optimal, runs: 30, model: linear, keep: [{EN: OR, PYR: 1, CH: RGB}]}\n"
    first = expand(load_study(_study(tmp_path, text)))
    again = expand(load_study(_study(tmp_path, text, "again.yaml")))
    assert len(first) == 30 and _ids(first) == _ids(again)
    assert all(full[key] == run_id for key, run_id in _ids(first).items())  # same ids as the grid
    by_set = {}
    for run in first:
        inner = tuple((k, v) for k, v in run.levels.items() if k != "SET")
        by_set.setdefault(run.levels["SET"], set()).add(inner)
    assert by_set["clean"] == by_set["sand"] and len(by_set["clean"]) == 15  # same cells per set
    assert any(r.levels["EN"] == "OR" and r.levels["PYR"] == "1" and r.levels["CH"] == "RGB"
               for r in first)
    # ALPHA acts on ACE only: other methods run at its centre, so no two runs share an id
    assert all(r.levels["ALPHA"] == "7" for r in first if r.levels["EN"] != "ACE")
    assert len({r.run_id for r in first}) == 30


def test_continuous_levels_reach_the_run_spec(tmp_path):
    runs = expand(load_study(_study(tmp_path, BASE)))
    ace = next(r for r in runs if r.levels["EN"] == "ACE" and r.levels["ALPHA"] == "12")
    assert ace.spec.method.params["alpha"] == 12.0
    other = next(r for r in runs if r.levels["EN"] == "OR" and r.levels["PEAK"] == "0.006")
    assert other.spec.sfm["extraction"]["sift"]["peak_threshold"] == 0.006
    assert "alpha" not in other.spec.method.params or other.spec.method.params == \
        next(r for r in runs if r.levels["EN"] == "OR").spec.method.params


def test_explicit_full_design_changes_no_run(tmp_path):
    plain = expand(load_study(_study(tmp_path, BASE, "a.yaml")))
    full = expand(load_study(_study(tmp_path, BASE + "design: {type: full}\n", "b.yaml")))
    assert [r.run_id for r in plain] == [r.run_id for r in full]


@pytest.mark.parametrize("design", ["{type: fractional, generators: {SET: EN*PYR*CH}}",
                                    "{type: fractional, resolution: IV}"])
def test_half_fraction_keeps_the_runs_of_its_defining_relation(tmp_path, design):
    study = load_study(_study(tmp_path, TWO_LEVEL + f"design: {design}\n"))
    runs = expand(study)
    assert len(runs) == 8
    signs = {name: dict(zip(f.level_names, (-1, 1))) for name, f in study.factors.items()}
    products = {sign for sign in (
        signs["EN"][r.levels["EN"]] * signs["PYR"][r.levels["PYR"]] * signs["CH"][r.levels["CH"]]
        * signs["SET"][r.levels["SET"]] for r in runs)}
    assert len(products) == 1  # I = ±EN*PYR*CH*SET holds in every run
    described = describe_design(study)
    assert described.fraction.resolution == 4
    assert described.fraction.word_length_pattern == (0, 0, 0, 1)


def test_doe_design_prints_size_efficiencies_aliases_and_power(tmp_path, capsys):
    path = _study(tmp_path, TWO_LEVEL + "design: {type: fractional, generators: {SET: EN*PYR}}\n")
    assert main(["design", str(path), "--effect", "10", "--sigma", "8"]) == 0
    out = capsys.readouterr().out
    assert "Design fractional: 8 of 16 cells" in out
    assert "Defining relation: I = EN*PYR*SET" in out
    assert "Resolution: III; word-length pattern (A1..A4): 0 0 1 0" in out
    assert "  EN = PYR*SET" in out and "  PYR = EN*SET" in out
    # a half fraction for a linear model is orthogonal: efficiency 1 against the full grid
    assert "Efficiencies vs the full grid: D 1.000, A 1.000, G 1.000" in out
    assert "  EN: " in out and "(OR vs ACE; F(1, 3))" in out


FIVE_TWO_LEVEL = TWO_LEVEL + """\
  RATIO:
    levels: {strict: {sfm: {matching: {sift: {max_ratio: 0.7}}}},
             loose: {sfm: {matching: {sift: {max_ratio: 0.9}}}}}
"""


def test_doe_design_prints_the_resolution_in_roman_numerals(tmp_path, capsys):
    path = _study(tmp_path, FIVE_TWO_LEVEL + "design: {type: fractional, resolution: V}\n")
    assert main(["design", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Resolution: V; word-length pattern (A1..A5): 0 0 0 0 1" in out
    assert "Resolution: 5" not in out


def test_doe_design_json_describes_what_the_text_shows(tmp_path, capsys):
    path = _study(tmp_path, TWO_LEVEL + "design: {type: fractional, generators: {SET: EN*PYR}}\n")
    assert main(["design", str(path), "--effect", "10", "--sigma", "8", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["type"] == "fractional"
    assert (data["n_cells"], data["n_candidates"], data["n_runs"], data["n_runs_full"]) == \
        (8, 16, 8, 16)
    assert data["percent_of_full"] == 50.0 and data["block"] is None
    assert data["model"] == "linear" and data["n_params"] == 5
    assert data["efficiencies"] == pytest.approx({"D": 1.0, "A": 1.0, "G": 1.0})
    assert data["min_distance"] is None and data["notes"] == []
    assert data["generators"] == ["SET=EN*PYR"]
    assert data["defining_relation"] == "I = EN*PYR*SET"
    assert data["resolution"] == 3 and data["resolution_roman"] == "III"
    assert data["word_length_pattern"] == [0, 0, 1, 0]
    assert ["EN", "PYR*SET"] in data["alias_chains"] and ["PYR", "EN*SET"] in data["alias_chains"]
    power = data["power"]
    assert (power["effect"], power["sigma"], power["alpha"]) == (10.0, 8.0, 0.05)
    en = next(row for row in power["factors"] if row["factor"] == "EN")
    assert en["levels"] == "OR vs ACE" and (en["df_num"], en["df_den"]) == (1, 3)
    assert 0 < en["power"] < 1 and en["error"] is None
    assert len(data["cells"]) == 8
    assert data["cells"][0] == {"EN": "OR", "PYR": "1", "CH": "RGB", "SET": "s2", "runs": 1}


def test_doe_design_json_gives_null_for_what_a_design_lacks(tmp_path, capsys):
    path = _study(tmp_path, BASE + "design: {type: optimal, runs: 30, model: linear}\n")
    assert main(["design", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["type"] == "optimal" and data["n_cells"] == 30 and data["block"] == "SET"
    for key in ("generators", "defining_relation", "resolution", "resolution_roman",
                "word_length_pattern", "alias_chains", "power", "min_distance"):
        assert data[key] is None, key


def test_roman_numerals_of_resolutions():
    from doe.cli.design import roman
    assert [roman(n) for n in (2, 3, 4, 5, 6, 7, 8, 9, 12)] == \
        ["II", "III", "IV", "V", "VI", "VII", "VIII", "IX", "XII"]
    assert roman(None) is None


def test_augment_adds_only_new_cells_and_touches_no_other_line(tmp_path):
    text = BASE + "# a comment that must survive\ndesign: {type: optimal, runs: 20, model: linear}\n"
    path = _study(tmp_path, text)
    before = expand(load_study(path))
    assert main(["augment", str(path), "--runs", "6"]) == 0
    after_text = path.read_text()
    assert after_text.startswith(text) and after_text.count("\n  - {EN: ") == 6
    after = expand(load_study(path))
    assert _ids(before).items() <= _ids(after).items() and len(after) == 26
    assert main(["augment", str(path), "--runs", "2"]) == 0  # extends the same list
    again = expand(load_study(path))
    assert _ids(after).items() <= _ids(again).items() and len(again) == 28
    assert path.read_text().startswith(text)


def test_augment_picks_cells_that_raise_the_determinant(tmp_path):
    path = _study(tmp_path, BASE + "design: {type: optimal, runs: 20, model: linear}\n")
    study = load_study(path)
    added = augment_cells(study, 6)
    current = {tuple(r.levels.items()) for r in expand(study)}
    assert len(added) == 6 and not current & {tuple(c.items()) for c in added}
    assert {tuple(c.items()) for c in added} <= {tuple(c.items()) for c in iter_cells(study)}


def test_augment_can_be_restricted_to_some_levels(tmp_path):
    """A sequential design's round adds cells only at the levels still undecided: `among`."""
    path = _study(tmp_path, BASE + "design: {type: optimal, runs: 20, model: linear}\n")
    study = load_study(path)
    undecided = {"ACE", "HIST"}
    added = augment_cells(study, 6, among=lambda cell: cell["EN"] in undecided)
    assert len(added) == 6 and {cell["EN"] for cell in added} <= undecided
    assert {cell["SET"] for cell in added} == {"clean", "sand"}  # whole blocks, as without it
    with pytest.raises(ValueError, match="left at the levels asked for"):
        augment_cells(study, 6, among=lambda cell: False)


def test_foldover_of_a_resolution_three_fraction(tmp_path):
    path = _study(tmp_path, TWO_LEVEL + "design: {type: fractional, generators: {SET: EN*PYR}}\n")
    assert main(["augment", str(path), "--foldover"]) == 0
    runs = expand(load_study(path))
    assert len(runs) == 16  # the foldover of this half fraction is the other half


ERRORS = [
    ("design: {type: optimal, runs: 5, model: linear}",
     "design.runs: a budget of 5 runs is smaller than the 9 parameters of the model 'linear'"),
    ("design: {type: optimal, runs: 200, model: linear}",
     "design.runs: the constraints leave 132 candidate cells, fewer than the 200 runs asked for"),
    ("design: {type: optimal, model: linear}",
     "design: an optimal design needs `runs`, its run budget"),
]
ERRORS_TWO_LEVEL = [
    ("design: {type: fractional, generators: {SETT: EN*PYR}}",
     "design.generators.SETT: unknown factor 'SETT' (did you mean 'SET'?) (factors: EN, PYR, "
     "CH, SET)"),
    ("design: {type: fractional, generators: {SET: EN*PRY}}",
     "design.generators.SET: unknown factor 'PRY' (did you mean 'PYR'?) (factors: EN, PYR, "
     "CH, SET)"),
]


@pytest.mark.parametrize("extra, message", ERRORS)
def test_design_errors_name_the_key(tmp_path, capsys, extra, message):
    path = _study(tmp_path, BASE + extra + "\n")
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.strip() == f"Error: {path}:15: {message}"


@pytest.mark.parametrize("extra, message", ERRORS_TWO_LEVEL)
def test_fraction_errors_name_the_key(tmp_path, capsys, extra, message):
    path = _study(tmp_path, TWO_LEVEL + extra + "\n")
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.strip() == f"Error: {path}:10: {message}"


@pytest.mark.parametrize("old, new, message", [
    ("range: [2, 12]", "range: [12, 2]", "12: factors.ALPHA.range: a range needs low < high, "
                                         "got [12, 2]"),
    ("PEAK: {range", "PEAK: {role: PYR, range",
     "11: factors.PEAK.role: a continuous factor (range) has role other, not the categorical "
     "role PYR"),
    ("{EN: ACE, param: alpha}", "{EN: ACEE, param: alpha}",
     "12: factors.ALPHA.applies_to.EN: EN has no level 'ACEE' (did you mean 'ACE'?) (levels: "
     "OR, ACE, HIST, PCA)"),
])
def test_continuous_factor_errors_name_the_key(tmp_path, capsys, old, new, message):
    path = _study(tmp_path, BASE.replace(old, new))
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.strip() == f"Error: {path}:{message}"


def test_fraction_of_a_three_level_factor_is_refused(tmp_path, capsys):
    path = _study(tmp_path, TWO_LEVEL.replace("EN: [OR, ACE]", "EN: [OR, ACE, HIST]")
                  + "design: {type: fractional, resolution: III}\n")
    assert main(["validate", str(path)]) == 2
    assert "factors.EN: a fractional design needs two-level factors; EN has 3 levels" in \
        capsys.readouterr().err


def test_every_cell_of_a_full_factorial_is_a_candidate(tmp_path):
    study = load_study(_study(tmp_path, TWO_LEVEL))
    cells = [tuple(c.values()) for c in iter_cells(study)]
    assert cells == list(itertools.product(["OR", "ACE"], ["1", "2"], ["RGB", "G"], ["s1", "s2"]))


def test_the_bundled_screening_study_runs_at_most_a_quarter_of_its_grid():
    from tests.conftest import REPO

    study = load_study(REPO / "studies" / "screening.yaml")
    described = describe_design(study)
    assert len(study.factors) == 7 and len(described.candidates) == 176
    assert 4 * len(described.cells) <= len(described.candidates)
    assert described.block == "SET" and described.efficiencies.D > 0.9


def test_augment_adds_whole_blocks_so_the_sets_stay_balanced(tmp_path, capsys):
    path = _study(tmp_path, BASE + "design: {type: optimal, runs: 20, model: linear}\n")
    before = expand(load_study(path))
    assert main(["augment", str(path), "--runs", "7"]) == 0  # 7 // 2 sets = 3 cells per set
    after = expand(load_study(path))
    added = [r for r in after if r.run_id not in {b.run_id for b in before}]
    assert len(added) == 6
    by_set = {}
    for run in after:
        inner = tuple((k, v) for k, v in run.levels.items() if k != "SET")
        by_set.setdefault(run.levels["SET"], set()).add(inner)
    assert by_set["clean"] == by_set["sand"] and len(by_set["clean"]) == 13
    assert main(["augment", str(path), "--runs", "1"]) == 1
    assert capsys.readouterr().err.strip() == ("Error: doe augment: cells are added to all 2 "
                                                "SET blocks at once, so --runs needs at least 2")
