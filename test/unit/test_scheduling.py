"""tactile_arm.scheduling: the chain's SCHED_FIFO priority, its refusal and its bad values."""

import os
import subprocess
import sys

import pytest

from conftest import can_fifo
from tactile_arm import scheduling
from tactile_arm.params import validate

CHILD = r'''
import os, sys, threading
from tactile_arm.scheduling import set_thread_priority
early = threading.Event(); stop = threading.Event()
t = threading.Thread(target=lambda: (early.set(), stop.wait()), daemon=True)
t.start(); early.wait()
got = set_thread_priority(int(sys.argv[1]))
later = []
t2 = threading.Thread(target=lambda: later.append(
    (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)))
t2.start(); t2.join()
def policy(tid):
    try:
        fields = open(f'/proc/self/task/{tid}/stat').read().rsplit(')', 1)[1].split()
    except OSError:         # a thread that ended (t2) may still be listed a moment
        return None
    return int(fields[38]), int(fields[37])        # policy, rt_priority (stat fields 41, 40)
threads = sorted(p for p in (policy(tid) for tid in os.listdir('/proc/self/task')) if p)
stop.set(); t.join()
print(got.policy, got.priority, repr(got.error), threads[:2], later)
'''


def _child(priority: int) -> str:
    out = subprocess.run([sys.executable, '-c', CHILD, str(priority)], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.skipif(not can_fifo(), reason='no CAP_SYS_NICE / rtprio limit here')
def test_every_thread_and_every_later_thread_gets_the_fifo_priority():
    out = _child(37)
    # both threads that existed, and the thread started afterwards (inherited)
    assert out == "SCHED_FIFO 37 '' [(1, 37), (1, 37)] [(1, 37)]", out


def test_priority_zero_is_the_normal_scheduler():
    assert _child(0) == "SCHED_OTHER 0 '' [(0, 0), (0, 0)] [(0, 0)]"


def test_a_refused_priority_says_why_and_leaves_the_normal_scheduler(monkeypatch):
    calls = []

    def refuse(tid, policy, param):
        calls.append(policy)
        if policy == os.SCHED_FIFO:
            raise PermissionError(1, 'Operation not permitted')

    monkeypatch.setattr(scheduling.os, 'sched_setscheduler', refuse)
    got = scheduling.set_thread_priority(50)
    assert got.policy == 'SCHED_OTHER' and got.asked == 50
    assert 'CAP_SYS_NICE' in got.error and 'Operation not permitted' in got.error
    assert 'normal scheduler' in got.text
    assert calls[0] == os.SCHED_FIFO and set(calls[1:]) == {os.SCHED_OTHER}   # all reset


@pytest.mark.parametrize('bad', [-1, 100, 1.5, True, '50'])
def test_bad_priorities_are_refused(bad):
    with pytest.raises(ValueError, match='thread_priority'):
        scheduling.set_thread_priority(bad)
    if not isinstance(bad, (bool, str)):
        assert validate(scheduling.thread_priority_spec(), bad) is not None


def test_the_spec_is_read_only_in_range_with_the_ros2_control_default():
    spec = scheduling.thread_priority_spec()
    assert spec.read_only and spec.default == 50 and spec.kind is int
    assert validate(spec, 0) is None and validate(spec, 99) is None
