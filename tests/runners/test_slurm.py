"""`doe run --backend slurm` against a real Slurm: a private one-node cluster of Debian's
slurm-wlm started by the fixture (tests/runners/one_node_slurm.py), real pycolmap runs on its
worker jobs. `python -m pytest -k slurm` runs these alone; they skip with the reason where
slurm-wlm is not installed or there is no root."""

from __future__ import annotations

import os
import threading
import time

import pandas as pd
import pytest

from doe.cli import main
from doe.cli.run import cluster_lines
from doe.core.study import load_study
from runners.store import read_results
from runners.study_runner import run_study

from .one_node_slurm import OneNodeSlurm, skip_reason

pytestmark = pytest.mark.skipif(skip_reason() is not None, reason=skip_reason() or "")

TWELVE = """\
name: twelve
seed: 5
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 480x360, turbidity: clear, seed: 1}}
  b: {synthetic: {preset: aerial_clean, images: 6, size: 480x360, turbidity: T1, seed: 2}}
factors:
  EN: [OR, GW, HIST]
  PYR: [0, 1]
  SET: [a, b]
cluster: {backend: slurm, walltime: "00:10:00", cores: 1, memory: 2GB, jobs: 2}
"""
# metrics a run's result must repeat exactly on another backend (not timings or hosts)
SAME = ["run_id", "status", "num_images", "num_registered", "mean_features", "pct_matched",
        "pct_oriented", "reproj_error_px"]


@pytest.fixture(scope="module")
def slurm(tmp_path_factory):
    cluster = OneNodeSlurm(tmp_path_factory.mktemp("slurm")).start()
    previous = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(cluster.conf)  # what sbatch, squeue and scancel read
    yield cluster
    cluster.stop()
    if previous is None:
        os.environ.pop("SLURM_CONF", None)
    else:
        os.environ["SLURM_CONF"] = previous


def _study(tmp_path, name: str, text: str = TWELVE):
    folder = tmp_path / name
    folder.mkdir()
    path = folder / "study.yaml"
    path.write_text(text)
    return path


def _rows(path) -> pd.DataFrame:
    rows = read_results(load_study(path).output)
    return rows[SAME].sort_values("run_id").reset_index(drop=True)


def test_a_twelve_run_study_on_slurm_gives_the_local_rows(slurm, tmp_path, capsys):
    on_slurm = _study(tmp_path, "slurm")
    assert main(["run", str(on_slurm)]) == 0
    err = capsys.readouterr().err
    assert "worker jobs:" in err and "logs are in" in err
    local = _study(tmp_path, "local")
    assert main(["run", str(local), "--backend", "local", "--jobs", "2"]) == 0
    rows = _rows(on_slurm)
    assert len(rows) == 12 and (rows["status"] == "ok").all()
    pd.testing.assert_frame_equal(rows, _rows(local))
    # the runs on the workers took their shared-work locks from the Dask scheduler: each
    # shared entry (HIST's enhanced images and its reference) was still made once, as locally
    def made(path):
        rows = read_results(load_study(path).output)
        return rows.groupby(["EN", "SET"])["enhanced_here"].sum().to_dict()
    assert made(on_slurm) == made(local) and made(on_slurm)[("HIST", "a")] == 7
    assert list((load_study(on_slurm).output / "cluster-logs").glob("*.err"))
    assert not slurm.jobs()  # every worker job is gone once the study is done


def test_a_cancelled_worker_job_loses_nothing(slurm, tmp_path):
    path = _study(tmp_path, "cancelled")
    study = load_study(path)
    cancelled, seen = [], []

    def cancel_one_job_mid_study():
        deadline = time.time() + 120
        while time.time() < deadline and not cancelled:
            running = [job for job, state in slurm.jobs() if state == "RUNNING"]
            done = len(list((study.output / "results").glob("*.parquet"))) \
                if (study.output / "results").exists() else 0
            if running and 2 <= done < 10:
                seen.extend(cluster_lines(study.output))  # what `doe status` prints now
                slurm.run("scancel", running[0])
                cancelled.append(running[0])
            time.sleep(0.2)
    canceller = threading.Thread(target=cancel_one_job_mid_study)
    canceller.start()
    summary = run_study(study, jobs=1, backend="slurm")
    canceller.join()
    assert cancelled, "no worker job was running mid-study"
    assert seen and "On the cluster" in seen[0] and cancelled[0] in seen[0]  # doe status
    rows = read_results(study.output)
    assert sorted(rows["run_id"]) == sorted(set(rows["run_id"])) and len(rows) == 12
    assert (rows["status"] == "ok").all() and summary.executed == 12


def test_errors_before_anything_is_submitted(slurm, tmp_path, capsys, monkeypatch):
    # jobs of an earlier test may still be completing: what counts is that none is added
    before = {job for job, _ in slurm.jobs()}
    path = _study(tmp_path, "bad", TWELVE.replace('walltime: "00:10:00", ', ""))
    assert main(["run", str(path)]) != 0
    err = capsys.readouterr().err
    assert "cluster.walltime: the slurm backend needs `walltime`" in err
    monkeypatch.setenv("PATH", "/nonexistent")
    assert main(["run", str(_study(tmp_path, "nosbatch"))]) != 0
    assert "sbatch not found on PATH" in capsys.readouterr().err
    assert {job for job, _ in slurm.jobs()} <= before


SLOW = """\
name: slow
seed: 5
sets:
  big: {synthetic: {preset: aerial_clean, images: 30, size: 2000x1500, turbidity: clear, seed: 1}}
factors:
  EN: [OR]
  PYR: [0]
cluster: {backend: slurm, walltime: "00:01:00", cores: 1, memory: 2GB, jobs: 1}
"""


def test_a_walltime_shorter_than_a_run_records_a_clear_error(slurm, tmp_path):
    """One run of about two minutes on one core (30 images of 3 MP: extraction and exhaustive
    matching) in worker jobs that Slurm stops after one minute: the run is lost with its job,
    re-queued once on a new job, lost again, and recorded as failed, saying why."""
    study = load_study(_study(tmp_path, "slow", SLOW))
    summary = run_study(study, jobs=1, backend="slurm")
    rows = read_results(study.output)
    assert len(rows) == 1 and rows["status"].iloc[0] == "failed"
    assert "walltime" in rows["error"].iloc[0] and summary.statuses["failed"] == 1
    assert not slurm.jobs()
