"""The arm driver as a separate process, driven the way a user drives it: the CLI."""

import json
import math
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Float64MultiArray

from conftest import tactile_arm_cmd, wait_for_log
from ros_probe import GraphProbe
from tactile_arm.ros.qos import LATCHED

pytestmark = pytest.mark.process
COMMANDS = '/joint_velocity_controller/commands'
UP = 40.0   # s: discovery and start-up under load on a 2-core machine


def _start_driver(procs, *params):
    """An arm_driver, returned once it runs (its log line 'the world runs'), so that the
    commands a test starts next find its topics and services."""
    cmd = tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args']
    for p in params:
        cmd += ['-p', p]
    driver = procs.start(cmd, name='arm_driver')
    wait_for_log(procs, driver, ['the world runs'], UP)
    return driver


def _diag_values(msgs, name):
    for msg in reversed(msgs):
        for st in msg.status:
            if st.name == name:
                return {kv.key: kv.value for kv in st.values}, st
    return None, None


def test_echo_joint_states_and_clock_then_command_a_motion(procs):
    driver = _start_driver(procs, 'publish_clock:=true')
    echo = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/joint_states', '--once',
                                          '--timeout', str(UP)], timeout=UP + 20)
    assert echo.returncode == 0, echo.stderr
    msg = yaml.safe_load(echo.stdout.split('---')[0])
    assert msg['name'][0] == 'shoulder_pan_joint' and len(msg['position']) == 6
    assert msg['position'][1] == pytest.approx(-1.590, abs=1e-3)
    clock = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/clock', '--once', '--field',
                                           'clock.sec', '--timeout', str(UP)], timeout=UP + 20)
    assert clock.returncode == 0, clock.stderr
    assert int(clock.stdout.split('---')[0].strip()) >= 0

    # command joint 1 away from the fixture for 1.5 s at 100 Hz, as a user would
    pub = procs.start(tactile_arm_cmd() + ['topic', 'pub', COMMANDS,
                                           'std_msgs/msg/Float64MultiArray',
                                           '{data: [-0.3, 0, 0, 0, 0, 0]}', '-r', '100',
                                           '-t', '150', '--wait-matching', str(UP)],
                      name='pub')
    assert pub.wait(UP + 20) == 0, procs.log(pub)
    after = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/joint_states', '--once',
                                           '--field', 'position[0]', '--timeout', str(UP)],
                      timeout=UP + 20)
    q1 = float(after.stdout.split('---')[0].strip())
    assert q1 < -0.2, f'joint 1 did not follow the command: q1={q1}'
    assert driver.poll() is None
    assert procs.stop(driver, signal.SIGTERM) == 0, procs.log(driver)


def test_protective_stop_latches_ignores_commands_and_resets_by_service(procs):
    driver = _start_driver(procs, 'link:=stiff', 'max_contact_force_N:=20.0')
    with GraphProbe() as probe:
        stop = []
        probe.node.create_subscription(Bool, '/arm_driver/protective_stop', stop.append, LATCHED)
        states = probe.collect(JointState, '/joint_states')
        pub = probe.publisher(Float64MultiArray, COMMANDS)
        assert probe.spin_until(lambda: states and stop, UP), procs.log(driver)
        assert stop[-1].data is False
        deadline = time.monotonic() + UP
        while not stop[-1].data and time.monotonic() < deadline:   # toward the fixture
            pub.publish(Float64MultiArray(data=[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]))
            probe.spin_for(0.005)
        assert stop[-1].data is True, 'the protective stop did not latch'
        # the arm at rest in the probe's stream (its newest state may predate the latch)
        assert probe.spin_until(lambda: abs(states[-1].velocity[0]) < 1e-3, 10.0), \
            states[-1].velocity[0]
        q_latched = states[-1].position[0]
        for _ in range(100):                          # commands are ignored while latched
            pub.publish(Float64MultiArray(data=[0.3, 0.0, 0.0, 0.0, 0.0, 0.0]))
            probe.spin_for(0.005)
        assert states[-1].position[0] == pytest.approx(q_latched, abs=2e-3), \
            states[-1].position[0] - q_latched
    reset = procs.run(tactile_arm_cmd() + ['service', 'call', '/arm_driver/reset_protective_stop',
                                           'std_srvs/srv/Trigger'], timeout=UP + 20)
    assert reset.returncode == 0, reset.stderr
    answer = yaml.safe_load(reset.stdout)
    assert answer['success'] is True and 'contact force' in answer['message']
    echo = procs.run(tactile_arm_cmd() + ['topic', 'echo', '/arm_driver/protective_stop',
                                          '--once', '--field', 'data', '--timeout', str(UP)],
                     timeout=UP + 20)
    assert echo.stdout.split('---')[0].strip() == 'False'
    assert driver.poll() is None


