"""The teleop's master arm and gamepad as separate processes (issue 12): arm_driver +
admittance_controller (ground-truth contact input) + teleop mode:=master / mode:=joy, driven
from this process as a leader arm or ROS's joy node would."""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import Float64MultiArray, String

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros.qos import LATCHED

pytestmark = pytest.mark.process
UP = 40.0
GROUND_TRUTH = ['-r', '/contact/wrench:=/ground_truth/contact_wrench',
                '-r', '/contact/point:=/ground_truth/contact_point']
JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
          'wrist_2_joint', 'wrist_3_joint']


def _start(procs, node, *params, ros_args=()):
    cmd = tactile_arm_cmd() + ['run', node, '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return procs.start(cmd + list(ros_args), name=node)


class Arm:
    def __init__(self, probe):
        self.q = None
        self.qd = None
        self.t = None
        self.track = []             # (stamp, q1) of every joint state
        self.commands = []          # (monotonic time, qd_c) of /teleop/joint_velocity
        self.diags = {}
        self.modes = []             # the controller's /admittance_controller/mode
        probe.node.create_subscription(JointState, '/joint_states', self.on_state, 100)
        probe.node.create_subscription(String, '/admittance_controller/mode',
                                       lambda m: self.modes.append(m.data), LATCHED)
        probe.node.create_subscription(
            Float64MultiArray, '/teleop/joint_velocity',
            lambda m: self.commands.append((time.monotonic(), list(m.data))), 100)
        probe.node.create_subscription(DiagnosticArray, '/diagnostics', self.on_diag, 100)

    def controller_ready(self) -> bool:
        """The controller has its model and steps (it says pass_through or hold): an operator
        command from now on moves the arm."""
        return bool(self.modes) and self.modes[-1] in ('pass_through', 'hold')

    def on_state(self, msg):
        self.q, self.qd = np.array(msg.position), np.array(msg.velocity)
        self.t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.track.append((self.t, float(msg.position[0])))

    def on_diag(self, msg):
        for st in msg.status:
            if st.name == 'teleop: operator':
                self.diags = {kv.key: kv.value for kv in st.values}


def _graph(procs, mode: str):
    """The driver at real time, the controller on the ground truth, and the teleop."""
    return (_start(procs, 'arm_driver', 'mode:=realtime', 'publish_clock:=false'),
            _start(procs, 'admittance_controller', ros_args=GROUND_TRUTH),
            _start(procs, 'teleop', f'mode:={mode}'))


def test_the_arm_follows_a_master_arm_at_0p2_rad_s_and_stops_when_it_goes_silent(procs):
    driver, controller, teleop = _graph(procs, 'master')
    with GraphProbe() as probe:
        arm = Arm(probe)
        master = probe.publisher(JointState, '/master/joint_states')
        # the teleop must hear the master before it moves (master states sent before its
        # subscription matched are lost: once in CI the arm stood still for a second)
        assert probe.spin_until(lambda: arm.q is not None and arm.commands
                                and master.get_subscription_count() > 0
                                and arm.controller_ready(), UP), \
            (arm.modes, procs.log(teleop) + procs.log(driver) + procs.log(controller))
        q0 = arm.q.copy()
        for _ in range(30):                             # 0.3 s holding still
            master.publish(JointState(name=JOINTS, position=q0.tolist()))
            probe.spin_for(0.01)
        errors = []
        silent = time.monotonic()
        start = time.monotonic()
        while time.monotonic() - start < 3.0:          # joint 1 away from the gauge, 0.2 rad/s
            s = time.monotonic() - start
            q_m = q0.copy()
            q_m[0] -= 0.2 * s
            qd_m = np.zeros(6)
            qd_m[0] = -0.2
            msg = JointState(name=JOINTS, position=q_m.tolist(), velocity=qd_m.tolist())
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            master.publish(msg)
            silent = time.monotonic()
            probe.spin_for(0.01)
            if s > 1.0:                                # after the start transient
                errors.append(abs(q0[0] - 0.2 * (time.monotonic() - start) - arm.q[0]))
        errors = np.array(errors)
        print(f'master at 0.2 rad/s: tracking error of joint 1 mean {1e3 * errors.mean():.2f} '
              f'mrad, p95 {1e3 * np.percentile(errors, 95):.2f} mrad, max '
              f'{1e3 * errors.max():.2f} mrad over {errors.size} samples (probe time base)')
        # measured idle: p95 1.6-2.7 mrad; a loaded CI machine once gave 31 mrad (the probe's
        # own lag in this time base): the bound is what a user would call following
        assert errors.size > 100 and errors.mean() < 0.02 and np.percentile(errors, 95) < 0.05
        # the arm's speed over the last 1.5 s of the motion (a line through its positions): an
        # instant's velocity can be twice the master's while it catches up after a stall of a
        # loaded machine (-0.405 rad/s once in CI, with the tracking error within its bound)
        moving = np.array([(t, q) for t, q in arm.track if arm.t - 1.5 <= t <= arm.t])
        speed = np.polyfit(moving[:, 0] - moving[0, 0], moving[:, 1], 1)[0]
        print(f'the arm over the last 1.5 s: {speed:+.4f} rad/s ({len(moving)} states)')
        assert len(moving) > 100 and speed == pytest.approx(-0.2, abs=0.03)
        # the master goes silent: zero velocity after input_timeout_s (0.1 s), counted
        assert probe.spin_until(lambda: arm.commands[-1][1] == [0.0] * 6, 5.0)
        print(f'master silent: zero command {1e3 * (arm.commands[-1][0] - silent):.0f} ms after '
              'the last master state')
        assert 0.09 < arm.commands[-1][0] - silent < 0.5    # the 0.1 s timeout, not before
        assert probe.spin_until(lambda: abs(arm.qd[0]) < 0.01, 5.0)
        assert probe.spin_until(lambda: 'zero: master silent' in arm.diags, 5.0), arm.diags
        # a master state with NaN is refused and counted, never followed
        bad = JointState(name=JOINTS, position=[math.nan] * 6)
        for _ in range(5):
            master.publish(bad)
            probe.spin_for(0.05)
        assert probe.spin_until(lambda: int(arm.diags.get('master_refused', 0)) >= 1, 5.0), \
            arm.diags
        assert abs(arm.qd[0]) < 0.01
    assert driver.poll() is None and controller.poll() is None and teleop.poll() is None


def test_a_joy_stream_jogs_the_arm_and_releasing_the_deadman_stops_it_within_a_period(procs):
    driver, controller, teleop = _graph(procs, 'joy')
    with GraphProbe() as probe:
        arm = Arm(probe)
        pad = probe.publisher(Joy, '/joy')
        feedback = []
        probe.node.create_subscription(WrenchStamped, '/teleop/force_feedback',
                                       feedback.append, 10)
        contact = probe.publisher(WrenchStamped, '/contact/wrench')
        assert probe.spin_until(lambda: arm.q is not None and arm.commands
                                and pad.get_subscription_count() > 0
                                and arm.controller_ready(), UP), \
            (arm.modes, procs.log(teleop) + procs.log(controller))

        def send(axis0, deadman, seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                pad.publish(Joy(axes=[axis0, 0.0, 0.0, 0.0, 0.0],
                                buttons=[0, 0, 0, 0, int(deadman), 0]))
                probe.spin_for(0.02)                   # 50 Hz, as joy's autorepeat
        send(0.5, True, 1.5)                           # left stick: joint 1 at -0.2 rad/s
        assert arm.commands[-1][1][0] == pytest.approx(-0.2)
        # the arm's speed over the last 1.5 s of the motion (a line through its positions): an
        # instant's velocity can be twice the master's while it catches up after a stall of a
        # loaded machine (-0.405 rad/s once in CI, with the tracking error within its bound)
        moving = np.array([(t, q) for t, q in arm.track if arm.t - 1.5 <= t <= arm.t])
        speed = np.polyfit(moving[:, 0] - moving[0, 0], moving[:, 1], 1)[0]
        print(f'the arm over the last 1.5 s: {speed:+.4f} rad/s ({len(moving)} states)')
        assert len(moving) > 100 and speed == pytest.approx(-0.2, abs=0.03)
        pad.publish(Joy(axes=[0.5, 0.0, 0.0, 0.0, 0.0], buttons=[0, 0, 0, 0, 0, 0]))
        released = time.monotonic()
        assert probe.spin_until(lambda: arm.commands[-1][1] == [0.0] * 6, 2.0)
        zero_at = next(t for t, c in arm.commands if t >= released and c == [0.0] * 6)
        print(f'deadman released: zero command after {1e3 * (zero_at - released):.1f} ms '
              '(the teleop\'s period: 10 ms)')
        assert zero_at - released < 0.05               # a period (10 ms) and the delivery
        assert probe.spin_until(lambda: abs(arm.qd[0]) < 0.01, 5.0)
        # the resume button (A) calls the controller's ~/clear (nothing to release here)
        pad.publish(Joy(axes=[0.0] * 5, buttons=[1, 0, 0, 0, 1, 0]))
        assert probe.spin_until(lambda: int(arm.diags.get('resume_done', 0)) >= 1, 5.0), \
            arm.diags
        assert 'resume asked (joy button)' in procs.log(teleop)
        # the contact force vector is relayed for a haptic master
        msg = WrenchStamped()
        msg.header.frame_id = 'world'
        msg.wrench.force.x = 0.7
        for _ in range(50):
            contact.publish(msg)
            if probe.spin_until(lambda: feedback, 0.1):
                break
        assert feedback and feedback[-1].wrench.force.x == pytest.approx(0.7)
        assert feedback[-1].header.frame_id == 'world'
    assert driver.poll() is None and controller.poll() is None and teleop.poll() is None
