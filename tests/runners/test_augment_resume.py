"""`doe augment` on a finished designed study: the real runner runs only the added cells, and a
kill during that run resumes with one row per run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import doe.design.sequential  # noqa: F401  (registers the cell chooser)
from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import read_results, results_dir
from runners.study_runner import run_study

DESIGNED = """\
name: aug
seed: 3
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 480x360, turbidity: clear, seed: 1}}
factors:
  EN: [OR, GW, HIST]
  PYR: [0, 1]
design: {type: optimal, runs: 4, model: linear}
"""


def test_augment_runs_only_new_cells_and_resumes_after_a_kill(tmp_path):
    path = tmp_path / "aug.yaml"
    path.write_text(DESIGNED)
    first = run_study(load_study(path), jobs=2)
    assert first.executed == 4 and first.statuses["ok"] == 4
    finished = set(read_results(load_study(path).output)["run_id"])
    assert main(["augment", str(path), "--runs", "2"]) == 0
    study = load_study(path)
    runs = expand(study)
    assert len(runs) == 6 and finished <= {r.run_id for r in runs}
    process = subprocess.Popen([sys.executable, "-m", "doe.cli", "run", str(path), "--jobs", "1"],
                               start_new_session=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(results_dir(study.output).glob("*.parquet"))) < 5:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    done = {p.stem for p in results_dir(study.output).glob("*.parquet")}
    assert finished <= done and len(done) in (5, 6)
    resumed = run_study(load_study(path), jobs=2)
    assert resumed.skipped == len(done) and resumed.executed == 6 - len(done)
    rows = read_results(study.output)
    assert sorted(rows["run_id"]) == sorted(r.run_id for r in runs)  # one row per run
