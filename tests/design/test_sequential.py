"""Sequential designs at grid level: the start, `doe design`, errors naming the key, the round
logic replayed on generated results (no SfM run here; the real runner's resume is in
tests/runners/test_sequential_resume.py), and the width of comparisons against the full grid."""

from __future__ import annotations

import html
import json
from collections import Counter

import numpy as np
import pytest

import doe.design.sequential  # noqa: F401  (registers the cell chooser)
from analysis.report import write_report
from analysis.report.inputs import from_study
from doe.cli import main
from doe.cli.sequential import run_rounds, stop_selection
from doe.core.grid import design_cells, expand, iter_cells
from doe.core.study import load_study
from doe.design.cells import comparison_widths, describe_design
from doe.design.contrasts import width_ratio
from doe.design.sequential import read_record, read_rounds
from tests.report.study_results import results_for

STUDY = """\
name: seq
seed: 1
sets:
  clean: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, turbidity: T1, seed: 1}}
  sand: {synthetic: {preset: aerial_sand, images: 6, size: 320x240, turbidity: T2, seed: 1}}
  murky: {synthetic: {preset: aerial_sand, images: 6, size: 320x240, turbidity: T3, seed: 2}}
factors:
  EN: [OR, ACE, HIST, PCA]
  PYR: [1, 2, 3]
  CH: [RGB, G, R]
  SET: [clean, sand, murky]
constraints:
  - {when: {EN: PCA}, then: {CH: [RGB]}}
analyses:
  - {name: main, exclude: {EN: [PCA]}, where: {SET: [clean, sand]}, factors: [EN, PYR, CH, SET],
     model: linear}
selection: {analysis: main, cost: wall_time_s}
"""
SEQUENTIAL = "design: {type: sequential, start: {type: optimal, runs: 16}, step: 4}\n"


def _study(tmp_path, design=SEQUENTIAL, text=STUDY):
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "seq.yaml"
    path.write_text(text + design)
    return path


def test_the_start_is_drawn_only_from_the_cells_the_selection_reads(tmp_path):
    study = load_study(_study(tmp_path), check_images=False)
    cells = design_cells(study)
    assert len(cells) == 16
    assert all(c["EN"] != "PCA" and c["SET"] in ("clean", "sand") for c in cells)
    inner = Counter(tuple(v for f, v in c.items() if f != "SET") for c in cells)
    assert set(inner.values()) == {2}  # the same 8 cells in each of the two sets read


def test_doe_design_prints_the_start_the_step_and_the_budget(tmp_path, capsys):
    assert main(["design", str(_study(tmp_path))]) == 0
    out = capsys.readouterr().out
    assert "Design sequential: 16 of 54 cells" in out  # EN without PCA x PYR x CH x 2 sets
    assert "round 0 is an optimal design (16 runs)" in out
    assert "adds 4 runs" in out and "budget 54 runs" in out and "No round has run yet" in out