def test_a_momentum_limit_set_at_run_time_stops_a_free_motion_and_says_why(procs):
    """The UR's momentum limit (sim/ur_safety.py): off by default; set with ``param set``, it
    stops the arm moving through free space (no contact) once |p| passes it."""
    driver = _start_driver(procs, 'link:=stiff')
    with GraphProbe() as probe:
        stop = []
        probe.node.create_subscription(Bool, '/arm_driver/protective_stop', stop.append, LATCHED)
        pub = probe.publisher(Float64MultiArray, COMMANDS)
        assert probe.spin_until(lambda: stop, UP), procs.log(driver)
        away = Float64MultiArray(data=[-0.4, 0.0, 0.0, 0.0, 0.0, 0.0])   # from the fixture
        for _ in range(100):            # 0.5 s at 0.4 rad/s: about 1 kg m/s, no stop
            pub.publish(away)
            probe.spin_for(0.005)
        assert stop[-1].data is False, 'stopped with no momentum limit set'
        pub.publish(Float64MultiArray(data=[0.0] * 6))
        probe.spin_for(0.3)
        setp = procs.run(tactile_arm_cmd() + ['param', 'set', '/arm_driver',
                                              'max_momentum_kg_m_s', '0.3'], timeout=UP + 20)
        assert setp.returncode == 0, setp.stderr
        deadline = time.monotonic() + UP
        while not stop[-1].data and time.monotonic() < deadline:
            pub.publish(away)
            probe.spin_for(0.005)
        assert stop[-1].data is True, 'the momentum limit did not stop the arm'
    reset = procs.run(tactile_arm_cmd() + ['service', 'call', '/arm_driver/reset_protective_stop',
                                           'std_srvs/srv/Trigger'], timeout=UP + 20)
    assert reset.returncode == 0, reset.stderr
    answer = yaml.safe_load(reset.stdout)
    assert answer['success'] is True and '(momentum ' in answer['message'], answer
    assert 'kg m/s > 0.30 kg m/s' in answer['message']
    assert driver.poll() is None


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_topic_echo_and_hz_end_quietly_on_a_signal(procs, sig):
    """A user stops a watching command with Ctrl-C or a kill: exit 0, no traceback (rclpy's
    signal handler raised ExternalShutdownException through the loop on SIGTERM)."""
    driver = _start_driver(procs)
    echo = procs.start(tactile_arm_cmd() + ['topic', 'echo', '/joint_states', '--field',
                                            'position[0]'], name='echo')
    hz = procs.start(tactile_arm_cmd() + ['topic', 'hz', '/joint_states'], name='hz')
    deadline = time.monotonic() + UP
    while time.monotonic() < deadline and not (
            '---' in procs.log(echo) and 'average rate' in procs.log(hz)):
        time.sleep(0.2)
    assert '---' in procs.log(echo), procs.log(echo) + procs.log(driver)
    assert 'average rate' in procs.log(hz), procs.log(hz)
    for proc in (echo, hz):
        assert procs.stop(proc, sig) == 0, procs.log(proc)[-2000:]
        assert 'Traceback' not in procs.log(proc), procs.log(proc)[-2000:]


