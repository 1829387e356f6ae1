"""arm_driver + admittance_controller + teleop as separate processes, started as a user does.

The controller's contact input is remapped to the driver's ground truth (the total force on the
arm and its point), so these tests do not depend on the TacLink estimator.
"""

import collections
import math
import os
import pty
import select
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Empty, Float64MultiArray, String

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros.qos import LATCHED

pytestmark = pytest.mark.process
ROOT = Path(__file__).resolve().parents[2]
UP = 40.0   # s: discovery and start-up under load on a 2-core machine
PROFILE = ROOT / 'config' / 'teleop_profiles' / 'toward_fixture_0p2.yaml'
GROUND_TRUTH = ['-r', '/contact/wrench:=/ground_truth/contact_wrench',
                '-r', '/contact/point:=/ground_truth/contact_point']
AWAY = [-0.2, 0.0, 0.0, 0.0, 0.0, 0.0]


def _cmd(node, *params, ros_args=()):
    cmd = tactile_arm_cmd() + ['run', node, '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return cmd + list(ros_args)


def _start(procs, node, *params, ros_args=()):
    return procs.start(_cmd(node, *params, ros_args=ros_args), name=node)


class Watch:
    """Cheap running summaries of the streams (no lists of 500 Hz messages)."""

    def __init__(self, probe: GraphProbe) -> None:
        self.modes = []
        self.q1 = self.qd1 = math.nan
        self.t = 0.0
        self.stamp = None
        self.cmd = None
        self.cmd_min_engaged = math.inf
        self.gauge = 0.0
        self.gauge_peak = 0.0
        self.gauge_count = self.state_count = 0
        self.gauge_after_peak_min = math.inf
        self.stop = None
        self.diags = []
        self.trace = collections.deque(maxlen=600)     # (t, q1, qd1, mode): for failure messages
        node = probe.node
        node.create_subscription(String, '/admittance_controller/mode',
                                 lambda m: self.modes.append(m.data), LATCHED)
        node.create_subscription(Bool, '/arm_driver/protective_stop',
                                 lambda m: setattr(self, 'stop', m.data), LATCHED)
        node.create_subscription(JointState, '/joint_states', self.on_state, 100)
        node.create_subscription(JointState, '/admittance_controller/commanded_velocity',
                                 self.on_command, 100)
        node.create_subscription(WrenchStamped, '/ground_truth/gauge_wrench', self.on_gauge, 100)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diags.append, 100)

    @property
    def mode(self):
        return self.modes[-1] if self.modes else None

    def on_state(self, msg):
        self.state_count += 1
        self.q1, self.qd1 = msg.position[0], msg.velocity[0]
        self.stamp = msg.header.stamp          # an estimate is stamped like the state
        self.t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.trace.append((round(self.t, 4), round(self.q1, 5), round(self.qd1, 4), self.mode))

    def on_command(self, msg):
        self.cmd = list(msg.velocity)
        if self.mode in ('reactive', 'stopped'):
            self.cmd_min_engaged = min(self.cmd_min_engaged, msg.velocity[0])

    def on_gauge(self, msg):
        self.gauge_count += 1
        f = msg.wrench.force
        self.gauge = math.sqrt(f.x ** 2 + f.y ** 2 + f.z ** 2)
        if self.gauge > self.gauge_peak:
            self.gauge_peak = self.gauge
            self.gauge_after_peak_min = self.gauge
        self.gauge_after_peak_min = min(self.gauge_after_peak_min, self.gauge)

    def streams_seen(self) -> bool:
        """The probe receives the joint states and the gauge: a press from now on is seen
        (on a loaded machine a subscription can match seconds after the first one)."""
        return self.state_count > 0 and self.gauge_count > 0

    def status(self, name):
        for msg in reversed(self.diags):
            for st in msg.status:
                if st.name == name:
                    return st, {kv.key: kv.value for kv in st.values}
        return None, {}