@pytest.mark.parametrize("design, key, message", [
    ("design: {type: sequential, start: {type: optimal, runs: 16}, step: 0}\n",
     "design.step", "greater than or equal to 1"),
    ("design: {type: sequential, start: {type: optimal, runs: 16}, step: 4, budget: 10}\n",
     "design.budget", "below the starting design's 16"),
    ("design: {type: sequential, start: {type: optimal, runs: 16}, step: 4, "
     "stop: {responses: [pct_orientd]}}\n", "design.stop.responses[0]", "'pct_orientd' is not"),
    ("design: {type: sequential, step: 4}\n", "design", "needs `start`"),
    ("design: {type: sequential, start: {type: optimal, runs: 16}}\n", "design",
     "needs `step`"),
    ("design: {type: sequential, start: {type: space_filling, runs: 4}, step: 4}\n",
     "design.start.type", "full, fractional or optimal"),
    ("design: {type: sequential, start: {type: optimal}, step: 4}\n", "design.start",
     "needs `runs`"),
])
def test_bad_sequential_designs_are_one_line_naming_the_key(tmp_path, capsys, design, key,
                                                           message):
    assert main(["design", str(_study(tmp_path, design))]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"{key}:" in err and message in err


def test_augment_refuses_a_sequential_design_and_leaves_the_file(tmp_path, capsys):
    path = _study(tmp_path)
    before = path.read_text()
    assert main(["augment", str(path), "--runs", "4"]) != 0
    assert "sequential design" in capsys.readouterr().err
    assert path.read_text() == before


def _replay(study, table):
    by_id = table.set_index("run_id")
    made = []

    def look_up(current):
        ids = [run.run_id for run in expand(current)]
        made.append(ids)
        return by_id.loc[ids].reset_index()
    rounds, reason = run_rounds(study, look_up)
    return rounds, reason, made


def test_rounds_add_new_tied_cells_until_the_rule_stops_them(tmp_path):
    study = load_study(_study(tmp_path), check_images=False)
    table = results_for(load_study(_study(tmp_path, "design: {type: full}\n"),
                                   check_images=False))
    rounds, reason, made = _replay(study, table)
    assert reason in ("settled", "budget", "exhausted") and len(rounds) >= 2
    scope = [c for c in iter_cells(study) if c["EN"] != "PCA" and c["SET"] != "murky"]
    seen = {tuple(c.items()) for c in rounds[0].added}
    for before, r in zip(rounds, rounds[1:]):
        keys = {tuple(c.items()) for c in r.added}
        assert not keys & seen and len(keys) == len(r.added)  # no cell is chosen twice
        assert all(c in scope for c in r.added)

        def open_(cell):
            return all(cell[f] in levels for f, levels in before.ties.items())
        left = [c for c in scope if tuple(c.items()) not in seen and open_(c)]
        # focus "tied": the still-open cells first, as many as the step or as are left
        assert sum(open_(c) for c in r.added) == min(len(r.added), len(left))
        seen |= keys
        assert r.runs == before.runs + len(r.added)
    assert all(len(ids) == len(set(ids)) for ids in made)
    assert rounds[-1].runs <= 54
    if reason == "settled":
        assert len({r.answer() for r in rounds[-3:]}) == 1
    recorded, stopped = read_record(study)
    assert stopped == reason and [r.answer() for r in recorded] == [r.answer() for r in rounds]
    # a second run finds the sequence stopped: it adds nothing and chooses nothing again
    again, reason_again, _ = _replay(study, table)
    assert reason_again == reason and len(again) == len(rounds)


def test_the_report_shows_the_path_and_what_the_answer_cost(tmp_path):
    study = load_study(_study(tmp_path), check_images=False)
    table = results_for(load_study(_study(tmp_path, "design: {type: full}\n"),
                                   check_images=False))
    rounds, reason, made = _replay(study, table)
    rows = table.set_index("run_id").loc[made[-1]].reset_index()
    written = write_report(from_study(study, rows), tmp_path / "report", formats=("html",))
    page = html.unescape(written["html"].read_text())
    assert 'id="sequence"' in page and f"{len(rounds)} rounds, {rounds[-1].runs} runs" in page
    assert f"This answer cost {rounds[-1].runs} runs" in page and "full grid's 90" in page


def test_a_record_naming_a_cell_the_study_no_longer_has_is_one_clear_error(tmp_path, capsys):
    path = _study(tmp_path)
    study = load_study(path, check_images=False)
    study.output.mkdir(parents=True)
    (study.output / "sequential.json").write_text(json.dumps({"rounds": [
        {"index": 0, "added": [], "runs": 16},
        {"index": 1, "added": [{"EN": "CLAHE", "PYR": "1", "CH": "G", "SET": "clean"}],
         "runs": 17}]}))
    assert main(["design", str(path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "sequential.json: round 1 holds the cell EN=CLAHE" in err and "Traceback" not in err
    assert read_rounds(study)[1].index == 1


def test_an_orthogonal_half_fraction_widens_comparisons_by_root_two():
    """A two-level main effect from an orthogonal design of N runs has variance 4 sigma^2 / N
    (Montgomery, Design and Analysis of Experiments, 8th ed., eq. 6.7): half the runs of a
    2^3 grid, sqrt(2) times the interval width."""
    grid = np.array([[1, a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    half = grid[grid[:, 1] * grid[:, 2] * grid[:, 3] == 1]  # I = ABC
    contrast = np.array([[0, 2.0, 0, 0]])  # A high minus A low
    assert width_ratio(half, grid, contrast) == pytest.approx(np.sqrt(2))
    assert width_ratio(grid, grid, contrast) == pytest.approx(1.0)


def test_comparison_widths_of_a_study_design(tmp_path):
    optimal = "design: {type: optimal, runs: 27, model: linear}\n"
    study = load_study(_study(tmp_path, optimal), check_images=False)
    widths = comparison_widths(study, describe_design(study))
    assert set(widths) == {"EN", "PYR", "CH", "SET"}
    assert all(w > 1.25 for w in widths.values())  # 27 of 90 runs
    full = load_study(_study(tmp_path, "design: {type: full}\n"), check_images=False)
    assert all(w == pytest.approx(1.0) for w in
               comparison_widths(full, describe_design(full)).values())


def test_doe_design_prints_how_much_wider_a_fixed_designs_comparisons_are(tmp_path, capsys):
    optimal = "design: {type: optimal, runs: 27, model: linear}\n"
    assert main(["design", str(_study(tmp_path, optimal)), "--json"]) == 0
    widths = json.loads(capsys.readouterr().out)["comparison_widths"]
    assert set(widths) == {"EN", "PYR", "CH", "SET"} and min(widths.values()) > 1.25
    assert main(["design", str(_study(tmp_path, optimal))]) == 0
    assert f"EN x{widths['EN']:.2f}" in capsys.readouterr().out


def test_the_stop_rule_decides_on_its_own_alpha_and_responses(tmp_path):
    design = ("design: {type: sequential, start: {type: optimal, runs: 16}, step: 4, "
              "stop: {alpha: 0.2, responses: [pct_oriented]}}\n")
    study = load_study(_study(tmp_path, design), check_images=False)
    selection = stop_selection(study)
    assert selection.alpha == 0.2 and list(selection.goals) == ["pct_oriented"]
    assert study.spec.selection.alpha == 0.05 and len(study.spec.selection.goals) == 4


def test_doe_status_says_where_the_sequence_stands(tmp_path, capsys):
    path = _study(tmp_path)
    study = load_study(path, check_images=False)
    assert main(["status", str(path)]) == 0
    assert "Sequential design: no round has run yet." in capsys.readouterr().out
    table = results_for(load_study(_study(tmp_path / "full", "design: {type: full}\n"),
                                   check_images=False))
    rounds, reason, _ = _replay(study, table)
    assert main(["status", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"Sequential design: {len(rounds)} rounds, {rounds[-1].runs} runs" in out
    assert "stopped:" in out
