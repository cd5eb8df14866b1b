"""Running one run in its own process, so a crash or a timeout becomes a status, not a stop.

A crash inside pycolmap can abort the interpreter, and a thread cannot be stopped on a timeout,
so every run gets a process of its own. Locally the processes come from a forkserver that has
already imported pycolmap and OpenCV (a fork costs milliseconds; a fresh interpreter costs half
a second per run). Dask runs its workers as daemonic processes, which may not fork children
through multiprocessing; there the run starts a fresh interpreter instead.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from ..steps.execute import failed_row
from ..steps.payload import RunPayload

PRELOAD = ["runners.processes.single_thread", "runners.processes.ignore_ctrl_c",
           "runners.processes.forkserver_main",
           "runners.steps.execute", "runners.steps.sfm", "runners.steps.dataset", "enhancement",
           "cv2"]
_CONTEXT = None


class _InFlight:
    """The run processes alive now, so an interrupted study can stop them (and start no more)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.processes: dict[int, tuple] = {}
        self.stopping = False

    def remove(self, process) -> None:
        with self.lock:
            self.processes.pop(process.pid, None)


IN_FLIGHT = _InFlight()


def stop_all() -> int:
    """Kill every run process of this study and delete their half-made run folders (a run
    stopped part-way is redone from the start on resume). Returns how many were stopped."""
    with IN_FLIGHT.lock:
        IN_FLIGHT.stopping = True
        stopped = list(IN_FLIGHT.processes.values())
        IN_FLIGHT.processes.clear()
    for process, run_dir in stopped:
        process.kill()
        process.join()
        shutil.rmtree(run_dir, ignore_errors=True)
    return len(stopped)


def allow_runs() -> None:
    """Start runs again after stop_all (a later study in the same process)."""
    with IN_FLIGHT.lock:
        IN_FLIGHT.stopping = False


def _context():
    global _CONTEXT
    if _CONTEXT is None:
        from multiprocessing import forkserver, spawn

        from .forkserver_main import MAIN_PATH_VARIABLE

        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(PRELOAD)
        # Start the server now, telling it the main script to preload (see forkserver_main).
        main_path = spawn.get_preparation_data("doe").get("init_main_from_path")
        if main_path:
            os.environ[MAIN_PATH_VARIABLE] = main_path
        try:
            forkserver.ensure_running()
        finally:
            os.environ.pop(MAIN_PATH_VARIABLE, None)
        _CONTEXT = context
    return _CONTEXT


def run_isolated(payload: RunPayload, timeout: float | None = None) -> dict:
    """The run's result row: from the child, or a failed/timeout row when it did not finish."""
    start = time.perf_counter()
    if multiprocessing.current_process().daemon:
        row = _run_in_interpreter(payload, timeout)
    else:
        row = _run_in_fork(payload, timeout)
    if row.get("status") in ("failed", "timeout") and "wall_time_s" in row:
        row["wall_time_s"] = time.perf_counter() - start
    return row


def _run_in_fork(payload: RunPayload, timeout: float | None) -> dict:
    from ..steps.execute import child_main

    context = _context()
    receiver, sender = context.Pipe(duplex=False)
    process = context.Process(target=child_main, args=(payload, sender), daemon=True)
    with IN_FLIGHT.lock:  # no new run once the study is being stopped
        if IN_FLIGHT.stopping:
            return failed_row(payload, "interrupted", "the study was interrupted")
        process.start()
        IN_FLIGHT.processes[process.pid] = (process, payload.run_dir)
    sender.close()
    try:
        return _wait_for_row(payload, process, receiver, timeout)
    finally:
        IN_FLIGHT.remove(process)


def _wait_for_row(payload: RunPayload, process, receiver, timeout: float | None) -> dict:
    from multiprocessing.connection import wait

    # Wake on whichever comes first: the row, the process ending (a crash), or the timeout.
    if not wait([receiver, process.sentinel], timeout):
        process.kill()
        process.join()
        return failed_row(payload, "timeout", f"timed out after {timeout:g} s")
    row = None
    if receiver.poll(0):
        try:
            row = receiver.recv()
        except EOFError:  # the child died before sending: a crash
            row = None
    process.join(5)
    if process.is_alive():
        process.kill()
        process.join()
    return row if row is not None else _crash_row(payload, process.exitcode)


def _run_in_interpreter(payload: RunPayload, timeout: float | None) -> dict:
    run_dir = Path(payload.run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    request, answer = run_dir / "payload.json", run_dir / "row.json"
    answer.unlink(missing_ok=True)
    request.write_text(json.dumps(payload.to_json(), default=str))
    command = [sys.executable, "-m", "runners.processes.child", str(request), str(answer)]
    try:
        completed = subprocess.run(command, timeout=timeout, capture_output=True)
    except subprocess.TimeoutExpired:
        return failed_row(payload, "timeout", f"timed out after {timeout:g} s")
    if answer.exists():
        return json.loads(answer.read_text())
    return _crash_row(payload, completed.returncode)


def _crash_row(payload: RunPayload, exitcode) -> dict:
    reason = f"killed by signal {-exitcode}" if exitcode and exitcode < 0 else f"exit code {exitcode}"
    log = Path(payload.run_dir) / "sfm.log"
    tail = log.read_text(errors="replace")[-500:] if log.exists() else ""
    return failed_row(payload, "failed", f"the run's process crashed ({reason}). {tail}".strip())
