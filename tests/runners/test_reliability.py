"""A study that tells what it is doing: a log line per run off a terminal, failures listed,
results piped, Ctrl-C stops cleanly and resumes with every run exactly once."""

from __future__ import annotations

import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace

import pandas as pd
import pytest

from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import read_results, results_dir, write_result
from runners.study_runner import run_study

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LINE = re.compile(r"^\[(\d)/4\] ok EN=(OR|GW) PYR=(0|1) \d/6 images \d+\.\d s · ETA \S")


def _doe(*args, **kwargs):
    env = {**os.environ, "PYTHONPATH": REPO}
    return [sys.executable, "-m", "doe.cli", *args], env


def test_a_run_logged_to_a_file_writes_one_line_per_run(tiny_study, tmp_path):
    log = tmp_path / "run.log"
    command, env = _doe("run", str(tiny_study), "--jobs", "2")
    with open(log, "w") as handle:
        done = subprocess.run(command, stdout=handle, stderr=subprocess.STDOUT, env=env,
                              timeout=300)
    assert done.returncode == 0
    lines = log.read_text().splitlines()
    progress = [line for line in lines if LINE.match(line)]
    assert [int(LINE.match(line).group(1)) for line in progress] == [1, 2, 3, 4], lines
    assert {LINE.match(line).group(2, 3) for line in progress} == {
        ("OR", "0"), ("OR", "1"), ("GW", "0"), ("GW", "1")}
    assert progress[-1].endswith("ETA done")
    assert lines[-1].startswith("4 runs: 0 already done, 4 run now (4 ok)")


def _store_failures(study):
    """Stored rows of two finished runs as the runner writes them for a failure and a timeout
    (the columns these commands read; no SfM needed to list failures)."""
    runs = expand(study)
    for run, (status, error) in zip(runs, [("failed", "RuntimeError: bad\nline two"),
                                           ("timeout", "timed out after 8 s")]):
        write_result(study.output, {"run_id": run.run_id, **run.levels, "status": status,
                                    "error": error, "pct_oriented": 0.0})
    return runs


