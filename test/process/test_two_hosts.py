"""Two hosts over DDS: the robot (driver, sensing, controller) and the operator station (teleop).

The test makes two network namespaces joined by a veth pair, with addresses of its own from
198.18.0.0/15 (RFC 2544's benchmarking range) that exist only inside them, and runs each side
with ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` (so shared memory does not short-cut the link),
``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` and ``ROS_STATIC_PEERS`` naming the other side.
``tc netem`` is missing from this kernel: the link is cut with ``ip link set ... down`` (every
packet lost both ways) and brought back with ``up``. docs/architecture.md ("Two hosts") has the
set-up and what protects the graph.
"""

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List

import pytest

from conftest import tactile_arm_cmd, wait_for_log

pytestmark = pytest.mark.process
ROOT = Path(__file__).resolve().parents[2]
PROBE = Path(__file__).resolve().parent / 'netns_probe.py'
ROBOT_IP, OPERATOR_IP = '198.18.231.1', '198.18.231.2'
CUT_S = 2.0
STAMP_LAG_S = 0.15                  # s: how far a command's stamp can trail the wall clock
UP = 90.0                           # s: five nodes start on two cores, discovery over UDP


def _ip(*args: str) -> None:
    out = subprocess.run(['ip', *args], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, f'ip {" ".join(args)}: {out.stderr}'


@dataclass
class Hosts:
    robot: str
    operator: str
    robot_link: str
    operator_link: str

    def on(self, side: str, peer: str, cmd: List[str]) -> List[str]:
        """``cmd`` run in namespace ``side`` as a host of the two-host set-up."""
        return ['ip', 'netns', 'exec', side, 'env', 'FASTDDS_BUILTIN_TRANSPORTS=UDPv4',
                'ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET', f'ROS_STATIC_PEERS={peer}'] + cmd

    def robot_cmd(self, cmd: List[str]) -> List[str]:
        return self.on(self.robot, OPERATOR_IP, cmd)

    def operator_cmd(self, cmd: List[str]) -> List[str]:
        return self.on(self.operator, ROBOT_IP, cmd)

    bridge: str = ''                # bridged_hosts: the namespace of the bridge between them

    def link(self, up: bool) -> None:
        if self.bridge:     # the operator's port joins or leaves the bridge; carriers stay up
            _ip('-n', self.bridge, 'link', 'set', f'{self.operator_link}b',
                *(('master', 'br0') if up else ('nomaster',)))
            return
        _ip('-n', self.operator, 'link', 'set', self.operator_link, 'up' if up else 'down')


@pytest.fixture
def two_hosts():
    if os.geteuid() != 0:
        pytest.skip('network namespaces need root (CI runs as root)')
    tag = str(os.getpid() % 100000)
    hosts = Hosts(f'ta_robot_{tag}', f'ta_operator_{tag}', f'tar{tag}', f'tao{tag}')
    _ip('netns', 'add', hosts.robot)
    try:
        _ip('netns', 'add', hosts.operator)
        _ip('link', 'add', hosts.robot_link, 'type', 'veth', 'peer', 'name', hosts.operator_link)
        for ns, link, address in ((hosts.robot, hosts.robot_link, ROBOT_IP),
                                  (hosts.operator, hosts.operator_link, OPERATOR_IP)):
            _ip('link', 'set', link, 'netns', ns)
            _ip('-n', ns, 'addr', 'add', f'{address}/24', 'dev', link)
            _ip('-n', ns, 'link', 'set', link, 'up')
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
        yield hosts
    finally:
        for ns in (hosts.operator, hosts.robot):     # the veth pair goes with them
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True, timeout=30)


@pytest.fixture
def bridged_hosts():
    """The two hosts joined through a bridge in a third namespace: ``link(False)`` takes the
    operator's port off the bridge, so no packet crosses while both hosts' interfaces stay up
    with their addresses and routes (a process started then binds as on a working network)."""
    if os.geteuid() != 0:
        pytest.skip('network namespaces need root (CI runs as root)')
    tag = str(os.getpid() % 100000)
    hosts = Hosts(f'tb_robot_{tag}', f'tb_operator_{tag}', f'tbr{tag}', f'tbo{tag}',
                  bridge=f'tb_bridge_{tag}')
    made = []
    try:
        for ns in (hosts.robot, hosts.operator, hosts.bridge):
            _ip('netns', 'add', ns)
            made.append(ns)
        _ip('-n', hosts.bridge, 'link', 'add', 'br0', 'type', 'bridge')
        _ip('-n', hosts.bridge, 'link', 'set', 'br0', 'up')
        for ns, link, address in ((hosts.robot, hosts.robot_link, ROBOT_IP),
                                  (hosts.operator, hosts.operator_link, OPERATOR_IP)):
            port = f'{link}b'
            _ip('link', 'add', link, 'type', 'veth', 'peer', 'name', port)
            _ip('link', 'set', link, 'netns', ns)
            _ip('link', 'set', port, 'netns', hosts.bridge)
            _ip('-n', hosts.bridge, 'link', 'set', port, 'master', 'br0')
            _ip('-n', hosts.bridge, 'link', 'set', port, 'up')
            _ip('-n', ns, 'addr', 'add', f'{address}/24', 'dev', link)
            _ip('-n', ns, 'link', 'set', link, 'up')
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
        yield hosts
    finally:
        for ns in reversed(made):                   # the veth pairs go with them
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True, timeout=30)