def _collision_graph(procs, strategy, mode='realtime'):
    """Real time: the driver stamps with the system clock and the others react to the stamps;
    lockstep: sim time (the driver's /clock, use_sim_time)."""
    sim = mode == 'lockstep'
    driver = _start(procs, 'arm_driver', f'mode:={mode}', 'diagnostics_period_s:=0.5',
                    f'publish_clock:={str(sim).lower()}')
    controller = _start(procs, 'admittance_controller', f'use_sim_time:={str(sim).lower()}',
                        f'strategy:={strategy}', ros_args=GROUND_TRUTH)
    return driver, controller


def test_reactive_reverses_joint_1_on_contact_and_the_gauge_force_returns_to_zero(procs):
    driver, controller = _collision_graph(procs, 'reactive')
    with GraphProbe() as probe:
        w = Watch(probe)
        assert probe.spin_until(lambda: w.mode in ('pass_through', 'hold')
                                and w.streams_seen(), UP), \
            (w.mode, w.state_count, w.gauge_count, procs.log(controller) + procs.log(driver))
        teleop = _start(procs, 'teleop', f'profile_file:={PROFILE}')
        assert probe.spin_until(lambda: w.mode == 'reactive', UP), \
            procs.log(teleop) + procs.log(controller)
        assert probe.spin_until(lambda: w.cmd_min_engaged < -0.01, 20.0), w.cmd
        # the operator still pushes forward at 0.2 rad/s; the arm backs off and the force falls
        assert probe.spin_until(lambda: w.gauge_peak > 0.4 and w.gauge_after_peak_min < 0.1,
                                30.0), (w.gauge_peak, w.gauge_after_peak_min)
        assert w.gauge_peak < 5.0 and w.stop is False
        assert 'reactive' in w.modes and w.mode == 'reactive'   # latched until ~/clear
    log = procs.log(controller)
    assert 'pass_through -> reactive (engaged: f_c' in log
    assert driver.poll() is None and controller.poll() is None and teleop.poll() is None


def test_stop_strategy_halts_on_contact_in_lockstep(procs):
    # the driver in lockstep advances 2 steps per command: the controller closes the loop
    driver, controller = _collision_graph(procs, 'stop', mode='lockstep')
    with GraphProbe() as probe:
        w = Watch(probe)
        assert probe.spin_until(lambda: w.mode in ('pass_through', 'hold')
                                and w.streams_seen(), UP), \
            (w.mode, w.state_count, w.gauge_count, procs.log(controller) + procs.log(driver))
        teleop = _start(procs, 'teleop', 'use_sim_time:=true', f'profile_file:={PROFILE}')  # lockstep: sim time
        assert probe.spin_until(lambda: w.mode == 'stopped', UP), \
            procs.log(teleop) + procs.log(controller)
        assert probe.spin_until(lambda: abs(w.qd1) < 0.005, 20.0), w.qd1
        q_stopped, t_stopped = w.q1, w.t
        assert probe.spin_until(lambda: w.t > t_stopped + 0.5, 20.0)
        assert w.q1 == pytest.approx(q_stopped, abs=1e-3), \
            list(w.trace)[::10]                                # halted, at the fixture
        assert w.cmd == [0.0] * 6 and w.cmd_min_engaged == 0.0
        assert w.gauge > 0.1 and w.stop is False              # still touching: no retreat
        st, values = w.status('arm_driver: loop')
        assert st is not None and 'lockstep' in st.message
        assert values['lockstep_timeouts'] == '0'              # every step was commanded
    assert driver.poll() is None and controller.poll() is None