def test_status_failed_lists_each_failed_run_with_its_levels_and_first_error_line(
        tiny_study, capsys):
    study = load_study(tiny_study)
    runs = _store_failures(study)
    assert main(["status", str(tiny_study), "--failed"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "tiny: 4 runs — 0 ok, 0 no-model, 1 failed, 1 timeout, 2 pending"
    levels = [" ".join(f"{k}={v}" for k, v in run.levels.items()) for run in runs[:2]]
    assert sorted(out[1:]) == sorted([
        f"failed   {levels[0]} ({runs[0].run_id[:12]}): RuntimeError: bad",
        f"timeout  {levels[1]} ({runs[1].run_id[:12]}): timed out after 8 s"])


def test_run_ends_with_failures_by_reason(tiny_study, capsys, monkeypatch):
    import runners.study_runner as study_runner

    original = study_runner.payload
    monkeypatch.setattr(study_runner, "payload",
                        lambda study, run: replace(original(study, run), fail_for_test=True))
    assert main(["run", str(tiny_study), "--only", "EN=GW", "--jobs", "2"]) == 0
    out = capsys.readouterr().out
    assert "  2 failed: the run's process crashed (killed by signal 6)." in out
    assert f"Details: doe status {tiny_study} --failed" in out


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_results_go_to_standard_output(tiny_study, capsys, fmt):
    study = load_study(tiny_study)
    runs = _store_failures(study)
    assert main(["results", str(tiny_study), "--format", fmt, "--out", "-"]) == 0
    captured = capsys.readouterr()
    if fmt == "csv":
        table = pd.read_csv(io.StringIO(captured.out))
    else:
        records = [json.loads(line) for line in captured.out.splitlines()]
        table = pd.DataFrame(records)
    assert len(table) == 4 and sorted(table["run_id"]) == sorted(r.run_id for r in runs)
    assert sorted(table["status"]) == ["failed", "pending", "pending", "timeout"]
    assert captured.err == "4 rows → standard output\n"
    assert not (study.output / f"results.{fmt}").exists()


def _session_gone(pgid: int, wait_s: float = 15) -> bool:
    deadline = time.time() + wait_s
    while time.time() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


# Ctrl-C signals the whole foreground process group; a scheduler's time limit or `kill`
# sends SIGTERM to `doe run` alone, which must then stop its run processes itself.
STOPS = {"ctrl-c": (os.killpg, signal.SIGINT, 130, "interrupted"),
         "sigterm": (os.kill, signal.SIGTERM, 143, "terminated")}


@pytest.mark.parametrize("stop", list(STOPS))
def test_a_stop_ends_the_runs_in_flight_and_a_resume_runs_each_run_once(tiny_study, stop):
    send, signum, exit_code, word = STOPS[stop]
    study = load_study(tiny_study)
    command, env = _doe("run", str(tiny_study), "--jobs", "2")
    # SIGINT as a terminal gives it: a suite started in the background (`nohup … &`) would
    # otherwise pass on an ignored SIGINT, and Python then never raises KeyboardInterrupt
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while time.time() < deadline and not list(results_dir(study.output).glob("*.parquet")):
        time.sleep(0.05)
    send(process.pid, signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == exit_code, err
    assert "Traceback" not in err
    assert err.startswith(f"Error: {word}: the runs in flight were stopped")
    assert err.endswith(f"Resume with: doe run {tiny_study}\n")
    assert _session_gone(process.pid), "a run process outlived the interrupted study"
    files = list(results_dir(study.output).iterdir())
    assert all(p.suffix == ".parquet" for p in files), files  # no temp file left
    hidden = [p for p in (study.output / "cache").rglob(".*") if p.is_file()]
    assert not hidden, hidden  # nor a temp file of a stopped run in the shared caches
    done_before = {p.stem for p in files}
    assert 1 <= len(done_before) < 4, "the interrupt should land while runs are in flight"
    # interrupted runs are not recorded as failed: the resume runs them
    assert set(read_results(study.output)["status"]) == {"ok"}
    summary = run_study(load_study(tiny_study), jobs=2)
    assert summary.skipped == len(done_before) and summary.executed == 4 - len(done_before)
    rows = read_results(study.output)
    assert sorted(rows["run_id"]) == sorted({r.run_id for r in expand(study)})
    assert set(rows["status"]) == {"ok"}


def test_too_little_free_space_stops_before_any_run(tiny_study, capsys):
    study = load_study(tiny_study)
    assert main(["run", str(tiny_study), "--min-free-gb", "1e9"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("Error: only ") and "the floor min_free_gb is 1e+09 GB" in err
    assert not results_dir(study.output).exists()


def test_the_largest_finished_run_sets_the_space_needed(tmp_path):
    from doe.core.disk import GB, check_free_space, largest_folder_bytes

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "x.bin").write_bytes(b"0" * 5000)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "y.bin").write_bytes(b"0" * 300)
    assert largest_folder_bytes([tmp_path / "a", tmp_path / "b", tmp_path / "none"]) == 5000
    check_free_space(tmp_path, 5000)  # a few kB are free
    with pytest.raises(Exception, match="the largest finished run used"):
        check_free_space(tmp_path, 10 ** 6 * GB)


def test_a_set_of_two_image_sizes_runs_with_one_camera_per_size(tmp_path, capsys):
    """camera: {per_size: true}: validate accepts the set, and SfM gets one camera per size."""
    import cv2
    import pycolmap

    assert main(["synth", str(tmp_path / "scene"), "--preset", "aerial_clean", "--images", "6",
                 "--size", "480x360", "--turbidity", "clear", "--seed", "1"]) == 0
    folder = tmp_path / "photos"
    folder.mkdir()
    for index, path in enumerate(sorted((tmp_path / "scene" / "images").iterdir())):
        image = cv2.imread(str(path))
        if index % 2:  # every other photograph from a camera with a smaller sensor
            image = cv2.resize(image, (360, 270), interpolation=cv2.INTER_AREA)
        cv2.imwrite(str(folder / path.name), image)
    study = tmp_path / "mixed.yaml"
    study.write_text("name: mixed\nsets:\n  a: {path: photos, camera: {model: SIMPLE_RADIAL}}\n"
                     "factors:\n  EN: [OR]\n")
    assert main(["validate", str(study)]) == 2
    assert "images of 2 sizes: 480x360 (3, e.g." in capsys.readouterr().err
    study.write_text(study.read_text().replace("SIMPLE_RADIAL}", "SIMPLE_RADIAL, per_size: true}"))
    assert main(["run", str(study), "--jobs", "1"]) == 0
    loaded = load_study(study)
    (row,) = read_results(loaded.output).to_dict(orient="records")
    assert row["status"] == "ok" and row["num_registered"] >= 4
    model = pycolmap.Reconstruction(str(loaded.output / "runs" / row["run_id"] / "sparse"))
    sizes = {(camera.width, camera.height) for camera in model.cameras.values()}
    assert sizes == {(480, 360), (360, 270)}


def test_reconstruct_reads_a_best_json_from_anywhere(tiny_study, tmp_path, capsys):
    elsewhere = tmp_path / "shared-drive" / "best.json"
    assert main(["reconstruct", str(tiny_study), "--best", str(elsewhere)]) == 1
    assert f"({elsewhere} is missing)" in capsys.readouterr().err
    elsewhere.parent.mkdir()
    elsewhere.write_text(json.dumps({"configuration": {"EN": "GWW", "PYR": "1"}}))
    assert main(["reconstruct", str(tiny_study), "--best", str(elsewhere)]) == 1
    # the levels come from that file: the study's check names the one it does not have
    assert "config: EN has no level 'GWW'" in capsys.readouterr().err
    assert main(["reconstruct", str(tiny_study), "--best", str(elsewhere),
                 "--config", "EN=GW"]) == 1
    assert capsys.readouterr().err == "Error: give --config or --best, not both\n"