def test_bad_commands_are_refused_and_counted(procs):
    driver = _start_driver(procs, 'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        states = probe.collect(JointState, '/joint_states')
        pub = probe.publisher(Float64MultiArray, COMMANDS)
        assert probe.spin_until(lambda: states and diags, UP), procs.log(driver)
        assert probe.spin_until(lambda: pub.get_subscription_count() > 0, UP)
        q0 = list(states[-1].position)

        def counted():
            values, _ = _diag_values(diags, 'arm_driver: commands')
            return values and int(values['wrong_length']) >= 20 and \
                int(values['non_finite']) >= 40

        deadline = time.monotonic() + UP
        while not counted() and time.monotonic() < deadline:
            # paced: a reliable keep-last queue may drop a burst on a loaded machine, and the
            # test is about what the driver does with each command that reaches it
            pub.publish(Float64MultiArray(data=[0.5, 0.0, 0.0]))                  # too short
            pub.publish(Float64MultiArray(data=[math.nan, 0.0, 0.0, 0.0, 0.0, 0.0]))
            pub.publish(Float64MultiArray(data=[math.inf, 0.0, 0.0, 0.0, 0.0, 0.0]))
            probe.spin_for(0.03)
        assert counted(), _diag_values(diags, 'arm_driver: commands')
        values, status = _diag_values(diags, 'arm_driver: commands')
        assert status.level == status.WARN
        assert int(values['accepted']) == 0
        assert states[-1].position == pytest.approx(q0, abs=1e-6)   # nothing moved
        values, status = _diag_values(diags, 'arm_driver: skin region')   # the default
        assert values['skin_region'] == 'gauge' and int(values['soft_nodes']) == 130
        assert int(values['contacts_outside']) == 0 and status.level == status.OK
    assert driver.poll() is None
    assert 'refused' in procs.log(driver)


def test_bad_parameters_are_refused_with_a_reason(procs):
    bad = procs.run(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                         'physics_rate_hz:=-5.0'], timeout=UP + 20)
    assert bad.returncode == 2
    assert 'physics_rate_hz' in bad.stdout + bad.stderr
    wrong = procs.run(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                           'scenario:=mars'], timeout=UP + 20)
    assert wrong.returncode == 2
    assert 'mars' in wrong.stdout + wrong.stderr and 'not one of' in wrong.stdout + wrong.stderr

    driver = _start_driver(procs)
    ok = procs.run(tactile_arm_cmd() + ['param', 'set', '/arm_driver', 'max_contact_force_N',
                                        '50.0'], timeout=UP + 20)
    assert ok.returncode == 0, ok.stderr
    refused = procs.run(tactile_arm_cmd() + ['param', 'set', '/arm_driver',
                                             'max_contact_force_N', '-5.0'], timeout=UP + 20)
    assert refused.returncode == 1
    assert 'max_contact_force_N' in refused.stderr
    ro = procs.run(tactile_arm_cmd() + ['param', 'set', '/arm_driver', 'scenario',
                                        'whole_arm_4dof'], timeout=UP + 20)
    assert ro.returncode == 1 and 'read-only' in ro.stderr
    got = procs.run(tactile_arm_cmd() + ['param', 'get', '/arm_driver', 'max_contact_force_N'],
                    timeout=UP + 20)
    assert float(got.stdout.strip()) == 50.0
    assert driver.poll() is None


def _lockstep_run(procs, steps: int):
    """Lockstep driver + a state-feedback commander in this process; returns the states."""
    driver = _start_driver(procs, 'mode:=lockstep', 'lockstep_steps_per_command:=2',
                           'lockstep_timeout_s:=5.0', 'publish_clock:=true')
    with GraphProbe() as probe:
        states = []
        pub = probe.publisher(Float64MultiArray, COMMANDS, depth=100)

        def on_state(msg):
            stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
            if states and stamp <= states[-1][:2]:
                return                   # the state announced again while waiting
            states.append(stamp + (tuple(msg.position), tuple(msg.velocity)))
            # a command per state (2 physics steps each), a function of the state
            q1, qd1 = msg.position[0], msg.velocity[0]
            pub.publish(Float64MultiArray(
                data=[0.25 - 0.5 * q1 - 0.01 * qd1, 0.0, 0.0, 0.0, 0.0, 0.0]))
        # the driver hears the commander before its first state is answered (a command sent
        # before the match is lost, and the state announced again is not answered twice)
        assert probe.spin_until(lambda: pub.get_subscription_count() > 0, UP), \
            procs.log(driver)[-2000:]
        probe.node.create_subscription(JointState, '/joint_states', on_state, 100)
        assert probe.spin_until(lambda: len(states) >= steps, 120.0), \
            f'{len(states)} states; ' + procs.log(driver)[-2000:]
    procs.stop(driver)
    return states[:steps]