def test_fail_safe_on_a_silent_estimate_and_nan_never_moves_the_arm(procs):
    driver = _start(procs, 'arm_driver', 'link:=stiff')
    controller = _start(procs, 'admittance_controller', 'link:=stiff',
                        'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        w = Watch(probe)
        wrench_pub = probe.publisher(WrenchStamped, '/contact/wrench')
        teleop_pub = probe.publisher(Float64MultiArray, '/teleop/joint_velocity')

        def run(until, timeout, force=(0.0, 0.0, 0.0)):
            """Operator away from the fixture at 0.2 rad/s; the estimate at ~100 Hz (or not)."""
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                teleop_pub.publish(Float64MultiArray(data=AWAY))
                if force is not None:     # no contact: no point; stamped as the arm's state
                    msg = WrenchStamped()
                    msg.header.frame_id, msg.header.stamp = 'world', w.stamp
                    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = force
                    wrench_pub.publish(msg)
                probe.spin_for(0.01)
                if until():
                    return True
            return until()

        assert probe.spin_until(lambda: w.mode is not None and w.t > 0.0, UP), \
            procs.log(controller) + procs.log(driver)
        assert run(lambda: w.mode == 'pass_through' and w.qd1 < -0.15, UP), \
            (w.mode, w.qd1, procs.log(controller))
        # the estimate goes silent while the arm moves: zero command, ERROR on /diagnostics
        assert run(lambda: w.mode == 'fail_safe', 10.0, force=None), procs.log(controller)
        assert run(lambda: w.cmd == [0.0] * 6 and abs(w.qd1) < 0.005, 10.0, force=None)

        def error():
            st, values = w.status('admittance_controller: contact estimate')
            return st is not None and st.level == st.ERROR and values['fail_safe'] == 'True'
        assert run(error, 10.0, force=None), w.status('admittance_controller: contact estimate')
        assert 'fail-safe' in w.status('admittance_controller: contact estimate')[0].message
        # NaN is no sign of life: still held, counted
        nan = (math.nan, 0.0, 0.0)

        def counted():
            _, values = w.status('admittance_controller: contact estimate')
            return int(values.get('non_finite', 0)) >= 20
        assert run(counted, 10.0, force=nan), w.status('admittance_controller: contact estimate')
        assert w.mode == 'fail_safe' and w.cmd == [0.0] * 6 and abs(w.qd1) < 0.005
        # the estimate resumes: the operator's command passes again
        assert run(lambda: w.mode == 'pass_through' and w.qd1 < -0.15, 10.0), w.mode
    log = procs.log(controller)
    assert 'fail-safe: contact estimate silent' in log and 'contact estimate back' in log
    assert 'refused' in log and driver.poll() is None


def test_bad_parameters_are_refused_at_start_and_at_run_time(procs):
    starts = {
        'short_inertia': (_cmd('admittance_controller', 'inertia:=[0.15, 0.0]'),
                          'inertia needs 6 values'),
        'unknown_strategy': (_cmd('admittance_controller', 'strategy:=reflex'), 'not one of'),
        'undriven_damping': (_cmd('admittance_controller',
                                  'damping:=[5.0, 1.0, 0.0, 0.0, 0.0, 0.0]'),
                             'zero virtual inertia'),
        'no_profile': (_cmd('teleop', 'profile_file:=nowhere.yaml'), 'no profile'),
        'no_tty': (_cmd('teleop', 'mode:=interactive'), 'not a tty'),
    }
    running = {k: procs.start(cmd, name=k) for k, (cmd, _) in starts.items()}
    controller = _start(procs, 'admittance_controller')
    for key, proc in running.items():
        assert proc.wait(UP + 20) == 2, f'{key}: {procs.log(proc)}'
        assert starts[key][1] in procs.log(proc), f'{key}: {procs.log(proc)}'

    def param(*args):
        return procs.run(tactile_arm_cmd() + ['param', 'set', '/admittance_controller']
                         + list(args), timeout=UP + 20)
    ok = param('strategy', 'stop')
    assert ok.returncode == 0, ok.stderr + procs.log(controller)
    bad = param('damping', '[5.0, 1.0, 0.0, 0.0, 0.0, 0.0]')
    assert bad.returncode == 1 and 'zero virtual inertia' in bad.stderr
    bad = param('eps_c', '-1.0')
    assert bad.returncode == 1 and 'eps_c out of range' in bad.stderr   # the descriptor's
    ro = param('link', 'stiff')
    assert ro.returncode == 1 and 'read-only' in ro.stderr
    got = procs.run(tactile_arm_cmd() + ['param', 'get', '/admittance_controller', 'strategy'],
                    timeout=UP + 20)
    assert got.stdout.strip() == 'stop'
    assert controller.poll() is None


def test_interactive_teleop_jogs_stops_and_quits_from_a_terminal(procs):
    master, slave = pty.openpty()
    proc = subprocess.Popen(_cmd('teleop', 'mode:=interactive', 'status_rate_hz:=5.0'),
                            stdin=slave, stdout=slave, stderr=slave, env=procs.env,
                            start_new_session=True)
    os.close(slave)
    procs.procs.append(proc)   # stopped at teardown like the others
    output = bytearray()

    def drain():
        try:
            while True:
                if not select.select([master], [], [], 0.0)[0]:
                    return
                output.extend(os.read(master, 4096))
        except OSError:
            return
    try:
        with GraphProbe() as probe:
            commands = []
            probe.node.create_subscription(Float64MultiArray, '/teleop/joint_velocity',
                                           lambda m: commands.append(list(m.data)), 10)

            def latest(value):
                def check():
                    drain()
                    return commands and commands[-1] == value
                return check
            assert probe.spin_until(latest([0.0] * 6), UP), output.decode(errors='replace')
            os.write(master, b'd')
            assert probe.spin_until(latest([0.2, 0.0, 0.0, 0.0, 0.0, 0.0]), 10.0)
            os.write(master, b' ')
            assert probe.spin_until(latest([0.0] * 6), 10.0)
            os.write(master, b'\x1b[D')           # left arrow: away from the fixture
            assert probe.spin_until(latest([-0.2, 0.0, 0.0, 0.0, 0.0, 0.0]), 10.0)
            os.write(master, b'q')
            end = time.monotonic() + 20.0
            while proc.poll() is None and time.monotonic() < end:
                drain()
                time.sleep(0.05)
            assert proc.returncode == 0, output.decode(errors='replace')
            drain()
            assert 'no /contact/wrench yet' in output.decode(errors='replace')
    finally:
        os.close(master)


def test_the_tau_observer_reads_the_joint_torques_at_each_joint_state(procs):
    """contact_source:=observer takes /joint_torques (polled at each joint state, no callback
    per reading) while they come and falls back to the joint states' effort when they stop."""
    names = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
             'wrist_2_joint', 'wrist_3_joint']
    node = _start(procs, 'admittance_controller', 'link:=stiff', 'contact_source:=observer',
                  'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        states = probe.publisher(JointState, '/joint_states')
        torques = probe.publisher(JointState, '/joint_torques')

        def source():
            for msg in reversed(diags):
                for st in msg.status:
                    if st.name == 'admittance_controller: control':
                        return {kv.key: kv.value for kv in st.values}.get(
                            'observer_torque_source')
            return None

        def publish(with_torques, until, seconds):
            """Joint states (and torques) at up to 250 Hz until ``until()`` or ``seconds``."""
            end = time.monotonic() + seconds
            while time.monotonic() < end and not until():
                stamp = probe.node.get_clock().now().to_msg()
                msg = JointState(name=names, position=[0.0] * 6, velocity=[0.0] * 6,
                                 effort=[0.0] * 6)
                msg.header.stamp = stamp
                if with_torques:
                    torques.publish(msg)
                states.publish(msg)
                probe.spin_for(0.004)

        assert probe.spin_until(lambda: states.get_subscription_count() > 0
                                and torques.get_subscription_count() > 0, UP), procs.log(node)
        publish(True, lambda: source() == 'joint_torques', UP)
        assert source() == 'joint_torques', (source(), procs.log(node)[-2000:])
        publish(False, lambda: source() == 'joint_states', UP)
        assert source() == 'joint_states', (source(), procs.log(node)[-2000:])
    assert node.poll() is None


def test_behind_the_controller_steps_on_the_newest_joint_state_not_on_each_queued_one(procs):
    """Frozen (SIGSTOP) while 100 joint states arrive, then let go: it answers the newest state
    and passes over the older ones (counted), instead of working through them one by one."""
    import signal
    names = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
             'wrist_2_joint', 'wrist_3_joint']
    node = _start(procs, 'admittance_controller', 'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        commands = probe.collect(JointState, '/admittance_controller/commanded_velocity')
        states = probe.publisher(JointState, '/joint_states', depth=200)
        t0 = probe.node.get_clock().now().nanoseconds

        def publish(i):
            msg = JointState(name=names, position=[0.0] * 6, velocity=[0.0] * 6,
                             effort=[0.0] * 6)
            ns = t0 + i * 4_000_000
            msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 10 ** 9, ns % 10 ** 9
            states.publish(msg)
            return ns

        def stamp_ns(msg):
            return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec

        assert probe.spin_until(lambda: states.get_subscription_count() > 0, UP), \
            procs.log(node)
        i = 0
        end = time.monotonic() + 2.0           # running: a command for each state
        while time.monotonic() < end or not commands:
            publish(i)
            i += 1
            probe.spin_for(0.004)
        os.killpg(node.pid, signal.SIGSTOP)
        try:
            probe.spin_for(0.2)
            frozen = [publish(i + k) for k in range(100)]
            probe.spin_for(0.2)
        finally:
            os.killpg(node.pid, signal.SIGCONT)
        assert probe.spin_until(lambda: any(stamp_ns(c) == frozen[-1] for c in commands),
                                20.0), procs.log(node)

        def passed_over():
            for msg in reversed(diags):
                for st in msg.status:
                    if st.name == 'admittance_controller: inputs':
                        return int({kv.key: kv.value for kv in st.values}.get(
                            'joint_states_passed_over', -1))
            return -1
        assert probe.spin_until(lambda: passed_over() >= 80, 10.0), passed_over()
    answered = [c for c in commands if frozen[0] <= stamp_ns(c) <= frozen[-1]]
    assert len(answered) <= 10, f'{len(answered)} of the 100 queued states answered one by one'
    assert node.poll() is None


def test_forged_estimates_are_refused_and_a_reaction_is_held_to_the_safe_speed(procs):
    """The issue's forgery: a 10 kN /contact/wrench and a /contact/point off the skin at
    100 Hz, and a wrench stamped 0, next to a real driver and controller: refused, counted,
    the arm stays. A plausible forgery on the skin engages the reaction (nothing can tell it
    from a real contact), but the reaction moves the contact point at most at 0.25 m/s."""
    from tactile_arm.control.contact_model import ArmKinematics
    driver = _start(procs, 'arm_driver', 'diagnostics_period_s:=0.5')
    controller = _start(procs, 'admittance_controller', 'diagnostics_period_s:=0.2',
                        'max_estimate_force_N:=2.0')
    kin = ArmKinematics.for_scenario('ur5e_taclink', 'soft', 'taclink')
    with GraphProbe() as probe:
        w = Watch(probe)
        wrench = probe.publisher(WrenchStamped, '/contact/wrench')
        point = probe.publisher(PointStamped, '/contact/point')
        states = []
        probe.node.create_subscription(JointState, '/joint_states', states.append, 100)

        def forge(force, xyz, stamp=None):
            st = states[-1].header.stamp if stamp is None else stamp
            p = PointStamped()
            p.header.frame_id, p.header.stamp = 'world', st
            p.point.x, p.point.y, p.point.z = xyz
            point.publish(p)
            m = WrenchStamped()
            m.header.frame_id, m.header.stamp = 'world', st
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = force
            wrench.publish(m)

        assert probe.spin_until(lambda: states and w.mode in ('hold', 'pass_through')
                                and math.isfinite(w.q1) and w.cmd is not None, UP), \
            procs.log(controller)
        q0 = w.q1
        from builtin_interfaces.msg import Time
        # forgeries at up to 100 Hz until the controller has counted 100 of each kind (pairs
        # sent before its subscriptions matched are lost: counted by what it saw, not sent)

        def counted():
            _, values = w.status('admittance_controller: contact estimate')
            return (int(values.get('implausible_force', 0)) >= 100
                    and int(values.get('stale', 0)) >= 100
                    and int(values.get('point_off_surface', 0)) >= 100)
        end = time.monotonic() + UP
        while time.monotonic() < end and not counted():
            forge((-1e4, 0.0, 0.0), (-0.45, -0.21, 0.32),            # 10 kN, 31 mm off,
                  probe.node.get_clock().now().to_msg())              # and fresh
            forge((-0.5, 0.0, 0.0), (-0.45, -0.21, 0.32), Time())     # stamp 0
            probe.spin_for(0.01)
        assert counted(), w.status('admittance_controller: contact estimate')[1]
        assert 'reactive' not in w.modes and abs(w.q1 - q0) < 1e-3, (w.modes, w.q1 - q0)
        # plausible (to a controller told the sensing reports up to 2 kN), on the skin: it
        # reacts, and the reaction is held to the safe speed at the contact
        raised = procs.run(tactile_arm_cmd() + ['param', 'set', '/admittance_controller',
                                                'max_estimate_force_N', '2000.0'], timeout=UP)
        assert raised.returncode == 0, raised.stderr
        q = np.array(states[-1].position)
        kin.set_joint_positions(q)
        on_skin = kin.point_position([0.0, -0.0535, 0.13])        # the skin's rest surface
        assert abs(kin.surface_distance(q, on_skin)) < 0.005
        direction = on_skin - kin.point_position([0.0, 0.0, 0.13])
        push = -500.0 * direction / np.linalg.norm(direction)        # into the link, 500 N
        fastest = 0.0
        # stamped now (the driver stamps with the system clock): the probe's own latest joint
        # state lags on a loaded machine, and its stamp was refused as stale there; forged
        # until the reaction has run 0.5 s (at most 10 s)
        end = time.monotonic() + 10.0
        reacting_since = None
        while time.monotonic() < end and (reacting_since is None
                                          or time.monotonic() - reacting_since < 0.5):
            kin.set_joint_positions(np.array(states[-1].position))
            forge(push, kin.point_position([0.0, -0.0535, 0.13]),
                  probe.node.get_clock().now().to_msg())
            probe.spin_for(0.01)
            if reacting_since is None and w.mode == 'reactive':
                reacting_since = time.monotonic()
            if w.cmd is not None and w.mode == 'reactive':
                v = kin.contact_jacobian(np.array(states[-1].position),
                                         kin.point_position([0.0, -0.0535, 0.13])) @ w.cmd
                fastest = max(fastest, float(np.linalg.norm(v)))
        assert 'reactive' in w.modes, (w.modes, procs.log(controller)[-2000:])
        assert fastest == pytest.approx(0.25, rel=0.02), fastest   # not the admittance's
    log = procs.log(controller)                 # throttled for each kind apart
    assert 'beyond what the sensing can report' in log and 'outside the arm' in log
    assert 'before the latest joint state' in log
    assert driver.poll() is None and controller.poll() is None


class _Terminal:
    """The interactive teleop on a pseudo-terminal, as an operator runs it."""

    def __init__(self, procs) -> None:
        self.master, slave = pty.openpty()
        self.proc = subprocess.Popen(_cmd('teleop', 'mode:=interactive', 'status_rate_hz:=10.0'),
                                     stdin=slave, stdout=slave, stderr=slave, env=procs.env,
                                     start_new_session=True)
        os.close(slave)
        procs.procs.append(self.proc)   # stopped at teardown like the others
        self.output = bytearray()

    def type(self, keys: bytes) -> None:
        os.write(self.master, keys)

    def text(self) -> str:
        try:
            while select.select([self.master], [], [], 0.0)[0]:
                self.output.extend(os.read(self.master, 4096))
        except OSError:
            pass
        return self.output.decode(errors='replace')

    def close(self) -> None:
        os.close(self.master)


def test_the_operator_resumes_after_a_reaction_from_the_keys_refused_during_contact(procs):
    """Issue 15 through a terminal: the stop strategy halts the arm in contact, and the resume
    key is refused while the contact is there; the reactive strategy backs off, the resume
    key releases the reaction, and the arm follows the operator's jog away again. The reset
    of a protective stop asks first."""
    # --- a control stop in contact: resuming is refused and the refusal is shown -------------
    driver = _start(procs, 'arm_driver', 'mode:=realtime', 'publish_clock:=false')
    controller = _start(procs, 'admittance_controller', 'strategy:=stop', 'eps_c:=0.15',
                        ros_args=GROUND_TRUTH)
    term = _Terminal(procs)
    try:
        with GraphProbe() as probe:
            w = Watch(probe)
            resume_pub = probe.publisher(Empty, '/teleop/resume')
            assert probe.spin_until(lambda: w.mode == 'pass_through' and 'controller:' in
                                    term.text() and w.streams_seen(), UP), \
                (w.mode, w.state_count, w.gauge_count, term.text() + procs.log(controller))
            term.type(b'd')                                  # jog joint 1 into the gauge
            assert probe.spin_until(lambda: w.mode == 'stopped', 30.0), term.text()
            assert probe.spin_until(lambda: 'REACTION (stopped) holds the arm: r resumes'
                                    in term.text(), 10.0), term.text()
            # at rest, still pressing (the gauge's stream may match the probe late)
            assert probe.spin_until(lambda: w.gauge > 0.15 and abs(w.qd1) < 0.01, 10.0), \
                (w.gauge, w.gauge_peak, w.qd1, procs.log(controller)[-1500:])
            term.type(b'r')
            assert probe.spin_until(lambda: 'resume refused: the contact is still there'
                                    in term.text(), 10.0), term.text()
            assert w.mode == 'stopped'
            # a master arm's or a gamepad's button: std_msgs/Empty on /teleop/resume
            for _ in range(20):            # until the teleop's subscription has matched
                resume_pub.publish(Empty())
                if probe.spin_until(lambda: 'resume asked (/teleop/resume)' in term.text(),
                                    0.5):
                    break
            assert probe.spin_until(lambda: term.text().count('resume refused') >= 2, 10.0), \
                term.text()
            # the protective-stop reset asks first: n cancels, y calls the driver
            term.type(b'p')
            assert probe.spin_until(lambda: 'reset the protective stop? y' in term.text(), 10.0)
            term.type(b'n')
            assert probe.spin_until(lambda: 'protective stop reset cancelled' in term.text(),
                                    10.0), term.text()
            term.type(b'py')
            assert probe.spin_until(lambda: 'no protective stop' in term.text(), 10.0), \
                term.text()
    finally:
        term.close()
    for proc in (term.proc, controller, driver):
        procs.stop(proc)
    # --- a reaction that backed off: the resume key releases it, the jog works again --------
    driver = _start(procs, 'arm_driver', 'mode:=realtime', 'publish_clock:=false')
    controller = _start(procs, 'admittance_controller', 'strategy:=reactive',
                        ros_args=GROUND_TRUTH)
    term = _Terminal(procs)
    try:
        with GraphProbe() as probe:
            w = Watch(probe)
            assert probe.spin_until(lambda: w.mode == 'pass_through' and 'controller:' in
                                    term.text() and w.streams_seen(), UP), \
                (w.mode, w.state_count, w.gauge_count, term.text() + procs.log(controller))
            term.type(b'd')
            assert probe.spin_until(lambda: w.mode == 'reactive', 30.0), term.text()
            # the arm backs off; the reaction stays latched while the operator still jogs +
            # (the peak: about the controller's eps_c, 0.26625 N, the force that engaged it, or
            # more; the overshoot past it depends on the latency, 0.4 N was not reached once in
            # CI: a touch that engaged the reaction)
            assert probe.spin_until(lambda: w.gauge_peak > 0.25 and w.gauge < 0.01
                                    and abs(w.qd1) < 0.01, 30.0), \
                (f'gauge peak {w.gauge_peak:.3f} N, now {w.gauge:.3f} N, qd1 {w.qd1:.4f}, '
                 f'{w.gauge_count} gauge messages', procs.log(controller)[-1500:])
            assert 'REACTION (reactive) holds the arm: r resumes' in term.text()
            q_held = w.q1
            term.type(b'r')
            assert probe.spin_until(lambda: w.mode == 'pass_through' and 'reaction released'
                                    in term.text(), 10.0), term.text()
            term.type(b'a')                                  # jog away: the arm follows
            assert probe.spin_until(lambda: w.qd1 < -0.15 and w.q1 < q_held - 0.02, 10.0), \
                (w.qd1, w.q1, q_held)
            term.type(b'q')
            assert probe.spin_until(lambda: term.proc.poll() is not None, 20.0)
            assert term.proc.returncode == 0, term.text()
    finally:
        term.close()
    assert driver.poll() is None and controller.poll() is None
