"""Shared test fixtures: an isolated ROS 2 graph per test and processes that never outlive it.

Every test gets its own ROS_DOMAIN_ID (from a per-run base and the worker's pid) with
localhost-only discovery, so two runs on one machine never hear each other; processes started
through ``procs`` run in their own session and are killed (SIGINT, then SIGKILL) at teardown.
"""

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import pytest

from tactile_arm.processes import stop_process_group, stop_process_groups

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.prefix) / 'bin'
_DOMAIN_BASE = random.Random(os.getpid() ^ int(time.time())).randrange(0, 200)
_domain_counter = [0]


def can_fifo() -> bool:
    """Whether this process may use SCHED_FIFO (root, CAP_SYS_NICE or an rtprio limit)."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except PermissionError:
        return False
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return True


def wait_for_log(procs, proc, texts: Sequence[str], timeout: float = 40.0) -> str:
    """Wait until the process's log holds every text; fail with the log if it dies first."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        log = procs.log(proc)
        if all(text in log for text in texts):
            return log
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    pytest.fail(f'{texts} not in the log of {proc.args[:3]} (exit {proc.poll()}):\n'
                + procs.log(proc)[-3000:])


def tactile_arm_cmd() -> List[str]:
    """The CLI as a user runs it (the venv's console script)."""
    script = VENV_BIN / 'tactile-arm'
    if not script.exists():
        pytest.fail(f'{script} is missing: run the README test command (scripts/bootstrap)')
    return [str(script)]


@pytest.fixture
def ros_env(tmp_path, monkeypatch) -> Dict[str, str]:
    """Environment of an isolated graph; also applied to this test process."""
    _domain_counter[0] += 1
    domain = (_DOMAIN_BASE + _domain_counter[0]) % 200 + 1
    env = {
        'ROS_DOMAIN_ID': str(domain),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_LOG_DIR': str(tmp_path / 'ros_log'),
        'PYTHONUNBUFFERED': '1',
        'RCUTILS_COLORIZED_OUTPUT': '0',
    }
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    full = dict(os.environ)
    full.update(env)
    return full


class Procs:
    """Processes of one test, each in its own session; all stopped at teardown."""

    def __init__(self, env: Dict[str, str], log_dir: Path) -> None:
        self.env = env
        self.log_dir = log_dir
        self.procs: List[subprocess.Popen] = []
        self.logs: Dict[int, Path] = {}

    def start(self, cmd: List[str], name: Optional[str] = None) -> subprocess.Popen:
        name = name or Path(cmd[0]).name
        log = self.log_dir / f'{name}-{len(self.procs)}.log'
        fh = open(log, 'wb')
        proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=self.env,
                                start_new_session=True, stdin=subprocess.DEVNULL)
        fh.close()
        self.procs.append(proc)
        self.logs[proc.pid] = log
        return proc

    def log(self, proc: subprocess.Popen) -> str:
        return self.logs[proc.pid].read_text(errors='replace')

    def run(self, cmd: List[str], timeout: float = 60.0) -> subprocess.CompletedProcess:
        """Run a command to completion in the graph's environment."""
        return subprocess.run(cmd, env=self.env, capture_output=True, text=True,
                              timeout=timeout, stdin=subprocess.DEVNULL)

    def stop(self, proc: subprocess.Popen, sig: int = signal.SIGINT,
             timeout: float = 10.0) -> int:
        return stop_process_group(proc, sig, timeout)

    def stop_all(self) -> None:
        stop_process_groups(self.procs, signal.SIGINT, 10.0)
        for proc in self.procs:
            try:   # children of a process whose own group leader already left
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


@pytest.fixture
def procs(ros_env, tmp_path):
    group = Procs(ros_env, tmp_path)
    yield group
    group.stop_all()