class Events:
    """The robot-side probe's JSON lines, read from its log as they come."""

    def __init__(self, procs, proc) -> None:
        self.procs, self.proc = procs, proc
        self.all: List[Dict] = []
        self._read = 0

    def update(self) -> List[Dict]:
        text = self.procs.log(self.proc)
        lines = text[self._read:].split('\n')
        complete = lines[:-1]
        self._read += sum(len(line) + 1 for line in complete)
        for line in complete:
            if line.startswith('{'):
                self.all.append(json.loads(line))
        return self.all

    def wait(self, predicate, timeout: float, what: str) -> Dict:
        end = time.monotonic() + timeout
        seen = 0
        while time.monotonic() < end:
            events = self.update()
            for e in events[seen:]:
                if predicate(e):
                    return e
            seen = len(events)
            assert self.proc.poll() is None, self.procs.log(self.proc)[-2000:]
            time.sleep(0.05)
        pytest.fail(f'{what}: not seen in {timeout:g} s')

    def of(self, kind: str, after: float = 0.0, before: float = float('inf')) -> List[Dict]:
        return [e for e in self.update() if e['kind'] == kind and after <= e['t'] < before]


def test_operator_station_and_robot_on_two_hosts_cut_link_stops_the_arm(two_hosts, procs,
                                                                         tmp_path):
    h = two_hosts
    launch = procs.start(h.robot_cmd(tactile_arm_cmd() + ['launch', 'ur5e_taclink']),
                         name='robot')
    probe = procs.start(h.robot_cmd([sys.executable, str(PROBE), '600']), name='probe')
    events = Events(procs, probe)
    events.wait(lambda e: e['kind'] == 'mode', UP, 'the controller on the robot host')
    events.wait(lambda e: e['kind'] == 'state', UP, 'joint states on the robot host')

    # 1. the collision demo across the link: the operator drives joint 1 into the gauge
    toward = ROOT / 'config' / 'teleop_profiles' / 'toward_fixture_0p2.yaml'
    teleop = procs.start(h.operator_cmd(tactile_arm_cmd() + [
        'run', 'teleop', '--ros-args', '-p', f'profile_file:={toward}']), name='teleop')
    events.wait(lambda e: e['kind'] == 'operator', UP, 'the operator on the robot host')
    events.wait(lambda e: e['kind'] == 'mode' and e['mode'] == 'reactive', 60.0,
                'the reaction to the gauge, driven from the operator host')
    events.wait(lambda e: e['kind'] == 'command' and e['qd1'] < -0.01, 20.0,
                'the arm backing off the gauge')
    procs.stop(teleop)
    clear = procs.run(h.robot_cmd(tactile_arm_cmd() + [
        'service', 'call', '/admittance_controller/clear', 'std_srvs/srv/Trigger',
        '--timeout', '50']), timeout=70)
    assert clear.returncode == 0, clear.stdout + clear.stderr
    events.wait(lambda e: e['kind'] == 'mode' and e['mode'] == 'pass_through', 20.0,
                'pass-through after ~/clear')

    # 2. the operator drives joint 1 away from the gauge; the link is cut for 2 s
    away = tmp_path / 'away.yaml'
    away.write_text('type: constant_speed\nname: away\nn_joints: 6\njoint: 0\nspeed: -0.2\n'
                    'start_time: 0.0\nramp: 0.0\nduration: .inf\n')
    teleop = procs.start(h.operator_cmd(tactile_arm_cmd() + [
        'run', 'teleop', '--ros-args', '-p', f'profile_file:={away}']), name='teleop_away')
    moving = events.wait(lambda e: e['kind'] == 'state' and e['qd1'] < -0.19, UP,
                         'the arm following the operator away from the gauge')
    time.sleep(1.0)
    cutting = time.time()
    h.link(up=False)
    cut = time.time()           # `ip link set down` has returned: the link is down
    time.sleep(CUT_S)
    restored = time.time()
    h.link(up=True)
    back = events.wait(lambda e: e['kind'] == 'command' and e['stamp'] > restored
                       and e['qd1'] < -0.19, 30.0, 'the arm following the operator again')
    # the probe lags on a loaded machine: let it print what it holds up to 0.5 s after that
    events.wait(lambda e: e['kind'] == 'state' and e['stamp'] > back['stamp'] + 0.5, 30.0,
                'the probe catching up')
    events.wait(lambda e: e['kind'] == 'operator' and e['t'] > restored, 30.0,
                'the operator heard again')
    assert teleop.poll() is None and launch.poll() is None

    before_cut = [e['t'] for e in events.of('operator', moving['t'], cut)]
    # The times of the arm's own messages are their stamps: a command carries the stamp of the
    # joint state it answers, the driver's step on its paced clock. Under load a step runs late
    # (the driver catches up to 50 steps, 50 ms, at once) and the controller takes it late, so
    # the command that answers the operator's first message after the link came back can carry
    # a stamp before `restored` (once in CI: -0.2 rad/s stamped 14 ms before it, after 1 s of
    # zeros). The window ends STAMP_LAG_S before the link came back.
    commands = [e for e in events.of('command', cut - 1.0)
                if e['stamp'] < restored - STAMP_LAG_S]
    # The held zero is the one after the last non-zero command before the link came back.
    # Messages that crossed before the link went down can still be acted on after `cut` on a
    # loaded machine (`ip link set down` takes 10-33 ms, and the whole machine stalls for tens
    # of ms now and then), so an earlier zero followed by one of them is not a crossing.
    moving_stamps = [e['stamp'] for e in commands if abs(e['qd1']) >= 1e-9]
    last_moving = max(moving_stamps) if moving_stamps else cut - 1.0
    zeros = [e['stamp'] for e in commands if e['stamp'] > last_moving and abs(e['qd1']) < 1e-9]
    operators = [e['t'] for e in events.of('operator', cut - 1.0) if e['t'] < restored]
    seen = [(round(e['stamp'] - cut, 3), round(e['qd1'], 3)) for e in commands[-12:]]
    assert zeros, ('the arm was never commanded to zero during the cut: '
                   f'{len(commands)} commands seen from 1 s before the cut, the last (s after '
                   f'the cut, qd1): {seen}; operator messages seen then (s after the cut): '
                   f'{[round(t - cut, 3) for t in operators[-6:]]}; the cut lasted '
                   f'{restored - cut:.3f} s')
    zero = min(zeros)
    rest = min(e['stamp'] for e in events.of('state', cut - 1.0)
               if zero <= e['stamp'] < restored and abs(e['qd1']) < 0.005)
    operator_back = min(e['t'] for e in events.of('operator', restored))
    last_operator = (f'{1e3 * (cut - max(before_cut)):.1f} ms' if before_cut else 'n/a')
    figures = (f'cut -> commanded zero {1e3 * (zero - cut):.1f} ms (`ip link set down` took '
               f'{1e3 * (cut - cutting):.1f} ms; the last operator command reached the probe '
               f'{last_operator} before the cut), cut -> arm at rest '
               f'{1e3 * (rest - cut):.1f} ms; link up -> operator heard '
               f'{1e3 * (operator_back - restored):.0f} ms, -> arm follows '
               f'{1e3 * (back["stamp"] - restored):.0f} ms')
    print(figures)
    # Nothing crossed the cut link: from the zero on, the arm was held until the link came
    # back. The figures above are the measurement (3-18 ms to the zero on an idle machine: the
    # controller's 30 ms silence limit after the operator's last message); the bound here is
    # the test's, loose enough for a loaded CI machine (a 92 ms zero was seen under load) and
    # far inside the 2 s cut: a silence limit that did not hold would fail it.
    assert zero - cut <= 0.5, figures
    assert rest - cut <= 0.5 + 0.2, figures