def test_lockstep_runs_are_bit_identical(procs):
    first = _lockstep_run(procs, 600)
    second = _lockstep_run(procs, 600)
    assert first[-1][2][0] > 0.02          # the commander moved joint 1
    assert first[0][:2] == (0, 0) and second[0][:2] == (0, 0)   # both start at t = 0
    for a, b in zip(first, second):
        assert a == b, f'runs differ at sim time {a[:2]}'


def test_clock_and_sim_time_advance_in_real_time(procs):
    driver = _start_driver(procs, 'publish_clock:=true', 'diagnostics_period_s:=0.5')
    with GraphProbe() as probe:
        clocks = probe.collect(Clock, '/clock')
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        assert probe.spin_until(lambda: len(clocks) > 10, UP), procs.log(driver)
        t0 = time.monotonic()
        c0 = clocks[-1].clock.sec + clocks[-1].clock.nanosec * 1e-9
        probe.spin_for(3.0)                 # the window measured
        c1 = clocks[-1].clock.sec + clocks[-1].clock.nanosec * 1e-9
        rtf = (c1 - c0) / (time.monotonic() - t0)
        n = len(diags)
        assert probe.spin_until(lambda: len(diags) > n + 2, UP), len(diags)
        values, _ = _diag_values(diags, 'arm_driver: loop')
    # real-time paced: never faster than the wall clock; slower only when the machine is busy
    # (the bench reports the figure). The driver's own figure over a diagnostics period is the
    # bound; the probe's, from the newest /clock it holds, is off by its lag at either end of
    # the window (165 ms once: 1.055), so it only shows that time advances
    assert 0.2 < float(values['real_time_factor']) < 1.02, values
    assert 0.2 < rtf < 1.2, rtf


def test_system_clock_stamps_at_500_hz_and_no_clock_by_default(procs):
    """A driver like a real robot's: stamps from the system clock, the UR5e's 500 Hz joint
    states, no /clock; a slowed-down run without sim time is refused with the reason."""
    driver = _start_driver(procs)
    with GraphProbe() as probe:
        states = probe.collect(JointState, '/joint_states')
        assert probe.spin_until(lambda: len(states) > 10, UP), procs.log(driver)
        first, t0 = len(states), time.monotonic()
        probe.spin_for(3.0)
        stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                           for m in states[first:]])
        wall = time.monotonic() - t0
        assert abs(stamps[-1] - time.time()) < 0.5, stamps[-1] - time.time()
        steps = np.diff(stamps)
        assert (steps > 0).all()
        assert np.median(steps) == pytest.approx(0.002, abs=1e-6)   # 500 Hz stamps
        # counted over the stamps' own span: over the probe's wall window its backlog at
        # either end counts (1586 states in 3.0 s once)
        span = stamps[-1] - stamps[0]
        assert wall > 2.0 and 0.5 * 500 * span < len(stamps) <= 500 * span + 2, \
            (len(stamps), span, wall)
        assert '/clock' not in dict(probe.node.get_topic_names_and_types())
    slow = procs.run(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                          'real_time_factor:=0.5'], timeout=UP + 20)
    assert slow.returncode == 2 and 'needs publish_clock:=true' in slow.stderr + slow.stdout
    lockstep = procs.run(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                              'mode:=lockstep'], timeout=UP + 20)
    assert lockstep.returncode == 2
    assert 'mode lockstep needs publish_clock:=true' in lockstep.stderr + lockstep.stdout
    assert driver.poll() is None


