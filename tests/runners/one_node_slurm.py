"""A private one-node Slurm cluster for the tests: Debian's slurm-wlm daemons (slurmctld,
slurmd) on this machine, with their own configuration, state folder and ports, started and
stopped by a pytest fixture. munged is started too when no munge daemon answers (and stopped
again). Needs root (slurmd starts jobs as their users) and the slurm-wlm and munge packages;
`skip_reason()` says why not where either is missing."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

DAEMONS = ("slurmctld", "slurmd", "munged", "sbatch", "squeue", "scancel", "sinfo")


def skip_reason() -> str | None:
    missing = [name for name in DAEMONS if shutil.which(name) is None]
    if missing:
        return (f"Slurm is not installed ({', '.join(missing)} not on PATH): apt-get install "
                f"slurm-wlm munge (.ci/run does)")
    if os.geteuid() != 0:
        return "a private Slurm needs root: slurmd starts every job as its user"
    return None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _memory_mb() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemTotal:"):
            return int(line.split()[1]) // 1024 // 2
    return 4000


def _config(folder: Path) -> str:
    # proctrack/linuxproc and task/none: no cgroups, which a container may not delegate
    return "\n".join([
        "ClusterName=sfmdoetest", "SlurmctldHost=localhost", "SlurmUser=root",
        "SlurmdUser=root", "AuthType=auth/munge", "CredType=cred/munge",
        f"StateSaveLocation={folder / 'state'}", f"SlurmdSpoolDir={folder / 'spool'}",
        f"SlurmctldPidFile={folder / 'slurmctld.pid'}", f"SlurmdPidFile={folder / 'slurmd.pid'}",
        f"SlurmctldLogFile={folder / 'slurmctld.log'}", f"SlurmdLogFile={folder / 'slurmd.log'}",
        f"SlurmctldPort={_free_port()}", f"SlurmdPort={_free_port()}",
        "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
        "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
        "SchedulerType=sched/builtin", "ReturnToService=2", "MpiDefault=none",
        "JobAcctGatherType=jobacct_gather/none", "AccountingStorageType=accounting_storage/none",
        "KillWait=5", "MinJobAge=5", "SlurmctldTimeout=30", "SlurmdTimeout=30",
        f"NodeName=localhost NodeHostname={socket.gethostname()} CPUs={os.cpu_count()} "
        f"RealMemory={_memory_mb()} State=UNKNOWN",
        "PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP", ""])


def _munge_answers() -> bool:
    try:
        token = subprocess.run(["munge", "-n"], capture_output=True, timeout=5, check=True)
        subprocess.run(["unmunge"], input=token.stdout, capture_output=True, timeout=5,
                       check=True)
        return True
    except (OSError, subprocess.SubprocessError):
        return False


@dataclass
class OneNodeSlurm:
    folder: Path
    env: dict = field(default_factory=dict)
    started_munge: bool = False

    @property
    def conf(self) -> Path:
        return self.folder / "slurm.conf"

    def run(self, *command: str, check: bool = True) -> str:
        return subprocess.run(list(command), env=self.env, capture_output=True, text=True,
                              check=check, timeout=30).stdout

    def start(self) -> OneNodeSlurm:
        for sub in ("state", "spool"):
            (self.folder / sub).mkdir(parents=True, exist_ok=True)
        self.conf.write_text(_config(self.folder))
        self.env = {**os.environ, "SLURM_CONF": str(self.conf)}
        if not _munge_answers():
            Path("/run/munge").mkdir(parents=True, exist_ok=True)
            subprocess.run(["munged", "--force"], check=True, timeout=10, capture_output=True)
            self.started_munge = True
        self.run("slurmctld", "-f", str(self.conf))
        self.run("slurmd", "-f", str(self.conf), "-N", "localhost")
        deadline = time.time() + 30
        while time.time() < deadline:
            if self.run("sinfo", "-h", "-o", "%T", check=False).strip() in ("idle", "mixed"):
                return self
            time.sleep(0.5)
        raise RuntimeError(f"the one-node Slurm did not come up; see {self.folder}/*.log")

    def jobs(self) -> list[tuple[str, str]]:
        """(job id, state) of every job in the queue."""
        text = self.run("squeue", "-h", "-o", "%i %T", check=False)
        return [tuple(line.split()) for line in text.splitlines() if line.strip()]

    def stop(self) -> None:
        self.run("scancel", "--full", "-u", "root", check=False)
        for name in ("slurmd", "slurmctld"):
            pid_file = self.folder / f"{name}.pid"
            if pid_file.exists():
                try:
                    os.kill(int(pid_file.read_text().strip()), signal.SIGTERM)
                except (ProcessLookupError, ValueError):
                    pass
        if self.started_munge:
            subprocess.run(["pkill", "-x", "munged"], check=False)
