"""A sequential design with the real runner and pycolmap: `doe run` killed between rounds
resumes at its round, keeps the rounds already chosen, and runs no cell twice."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from doe.design.sequential import read_record
from runners.store import read_results, results_dir

from .test_augment_resume import DESIGNED

# the augment test's study (same set and grid), its fixed design made sequential
SEQUENTIAL = DESIGNED.replace("design: {type: optimal, runs: 4, model: linear}",
                              "design: {type: sequential, start: {type: optimal, runs: 4, "
                              "model: linear}, step: 1, stop: {stable_rounds: 1}}")
assert SEQUENTIAL != DESIGNED


def _rounds_recorded(path) -> int:
    try:
        return len(json.loads(path.read_text())["rounds"])
    except (OSError, ValueError, KeyError):
        return 0


def test_a_sequential_study_killed_between_rounds_resumes_and_runs_no_cell_twice(tmp_path,
                                                                                capsys):
    path = tmp_path / "seq.yaml"
    path.write_text(SEQUENTIAL)
    study = load_study(path)
    record = study.output / "sequential.json"
    process = subprocess.Popen([sys.executable, "-m", "doe.cli", "run", str(path), "--jobs", "1"],
                               start_new_session=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    deadline = time.time() + 180
    while time.time() < deadline and _rounds_recorded(record) < 2 and process.poll() is None:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    before, _ = read_record(study)
    assert len(before) >= 2 and before[0].analysed  # killed after round 0, round 1 chosen
    done = {p.stem for p in results_dir(study.output).glob("*.parquet")}

    assert main(["run", str(path), "--jobs", "2"]) == 0
    out = capsys.readouterr().out
    after, stopped = read_record(study)
    assert stopped in ("settled", "budget", "exhausted") and "Sequential design stopped" in out
    # the rounds chosen before the kill are kept as they were, not chosen again
    assert [r.added for r in after[:len(before)]] == [r.added for r in before]
    cells = [tuple(c.items()) for r in after for c in r.added]
    assert len(cells) == len(set(cells))  # no round adds a cell another round holds
    runs = expand(load_study(path))
    rows = read_results(study.output)
    assert sorted(rows["run_id"]) == sorted(r.run_id for r in runs)  # one row per run
    assert done <= set(rows["run_id"]) and after[-1].runs == len(runs)
    assert f"{len(done)} already done, {len(runs) - len(done)} run now" in out