def test_a_dead_commander_is_a_warning_and_the_protective_stop_is_start_time_only(procs):
    driver = _start_driver(procs, 'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        pub = probe.publisher(Float64MultiArray, COMMANDS)
        assert probe.spin_until(lambda: pub.get_subscription_count() > 0, UP), \
            procs.log(driver)

        def status(name='arm_driver: commands'):
            return _diag_values(diags, name)[1]
        assert probe.spin_until(lambda: status() is not None, UP)
        assert status().level == status().WARN and 'waiting for a first command' in \
            status().message
        end = time.monotonic() + UP                        # a live commander at 200 Hz
        while time.monotonic() < end and not (status().level == status().OK
                                              and status().message == 'ok'):
            pub.publish(Float64MultiArray(data=[0.0] * 6))
            probe.spin_for(0.005)
        assert status().level == status().OK and status().message == 'ok', status().message
        n = len(diags)
        assert probe.spin_until(lambda: len(diags) > n + 4, 10.0)   # the commander died
        assert status().level == status().WARN
        assert 'stale: no command for more than 50 ms' in status().message, status().message
        assert status('arm_driver: protective stop').message == 'clear'
        # a safety function is not switched off at run time
        off = procs.run(tactile_arm_cmd() + ['param', 'set', '/arm_driver', 'protective_stop',
                                             'false'], timeout=UP + 20)
        assert off.returncode == 1 and 'read-only' in off.stderr, off.stdout + off.stderr
        assert procs.stop(driver) == 0
        # only at start, and then said: a warning and /diagnostics
        unsafe = _start_driver(procs, 'protective_stop:=false', 'diagnostics_period_s:=0.2')
        n = len(diags)
        assert probe.spin_until(lambda: len(diags) > n + 2 and 'DISABLED' in (
            status('arm_driver: protective stop').message), UP), procs.log(unsafe)
        assert status('arm_driver: protective stop').level == status().WARN
    assert 'protective_stop is false: the arm does NOT stop' in procs.log(unsafe)
    assert unsafe.poll() is None


def test_bench_flood_runs_and_counts_the_refused_flood(procs, tmp_path):
    """`tactile-arm bench flood` as a user runs it (short): its figures come from the driver's
    own counts; the real-time figures are the benchmark's to print, not this test's."""
    out = tmp_path / 'flood.json'
    run = procs.run(tactile_arm_cmd() + ['bench', 'flood', '--duration', '3', '--rate', '1000',
                                         '--kinds', 'nan', 'valid', '--json', str(out)],
                    timeout=UP + 60)
    assert run.returncode == 0, run.stdout + run.stderr
    kinds = json.loads(out.read_text())['kinds']
    assert kinds['nan']['refused'] > 100 and kinds['nan']['accepted'] == 0, kinds
    assert kinds['valid']['accepted'] > 100 and kinds['valid']['refused'] == 0, kinds
    assert kinds['nan']['flood_rate_hz'] > 500
    assert 'driver RTF mean' in run.stdout


def test_a_controller_holds_zero_velocity_on_two_interleaved_joint_state_streams(procs):
    """Issue 11 item 7, the consumer's half: two /joint_states streams (a second driver on the
    domain; here a probe with another arm, 10 s behind this one's clock) make the controller
    hold zero velocity with an ERROR naming the publishers."""
    first = _start_driver(procs)
    controller = procs.start(tactile_arm_cmd() + [
        'run', 'admittance_controller', '--ros-args', '-p', 'diagnostics_period_s:=0.2',
        '-r', '/contact/wrench:=/ground_truth/contact_wrench',
        '-r', '/contact/point:=/ground_truth/contact_point'], name='controller')
    with GraphProbe() as probe:
        states = probe.collect(JointState, '/joint_states')
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        commands = probe.collect(JointState, '/admittance_controller/commanded_velocity')
        operator = probe.publisher(Float64MultiArray, '/teleop/joint_velocity')
        away = Float64MultiArray(data=[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0])

        def moving():
            operator.publish(away)
            return len(states) > 10 and commands and commands[-1].velocity[0] < -0.05
        assert probe.spin_until(moving, UP), procs.log(controller)
        assert probe.spin_until(
            lambda: _diag_values(diags, 'admittance_controller: inputs')[1] is not None, UP)
        values, status = _diag_values(diags, 'admittance_controller: inputs')
        assert status.level == status.OK, status.message
        pub = probe.publisher(JointState, '/joint_states')
        names = list(states[-1].name)

        def interleave_until(predicate, timeout: float) -> bool:
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                other = JointState(name=names, position=[0.3] * 6, velocity=[0.0] * 6,
                                   effort=[0.0] * 6)
                ns = probe.node.get_clock().now().nanoseconds - 10 * 10 ** 9
                other.header.stamp.sec, other.header.stamp.nanosec = divmod(ns, 10 ** 9)
                pub.publish(other)
                operator.publish(away)                 # the operator still asks to move
                probe.spin_for(0.01)
                if predicate():
                    return True
            return False

        def held() -> bool:
            # the second publisher is seen at discovery, and the hold's message names both
            # (a node's name can come after its endpoint: named again at each diagnostics
            # period); the time jumps of the interleaved stream are the check behind it
            values, status = _diag_values(diags, 'admittance_controller: inputs')
            return (status is not None and status.level == status.ERROR
                    and int(values['joint_states_two_publishers'])
                    + int(values['joint_states_two_sources']) > 10
                    and ('/joint_states has 2 publishers' in status.message
                         and '/arm_driver' in status.message
                         and probe.node.get_name() in status.message
                         or 'two drivers on one domain' in status.message))
        assert interleave_until(held, UP), _diag_values(diags, 'admittance_controller: inputs')
        n = len(commands)
        assert interleave_until(lambda: len(commands) > n + 20, 10.0), (n, len(commands))
        assert all(not any(c.velocity) for c in commands[n + 5:]), \
            [list(c.velocity) for c in commands[n:] if any(c.velocity)][:5]      # held at zero
    assert controller.poll() is None and first.poll() is None


def _second_driver_cmd(how: str):
    """A second arm_driver as a user starts one: ``tactile-arm run``, ``tactile-arm launch``
    (the whole graph), or the installed executable itself, which is what ``ros2 run
    tactile_arm arm_driver`` executes (``<prefix>/lib/tactile_arm/arm_driver``)."""
    if how == 'run':
        return tactile_arm_cmd() + ['run', 'arm_driver']
    if how == 'launch':
        return tactile_arm_cmd() + ['launch', 'ur5e_taclink', '--color', 'never']
    exe = Path(sys.prefix) / 'lib' / 'tactile_arm' / 'arm_driver'
    assert exe.is_file(), f'{exe}: the ament layout is not installed'
    # the environment of a sourced install: its prefix on AMENT_PREFIX_PATH
    return ['env', f'AMENT_PREFIX_PATH={sys.prefix}', str(exe)]


@pytest.mark.parametrize('how', ['run', 'launch', 'ros2_run_executable'])
def test_a_second_driver_on_the_domain_refuses_to_run_however_it_is_started(procs, how):
    """A second arm_driver, started with the default
    check (exclusive_check_s 1 s) while one has run for a while, exits 2 naming it and the
    first runs on. It is seen by the start gate's graph check or by the first driver's claim
    (sim/driver_claim.py), whichever discovery delivers first."""
    first = _start_driver(procs)
    with GraphProbe() as probe:
        states = probe.collect(JointState, '/joint_states')
        assert probe.spin_until(lambda: len(states) > 500, UP), procs.log(first)
        second = procs.start(_second_driver_cmd(how), name='second')
        end = time.monotonic() + 90.0
        while second.poll() is None and time.monotonic() < end:
            probe.spin_for(0.1)
        log = procs.log(second)
        assert second.poll() == (1 if how == 'launch' else 2), log
        assert ('cannot start: /joint_states already has a publisher' in log
                or 'cannot start: another arm driver' in log
                or 'cannot run on: another arm driver' in log), log
        assert '/arm_driver' in log and 'Traceback' not in log, log
        if how == 'launch':
            assert 'node arm_driver died with exit code 2' in log, log
        count = len(states)
        assert probe.spin_until(lambda: len(states) > count + 50, 10.0)    # the first runs on
        assert {s.header.frame_id for s in states} <= {states[0].header.frame_id}
    assert first.poll() is None
    assert 'holding at t = 0' not in procs.log(first)
