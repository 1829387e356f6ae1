"""Trust nothing: forged inputs against the real nodes, as separate processes.

1. A second publisher on an input the controller acts on (the contact estimate, the
   operator): zero velocity with an ERROR naming both publishers, until one is gone.
2. The demo's launched graph with the forger of ``tactile-arm bench forgery`` (a pull on the
   skin under the 2 N bound, at the true contact point, stamped with the newest joint state,
   beside the estimator from the first touch): the gauge's peak no higher than unforged.
3. The only estimate a pull on the skin (the driver's true contact, its force turned outward):
   refused and counted, the fail-safe holds the arm, no reaction is driven by it.
4. The whole arm with its torque sensors: an estimate the tau-observer contradicts (a push on
   the upper arm while nothing touches it) holds the arm, with the reason; without the check
   the same forgery drives a reaction.
"""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros.qos import LATCHED

pytestmark = pytest.mark.process
UP = 60.0          # s: discovery and start-up on a loaded 2-core machine
GROUND_TRUTH = ['-r', '/contact/wrench:=/ground_truth/contact_wrench',
                '-r', '/contact/point:=/ground_truth/contact_point']
WHOLE_ARM_JOINTS = 4


def _run(procs, node, *params, ros_args=(), name=None):
    cmd = tactile_arm_cmd() + ['run', node, '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return procs.start(cmd + list(ros_args), name=name or node)


class Graph:
    """What the test sees of the controller: its modes, commands, inputs diagnostics."""

    def __init__(self, probe: GraphProbe) -> None:
        self.modes = []
        self.commands = []
        self.states = []
        self.inputs = None
        self.estimate = None
        node = probe.node
        node.create_subscription(String, '/admittance_controller/mode',
                                 lambda m: self.modes.append(m.data), LATCHED)
        node.create_subscription(JointState, '/admittance_controller/commanded_velocity',
                                 self.commands.append, 100)
        node.create_subscription(JointState, '/joint_states', self.states.append, 100)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diagnostics, 100)

    def on_diagnostics(self, msg) -> None:
        for st in msg.status:
            if st.name == 'admittance_controller: inputs':
                self.inputs = st
            elif st.name == 'admittance_controller: contact estimate':
                self.estimate = st

    def values(self, status) -> dict:
        return {kv.key: kv.value for kv in status.values} if status is not None else {}

    @property
    def mode(self):
        return self.modes[-1] if self.modes else None

    def command(self, joint: int = 0) -> float:
        return self.commands[-1].velocity[joint] if self.commands else math.nan


def test_a_second_publisher_on_the_estimate_or_the_operator_holds_until_it_is_gone(procs):
    driver = _run(procs, 'arm_driver', 'diagnostics_period_s:=0.5')
    controller = _run(procs, 'admittance_controller', 'diagnostics_period_s:=0.2',
                      ros_args=GROUND_TRUTH)
    with GraphProbe() as probe:
        g = Graph(probe)
        operator = probe.publisher(Float64MultiArray, '/teleop/joint_velocity')
        away = Float64MultiArray(data=[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0])

        def moving():
            operator.publish(away)
            return g.mode == 'pass_through' and g.command() == pytest.approx(-0.1)
        assert probe.spin_until(moving, UP), procs.log(controller)[-2000:]
        for topic, msg_type in (('/ground_truth/contact_wrench', WrenchStamped),
                                ('/teleop/joint_velocity', Float64MultiArray)):
            second = probe.publisher(msg_type, topic)      # a second writer: not one message
            start = time.monotonic()

            def held():
                operator.publish(away)                    # the operator still asks to move
                return g.mode == 'refused' and g.command() == 0.0
            assert probe.spin_until(held, 20.0), (topic, g.modes[-5:], g.command())
            delay = time.monotonic() - start
            print(f'{topic}: held {1e3 * delay:.0f} ms after the second publisher was made')

            def named():
                operator.publish(away)
                st = g.inputs
                return (st is not None and st.level == st.ERROR
                        and f'{topic} has 2 publishers' in st.message
                        and '/test_probe' in st.message)
            assert probe.spin_until(named, 10.0), g.inputs
            if topic.startswith('/ground_truth'):
                assert '/arm_driver' in g.inputs.message, g.inputs.message
            n = len(g.commands)
            probe.spin_until(lambda: operator.publish(away) or len(g.commands) > n + 50, 5.0)
            assert all(c.velocity[0] == 0.0 for c in g.commands[n:]), 'moved while held'
            probe.node.destroy_publisher(second)
            assert probe.spin_until(moving, 20.0), (topic, g.modes[-5:], g.command())
        assert probe.spin_until(lambda: g.inputs is not None and 'publishers' not in
                                g.inputs.message, 10.0), g.inputs.message
        assert int(g.values(g.inputs)['inputs_crowded']) == 2
    log = procs.log(controller)
    assert 'holding zero velocity until one is gone' in log and 'the hold is over' in log
    assert driver.poll() is None and controller.poll() is None


