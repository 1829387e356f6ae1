"""The stop request of a node process, and the watchdog on its cleanup (issue 11)."""

import os
import signal
import subprocess
import sys
from pathlib import Path

from tactile_arm.stopping import StopRequest

ROOT = Path(__file__).resolve().parents[2]


def test_the_first_stop_signal_is_a_request_and_the_second_interrupts():
    stop = StopRequest()
    assert not stop.requested
    stop(signal.SIGTERM, None)
    assert stop.requested and stop.signal == signal.SIGTERM
    try:
        stop(signal.SIGINT, None)
    except KeyboardInterrupt:
        pass
    else:
        raise AssertionError('a second signal must interrupt')
    assert stop.signal == signal.SIGTERM          # the first one is kept


def _run(code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                          text=True, timeout=60)


def test_a_cleanup_that_hangs_ends_the_process_with_every_threads_stack():
    out = _run('import time\n'
               'from tactile_arm.ros.node_main import _cleanup_watchdog\n'
               '_cleanup_watchdog("stuck_node", 0.3)\n'
               'def destroying_the_node():\n'
               '    time.sleep(30)\n'
               'destroying_the_node()\n')
    assert out.returncode == 0, out.stderr
    assert '[stuck_node]: the cleanup after the stop did not finish in 0.3 s' in out.stderr
    assert 'destroying_the_node' in out.stderr      # where the main thread hung


def test_a_cleanup_that_hangs_under_an_error_exits_1():
    out = _run('import time\n'
               'from tactile_arm.ros.node_main import _cleanup_watchdog\n'
               'try:\n'
               '    raise ValueError("a bug")\n'
               'finally:\n'
               '    _cleanup_watchdog("stuck_node", 0.3)\n'
               '    time.sleep(30)\n')
    assert out.returncode == 1, out.stderr
    assert 'did not finish' in out.stderr


def test_a_cleanup_that_finishes_cancels_the_watchdog():
    out = _run('import time\n'
               'from tactile_arm.ros.node_main import _cleanup_watchdog\n'
               'w = _cleanup_watchdog("quick_node", 0.3)\n'
               'w.cancel()\n'
               'time.sleep(0.6)\n'
               'print("finished")\n')
    assert out.returncode == 0 and 'finished' in out.stdout and not out.stderr, out.stderr
