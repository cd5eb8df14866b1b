"""`doe run` with real pycolmap on tiny synthetic sets."""

from __future__ import annotations

import math
from dataclasses import replace

import pandas as pd
import pytest

from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import read_results, study_table
from runners.study_runner import run_study


def _table(path):
    study = load_study(path)
    return study_table(study, expand(study))


def test_metrics_are_internally_consistent_and_a_rerun_does_nothing(tiny_study, capsys):
    assert main(["run", str(tiny_study), "--jobs", "2"]) == 0
    assert "4 runs: 0 already done, 4 run now" in capsys.readouterr().out
    table = _table(tiny_study)
    assert len(table) == 4 and set(table["status"]) == {"ok"}
    for row in table.itertuples():
        assert 0 < row.num_registered <= row.num_images == 6
        assert row.num_points3D > 0 and row.total_keypoints > 0
        assert row.pct_oriented == pytest.approx(100 * row.num_registered / row.num_images)
        assert row.pct_matched == pytest.approx(100 * row.num_points3D / row.total_keypoints)
        assert row.mean_features == pytest.approx(row.total_keypoints / row.num_images)
        assert row.reproj_error_fullres_px == pytest.approx(row.reproj_error_px * 2 ** int(row.PYR))
        assert row.width == 480 // 2 ** int(row.PYR)
        # synthetic sets carry ground truth: the pose error is measured
        assert math.isfinite(row.center_error_rel) and row.center_error_rel < 0.05
        # the run folder keeps config, log, images and the largest model, not the database
        kept = {p.name for p in (load_study(tiny_study).output / "runs" / row.run_id).iterdir()}
        assert kept == {"config.json", "sfm.log", "images", "sparse"}, kept
    assert main(["run", str(tiny_study)]) == 0
    assert "4 runs: 4 already done, 0 run now" in capsys.readouterr().out
    assert main(["status", str(tiny_study)]) == 0
    assert "4 runs — 4 ok, 0 no-model, 0 failed, 0 timeout, 0 pending" in capsys.readouterr().out


def test_a_fixed_seed_reproduces_identical_metrics(tmp_path, tiny_study):
    again = tmp_path / "again"
    again.mkdir()
    copy = again / "tiny.yaml"
    copy.write_text(tiny_study.read_text().replace("PYR: [0, 1]", "PYR: [1]"))
    first, second = load_study(copy), None
    run_study(first, jobs=1)
    rows_a = read_results(first.output).sort_values("run_id").reset_index(drop=True)
    (again / "runs").rename(again / "runs-first")
    second = load_study(copy)
    run_study(second, jobs=1)
    rows_b = read_results(second.output).sort_values("run_id").reset_index(drop=True)
    columns = ["run_id", "total_keypoints", "num_matches", "num_registered", "num_points3D",
               "reproj_error_px", "center_error"]
    pd.testing.assert_frame_equal(rows_a[columns], rows_b[columns])


def test_forced_crash_and_timeout_are_recorded_while_the_others_finish(tiny_study, monkeypatch):
    import runners.study_runner as study_runner

    original = study_runner.payload
    runs = expand(load_study(tiny_study))
    crash, hang = runs[0].run_id, runs[1].run_id

    def rigged(study, run):
        data = original(study, run)
        if run.run_id == crash:
            data = replace(data, fail_for_test=True)
        if run.run_id == hang:
            data = replace(data, sleep_for_test=120)
        return data

    monkeypatch.setattr(study_runner, "payload", rigged)
    # the limit must pass every normal run even on a loaded 2-core machine (8 s did not)
    summary = run_study(load_study(tiny_study), jobs=2, timeout=30)
    assert summary.statuses == {"ok": 2, "failed": 1, "timeout": 1}
    table = _table(tiny_study).set_index("run_id")
    assert table.loc[crash, "status"] == "failed"
    assert "crashed (killed by signal 6)" in table.loc[crash, "error"]
    assert table.loc[hang, "status"] == "timeout"
    assert table.loc[hang, "error"] == "timed out after 30 s"
    assert table.loc[crash, "pct_oriented"] == 0 and math.isnan(table.loc[crash, "reproj_error_px"])
    # --retry-failed runs exactly the two that did not finish, now unrigged
    monkeypatch.setattr(study_runner, "payload", original)
    summary = run_study(load_study(tiny_study), jobs=2, retry_failed=True)
    assert summary.executed == 2 and summary.statuses == {"ok": 2}


def test_only_runs_a_subset_and_adding_a_level_runs_only_new_cells(tiny_study, capsys):
    assert main(["run", str(tiny_study), "--only", "EN=GW"]) == 0
    assert "2 runs: 0 already done, 2 run now" in capsys.readouterr().out
    assert main(["run", str(tiny_study), "--only", "EN=GWW"]) == 1
    assert capsys.readouterr().err == "Error: --only: EN has no level 'GWW' (did you mean 'GW'?)\n"
    tiny_study.write_text(tiny_study.read_text().replace("[OR, GW]", "[GW]"))
    assert main(["run", str(tiny_study)]) == 0
    assert "2 runs: 2 already done, 0 run now" in capsys.readouterr().out