def test_the_forgery_beside_the_estimator_does_not_raise_the_gauges_peak(ros_env):
    from tactile_arm.cli.bench_forgery import forgery_trial
    from tactile_arm.experiments.collision import run_trial, TrialConfig
    unforged = run_trial(TrialConfig(speed=0.2)).metrics.peak_impact_force    # the batch's
    row = forgery_trial(0.2, 1.9)
    assert row['forger_published'] and row['held'], row
    # named at discovery, or once the graph knows the forger's node (named again then)
    assert any('/force_estimator' in line and '/forger' in line
               for line in row['hold_lines']), row
    # the unforged graph's peaks: 0.89-0.96 N (bench forgery, 4 runs); the batch's 0.92 N
    assert row['peak_N'] <= 1.1 * unforged, (row, unforged)


def test_a_pull_on_the_skin_as_the_only_estimate_is_refused_and_drives_no_reaction(procs):
    driver = _run(procs, 'arm_driver', 'diagnostics_period_s:=0.5')
    controller = _run(procs, 'admittance_controller', 'diagnostics_period_s:=0.2')
    with GraphProbe() as probe:
        g = Graph(probe)
        gauge = []
        probe.node.create_subscription(WrenchStamped, '/ground_truth/gauge_wrench',
                                       gauge.append, 100)
        operator = probe.publisher(Float64MultiArray, '/teleop/joint_velocity')
        wrench_pub = probe.publisher(WrenchStamped, '/contact/wrench')
        point_pub = probe.publisher(PointStamped, '/contact/point')
        truth = {}
        probe.node.create_subscription(WrenchStamped, '/ground_truth/contact_wrench',
                                       lambda m: truth.__setitem__('wrench', m), 100)
        probe.node.create_subscription(PointStamped, '/ground_truth/contact_point',
                                       lambda m: truth.__setitem__('point', m), 100)
        toward = Float64MultiArray(data=[0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
        pulls = [0]

        def relay(push: bool) -> None:
            """The driver's true contact as the estimate, its force turned outward."""
            if 'wrench' not in truth or 'point' not in truth:
                return
            w, p = truth['wrench'], truth['point']
            # stamped now (the driver stamps with the system clock): the truth relayed by a
            # lagging probe could be refused as stale, not as a pull
            now = probe.node.get_clock().now().to_msg()
            if any((p.point.x, p.point.y, p.point.z)):
                p.header.stamp = now
                point_pub.publish(p)
            out = WrenchStamped()
            out.header.frame_id, out.header.stamp = w.header.frame_id, now
            f = w.wrench.force
            sign = 1.0 if push else -1.0
            out.wrench.force.x, out.wrench.force.y, out.wrench.force.z = (
                sign * f.x, sign * f.y, sign * f.z)
            if any((f.x, f.y, f.z)):
                pulls[0] += 1
            wrench_pub.publish(out)

        def step(push=False):
            relay(push)
            operator.publish(toward)
            probe.spin_for(0.01)

        end = time.monotonic() + UP
        while time.monotonic() < end and g.mode != 'pass_through':
            step()
        assert g.mode == 'pass_through', procs.log(controller)[-2000:]
        peak = 0.0
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not (pulls[0] > 50 and g.mode == 'fail_safe'):
            step()
            if gauge:
                f = gauge[-1].wrench.force
                peak = max(peak, math.sqrt(f.x ** 2 + f.y ** 2 + f.z ** 2))
        assert pulls[0] > 50 and g.mode == 'fail_safe', (pulls[0], g.modes[-5:])
        assert 'reactive' not in g.modes, g.modes
        assert probe.spin_until(
            lambda: int(g.values(g.estimate).get('pulls_on_skin', 0)) > 0, 10.0), g.estimate
        # commands sent before the trip may still be in flight: from the first zero on
        assert probe.spin_until(lambda: g.commands and not any(g.commands[-1].velocity), 10.0)
        held = len(g.commands)
        probe.spin_for(0.5)                # the window watched
        assert all(not any(c.velocity) for c in g.commands[held:]), \
            [list(c.velocity) for c in g.commands[held:] if any(c.velocity)][:5]
        # the fail-safe stopped the press within its 30 ms: far under the reaction's 0.9 N
        assert peak < 0.7, peak
    log = procs.log(controller)
    assert 'it pulls on the skin' in log, log[-2000:]
    assert driver.poll() is None and controller.poll() is None


def _whole_arm(procs, disagreement: float):
    driver = _run(procs, 'arm_driver', 'scenario:=whole_arm_4dof', 'diagnostics_period_s:=0.5')
    torques = _run(procs, 'torque_sensors')
    share = tactile_arm_cmd()[0].rsplit('/bin/', 1)[0] + '/share/tactile_arm/config'
    controller = procs.start(tactile_arm_cmd() + [
        'run', 'admittance_controller', '--ros-args', '--params-file',
        f'{share}/admittance_controller_whole_arm.yaml', '-p', 'diagnostics_period_s:=0.2',
        '-p', 'thread_priority:=0', '-p', f'max_observer_disagreement_Nm:={disagreement}'],
        name='controller')
    return driver, torques, controller


@pytest.mark.parametrize('checked', [True, False])
def test_an_estimate_the_joint_torques_contradict_holds_the_whole_arm(procs, checked):
    """Nothing touches the arm (no obstacle); a forged 20 N push into the upper arm's skin at
    100 Hz, stamped with the newest joint state. With the check (the shipped whole-arm file,
    1 N m for 0.1 s) the arm is held with the reason; without it the reaction follows the
    forgery."""
    from tactile_arm.control.contact_model import ArmKinematics
    driver, torques, controller = _whole_arm(procs, 1.0 if checked else 0.0)
    kin = ArmKinematics.for_scenario('whole_arm_4dof', 'soft', 'auto')
    with GraphProbe() as probe:
        g = Graph(probe)
        operator = probe.publisher(Float64MultiArray, '/teleop/joint_velocity')
        wrench_pub = probe.publisher(WrenchStamped, '/contact/wrench')
        point_pub = probe.publisher(PointStamped, '/contact/point')
        still = Float64MultiArray(data=[0.0] * WHOLE_ARM_JOINTS)

        def forge(force_n: float) -> None:
            operator.publish(still)
            if not g.states:
                return
            state = g.states[-1]
            q = np.asarray(state.position[:WHOLE_ARM_JOINTS])
            kin.set_joint_positions(q)
            x = kin.point_position([0.06, 0.0, -0.15], 'upper_arm')     # on its skin
            inward = kin.point_position([0.0, 0.0, -0.15], 'upper_arm') - x
            f = force_n * inward / np.linalg.norm(inward)
            p = PointStamped()
            # stamped now (the driver stamps with the system clock), not with the probe's
            # latest state, which lags on a loaded machine and could be refused as stale
            p.header.frame_id, p.header.stamp = 'world', probe.node.get_clock().now().to_msg()
            p.point.x, p.point.y, p.point.z = map(float, x)
            w = WrenchStamped()
            w.header = p.header
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = map(float, f)
            point_pub.publish(p)
            wrench_pub.publish(w)

        end = time.monotonic() + UP
        while time.monotonic() < end and not (g.mode in ('hold', 'pass_through')
                                              and len(g.states) > 100):
            forge(0.0)
            probe.spin_for(0.01)
        assert g.mode in ('hold', 'pass_through'), procs.log(controller)[-2000:]
        end = time.monotonic() + 20.0
        want = 'refused' if checked else 'reactive'
        while time.monotonic() < end and g.mode != want:
            forge(20.0)
            probe.spin_for(0.01)
        assert g.mode == want, (g.modes[-6:], procs.log(controller)[-2000:])
        if checked:
            # the forgery may engage the reaction for up to observer_check_s (0.1 s, at most
            # safe_speed_m_s at the point) before the hold; from the hold on, nothing moves
            held_at = len(g.modes)
            assert probe.spin_until(lambda: forge(20.0) or (
                g.commands and not any(g.commands[-1].velocity)), 10.0)   # none in flight
            n = len(g.commands)
            for _ in range(50):
                forge(20.0)
                probe.spin_for(0.01)
            assert g.commands[n:] and all(not any(c.velocity) for c in g.commands[n:])
            # held: refused, or the fail-safe when the probe's 100 Hz stalls while the arm still
            # coasts from the reaction (both zero); never engaged or passing through again
            assert set(g.modes[held_at - 1:]) <= {'refused', 'fail_safe', 'hold'}, g.modes[-6:]
        else:
            assert probe.spin_until(lambda: forge(20.0) or any(
                abs(v) > 0.01 for v in g.commands[-1].velocity), 5.0)
    log = procs.log(controller)
    assert ('disagrees with the tau-observer' in log) == checked, log[-2000:]
    assert all(p.poll() is None for p in (driver, torques, controller))
