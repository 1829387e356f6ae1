"""The chain's nodes put all their threads under SCHED_FIFO (``thread_priority``), as started by
a user with ``tactile-arm run``; ``thread_priority:=0`` keeps the normal scheduler. Read from
the kernel (/proc/<pid>/task/*/stat) and from the node's /diagnostics."""

import os
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray

from conftest import can_fifo, tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros import diagnostics as diag

pytestmark = pytest.mark.process
UP = 40.0


def _node_threads(group: int, node: str):
    """(policy, rt_priority) of every thread of the process of ``node`` in session ``group``."""
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            if os.getpgid(int(pid)) != group:
                continue
            cmdline = Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
            if not any(Path(a.decode(errors='replace')).name == node for a in cmdline[:2]):
                continue
            threads = []
            for tid in os.listdir(f'/proc/{pid}/task'):
                fields = Path(f'/proc/{pid}/task/{tid}/stat').read_text().rsplit(')', 1)[1]
                fields = fields.split()
                threads.append((int(fields[38]), int(fields[37])))   # stat fields 41, 40
            return threads
        except (OSError, ProcessLookupError):
            continue
    return None


def test_the_chain_nodes_run_all_their_threads_under_sched_fifo(procs):
    runs = {
        'controller': ('admittance_controller', []),
        'controller_normal': ('admittance_controller', ['-p', 'thread_priority:=0']),
        'camera': ('taclink_camera', ['-p', 'thread_priority:=20']),
    }
    started = {}
    for key, (node, args) in runs.items():
        ros_args = ['--ros-args', '-r', f'__node:={key}'] + args
        started[key] = procs.start(tactile_arm_cmd() + ['run', node] + ros_args, name=key)
    fifo = can_fifo()
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        seen = {}
        names = {f'{key}: scheduling' for key in runs}

        def reported():
            for msg in diags:
                for s in msg.status:
                    if s.name in names:
                        seen[s.name] = s
            return len(seen) == len(names)
        assert probe.spin_until(reported, UP), \
            {k: procs.log(p)[-1500:] for k, p in started.items()}
    threads = {key: _node_threads(p.pid, runs[key][0]) for key, p in started.items()}
    assert all(threads.values()), threads
    assert all(len(t) >= 4 for t in threads.values()), threads   # executor + DDS threads
    assert set(threads['controller_normal']) == {(0, 0)}
    levels = {name.split(':')[0]: s.level for name, s in seen.items()}
    assert levels['controller_normal'] == diag.OK
    assert seen['controller_normal: scheduling'].message == 'the normal scheduler'
    if fifo:
        assert set(threads['controller']) == {(os.SCHED_FIFO, 50)}, threads
        assert set(threads['camera']) == {(os.SCHED_FIFO, 20)}, threads
        assert set(levels.values()) == {diag.OK}
        assert seen['camera: scheduling'].message == 'SCHED_FIFO priority 20'
        assert 'threads under SCHED_FIFO priority 50' in procs.log(started['controller'])
    else:   # refused: said so, and every thread runs normally
        assert set(threads['controller']) == {(0, 0)} and set(threads['camera']) == {(0, 0)}
        assert levels['controller'] == levels['camera'] == diag.WARN
        assert 'needs CAP_SYS_NICE' in procs.log(started['controller'])