def test_a_second_driver_discovered_only_after_both_run_stops_and_the_first_runs_on(
        bridged_hosts, procs):
    """Whatever the discovery timing: two drivers on one domain that cannot
    see each other at start (the link is down), so both pass the start gate's check and run.
    When the link comes up they discover each other; each reads the other's claim
    (sim/driver_claim.py) and the one that started later stops with exit 2 while the first
    runs on and logs the second as an ERROR."""
    h = bridged_hosts
    first = procs.start(h.robot_cmd(tactile_arm_cmd() + ['run', 'arm_driver']), name='first')
    wait_for_log(procs, first, ['the world runs'], UP)
    h.link(up=False)
    second = procs.start(h.operator_cmd(tactile_arm_cmd() + ['run', 'arm_driver']),
                         name='second')
    wait_for_log(procs, second, ['the world runs'], UP)     # alone at its start check
    time.sleep(1.0)
    assert second.poll() is None and first.poll() is None
    restored = time.time()
    h.link(up=True)
    try:
        second.wait(60.0)
    except subprocess.TimeoutExpired:
        pytest.fail('the second driver still runs 60 s after the link came up:\n'
                    + procs.log(second)[-3000:] + '\n--- first:\n' + procs.log(first)[-3000:])
    stopped = time.time()
    log = procs.log(second)
    assert second.returncode == 2, log[-3000:]
    assert 'cannot run on: another arm driver' in log and 'Traceback' not in log, log[-3000:]
    # the first logs the second only if the second's claim reached it before the second
    # stopped (it stops as soon as it reads the first's): reported, not required
    logged = 'a second arm driver' in procs.log(first)
    print(f'link up -> the second driver exited 2: {stopped - restored:.2f} s; the first '
          f'logged the second: {logged}')
    time.sleep(1.0)
    assert first.poll() is None, procs.log(first)[-3000:]
