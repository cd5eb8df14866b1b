"""doe reconstruct --against: the baseline's final model beside the chosen one, and the table
that sets them side by side (in the command's output and in the report)."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stdout
from pathlib import Path

import pytest

from doe.cli import main
from doe.core.study import load_study
from reconstruct import comparison_rows, format_gain, summarize_reconstruction
from reconstruct.against import against_config, baseline_levels, gain_pct

from .conftest import MESH, write_study

# T1 water over the clean floor: both the untreated and the CLAHE images orient all 8.
TURBID = """\
name: against
seed: 3
sets:
  a: {synthetic: {preset: aerial_clean, images: 8, size: 640x480, turbidity: T1, seed: 1}}
factors:
  EN: [OR, CLAHE]
  PYR: [0, 1]
"""


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """(study, chosen folder, baseline folder, printed output): one reconstruction pair."""
    path = write_study(tmp_path_factory.mktemp("against"), TURBID)
    printed = io.StringIO()
    with redirect_stdout(printed):
        code = main(["reconstruct", str(path), "--config", "EN=CLAHE,PYR=0", "--against",
                     "--dense", "cpu", "--mesh", "--trim", str(MESH["trim"]),
                     "--mesh-depth", str(MESH["mesh_depth"])])
    assert code == 0, printed.getvalue()
    study = load_study(path)
    chosen = next(p for p in (study.output / "reconstruction").iterdir() if p.is_dir())
    record = json.loads((chosen / "against.json").read_text())
    return study, chosen, chosen / record["folder"], printed.getvalue()


def test_two_models_in_two_folders(pair):
    _, chosen, baseline, _ = pair
    assert baseline.parent == chosen / "against"
    levels = [json.loads((d / "config.json").read_text())["levels"] for d in (chosen, baseline)]
    assert levels == [{"EN": "CLAHE", "PYR": "0"}, {"EN": "OR", "PYR": "0"}]
    # each folder keeps its own stage records, keyed by its own plan
    keys = [json.loads((d / "stages" / "prepare.json").read_text())["key"]
            for d in (chosen, baseline)]
    assert keys[0] != keys[1]


def test_accuracy_of_each_model_is_measured_on_its_own_cloud(pair):
    _, chosen, baseline, _ = pair
    summaries = [summarize_reconstruction(d) for d in (chosen, baseline)]
    assert all(s["surface_median_mm"] is not None for s in summaries)
    for folder, summary in zip((chosen, baseline), summaries):
        stamp = json.loads((folder / "accuracy.json").read_text())["stamp"]
        # the accuracy's stamp names this folder's dense.ply, by size and time
        dense = folder / "dense.ply"
        assert stamp["dense.ply"] == [dense.stat().st_size, dense.stat().st_mtime_ns]
    assert (chosen / "dense.ply").read_bytes() != (baseline / "dense.ply").read_bytes()
    assert summaries[0]["dense_points"] != summaries[1]["dense_points"]
    assert summaries[0]["surface_median_mm"] != summaries[1]["surface_median_mm"]


def test_report_sets_the_two_side_by_side(pair):
    from analysis.report.final_model import final_model_section

    study, chosen, baseline, _ = pair
    section = final_model_section(study.output)
    found = [b for b in section.blocks if getattr(b, "caption", "").startswith("Confirmation")]
    assert len(found) == 1
    table = found[0]
    rows = {r[0]: r for r in table.rows}
    summaries = [summarize_reconstruction(d) for d in (chosen, baseline)]
    points = rows["dense points"]
    assert points[1:3] == [str(summaries[0]["dense_points"]), str(summaries[1]["dense_points"])]
    median = rows["dense cloud to the true surface: median (mm)"]
    assert float(median[1]) == pytest.approx(summaries[0]["surface_median_mm"], rel=1e-3)
    assert float(median[2]) == pytest.approx(summaries[1]["surface_median_mm"], rel=1e-3)
    assert rows["images oriented"][3].endswith("%")


def test_command_prints_the_comparison(pair):
    *_, baseline, printed = pair
    assert f"Against the baseline EN=OR,PYR=0 ({baseline})" in printed
    header = printed.split("Against the baseline")[1].splitlines()[1].split()
    assert header == ["chosen", "baseline", "gain", "better"]
    assert "mesh faces" in printed and "dense cloud to the true surface: median (mm)" in printed


@pytest.mark.parametrize("against, message", [
    ("EX=OR", "config: unknown factor 'EX'"),
    ("EN=ORR,PYR=0", "config: EN has no level 'ORR'"),
    ("EN=CLAHE,PYR=0", "--against: the chosen configuration is the baseline itself"),
])
def test_bad_against_is_one_line_before_any_work(tmp_path, capsys, against, message):
    path = write_study(tmp_path, TURBID)
    assert main(["reconstruct", str(path), "--config", "EN=CLAHE,PYR=0", "--against", against,
                 "--dense", "cpu"]) == 1
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (load_study(path).output / "reconstruction").exists()


def test_baseline_is_each_factors_first_level(tmp_path):
    study = load_study(write_study(tmp_path, TURBID))
    assert baseline_levels(study) == {"EN": "OR", "PYR": "0"}
    assert against_config(study, "baseline") == against_config(study, "") == \
        {"EN": "OR", "PYR": "0"}
    assert against_config(study, "EN=OR,PYR=1") == "EN=OR,PYR=1"


def test_comparison_rows_gain_and_blocks():
    chosen = {"registered_images": 500, "blocks": [{"images": 384}, {"images": 116}],
              "dense_points": 1000, "surface_median_mm": 2.0}
    baseline = {"registered_images": 200, "dense_points": 1000, "surface_median_mm": 4.0}
    rows = {r[""]: r for r in comparison_rows(chosen, baseline)}
    assert rows["images oriented"]["gain_pct"] == pytest.approx(150.0)
    assert rows["images oriented in block_1"]["baseline"] == 200
    assert rows["images oriented in block_2"]["baseline"] is None
    assert rows["dense points"]["better"] == "equal"
    assert rows["dense cloud to the true surface: median (mm)"]["better"] == "chosen"
    assert "mesh faces" not in rows   # neither model has a mesh
    assert gain_pct(3, 0) is None and gain_pct(None, 2) is None
    assert format_gain(-0.3) == "+0 %" and format_gain(150.0) == "+150 %"
    assert format_gain(None) == ""


def test_a_build_without_a_baseline_drops_the_comparison(pair):
    """Last in this file: it rebuilds the pair's chosen model (every stage found done)."""
    from analysis.report.final_model import final_model_section

    study, chosen, baseline, _ = pair
    assert main(["reconstruct", str(study.file), "--config", "EN=CLAHE,PYR=0", "--dense", "cpu",
                 "--mesh", "--trim", str(MESH["trim"]),
                 "--mesh-depth", str(MESH["mesh_depth"])]) == 0
    assert not (chosen / "against.json").exists() and (baseline / "stages").is_dir()
    section = final_model_section(study.output)
    assert not [b for b in section.blocks if getattr(b, "caption", "").startswith("Confirmation")]
