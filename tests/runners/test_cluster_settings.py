"""The `cluster:` settings without a scheduler: what reaches the batch script dask-jobqueue
writes, and the errors that come before anything is submitted (the runs on a real Slurm are in
test_slurm.py)."""

from __future__ import annotations

import pytest

from doe.cli import main
from doe.core.schema import ClusterSpec
from doe.core.study import load_study
from runners.processes.cluster import start_cluster

STUDY = """\
name: c
sets:
  a: {synthetic: {preset: aerial_clean, images: 6, size: 320x240, seed: 1}}
factors:
  EN: [OR, GW]
"""


def test_the_settings_reach_the_batch_script(tmp_path):
    settings = ClusterSpec(queue="short", account="arch42", cores=4, memory="16GB",
                           walltime="02:00:00", jobs=3, job_extra=["--qos=low"],
                           prologue=["module load python/3.11"])
    cluster = start_cluster("slurm", settings, tmp_path / "logs")
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    for line in ("#SBATCH -p short", "#SBATCH -A arch42", "#SBATCH --cpus-per-task=4",
                 "#SBATCH -t 02:00:00", "#SBATCH --qos=low", "module load python/3.11",
                 "--nthreads 4", f"#SBATCH -e {tmp_path / 'logs'}"):
        assert line in script, line
    assert "--memory-limit 14.90GiB" in script or "--memory-limit 16" in script


def test_pbs_scripts_name_the_queue_and_walltime(tmp_path):
    settings = ClusterSpec(queue="batch", walltime="01:00:00", cores=2, memory="4GB")
    cluster = start_cluster("pbs", settings, tmp_path / "logs")
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    assert "#PBS -q batch" in script and "walltime=01:00:00" in script


def _study(tmp_path, extra: str = "") -> str:
    path = tmp_path / "c.yaml"
    path.write_text(STUDY + extra)
    return str(path)


@pytest.mark.parametrize("arguments, message", [
    (["--backend", "slrum"], "unknown backend 'slrum' (did you mean 'slurm'?)"),
    (["--backend", "pbs", "--cluster", "walltime=01:00:00"], "cluster.queue: the pbs backend "
                                                              "needs `queue`"),
    (["--backend", "slurm"], "cluster.walltime: the slurm backend needs `walltime`"),
    (["--cluster", "wall=1"], "--cluster wall=1: give KEY=VALUE"),
    (["--cluster", "walltime=2h"], "--cluster walltime=2h: String should match"),
    (["--backend", "slurm", "--cluster", "walltime=1:00:00", "--cluster", "minimum_jobs=3"],
     "cluster.minimum_jobs: 3 is more than `jobs` (1)"),
])
def test_bad_cluster_settings_are_one_error_before_anything_runs(tmp_path, capsys, arguments,
                                                                 message):
    path = _study(tmp_path)
    assert main(["run", path, *arguments]) != 0
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (load_study(path).output / "results").exists()  # nothing ran


def test_a_missing_sbatch_is_one_error(tmp_path, capsys, monkeypatch):
    path = _study(tmp_path, "cluster: {backend: slurm, walltime: '00:10:00'}\n")
    monkeypatch.setenv("PATH", str(tmp_path))
    assert main(["run", path]) != 0
    assert "sbatch not found on PATH" in capsys.readouterr().err
    assert not (load_study(path).output / "results").exists()


def test_shared_work_locks_can_live_in_the_dask_scheduler(tmp_path):
    """On a cluster the entry locks are the scheduler's, not flock on a shared file system:
    held by one, refused to another without waiting, free again once released."""
    from distributed import LocalCluster

    from runners.steps import shared_work
    from runners.steps.shared_work import entry_lock, lock_through_scheduler

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        lock_through_scheduler(cluster.scheduler_address)
        try:
            entry = tmp_path / "image.png.lock"
            with entry_lock(entry, wait=False) as held:
                assert held
                with entry_lock(entry, wait=False) as again:
                    assert not again
            with entry_lock(entry, wait=False) as after:
                assert after
            assert not entry.exists()  # no lock file: the scheduler held it
        finally:
            client = shared_work._SCHEDULER.get("client")
            if client is not None:
                client.close()
            lock_through_scheduler(None)
