"""The TacLink chain as separate processes: driver -> taclink_camera -> force_estimator."""

import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Image
from std_msgs.msg import Float64MultiArray

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe

pytestmark = pytest.mark.process
UR_JOINTS = ('shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,'
             'wrist_3_joint')
UP = 60.0


def _start_chain(procs):
    procs.start(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                     'max_contact_force_N:=500.0'], name='arm_driver')
    procs.start(tactile_arm_cmd() + ['run', 'taclink_camera'], name='taclink_camera')
    return procs.start(tactile_arm_cmd() + [
        'run', 'force_estimator', '--ros-args', '-p',
        'sources:=taclink', '-p', 'model:=ur5e_taclink', '-p', f'joints:={UR_JOINTS}', '-p',
        'diagnostics_period_s:=0.5'], name='force_estimator')


def _norm(w):
    f = w.wrench.force
    return math.sqrt(f.x * f.x + f.y * f.y + f.z * f.z)


def test_pressing_the_fixture_gives_a_contact_wrench_near_the_gauge(procs):
    estimator = _start_chain(procs)
    with GraphProbe() as probe:
        wrenches = probe.collect(WrenchStamped, '/contact/wrench')
        gauge = probe.collect(WrenchStamped, '/ground_truth/gauge_wrench')
        pub = probe.publisher(Float64MultiArray, '/joint_velocity_controller/commands')
        assert probe.spin_until(lambda: wrenches and gauge, UP), procs.log(estimator)
        assert _norm(wrenches[-1]) == 0.0          # no contact yet: a zero wrench
        # turn joint 1 slowly into the gauge until the skin is pressed ~12 mm (~0.65 N)
        deadline = time.monotonic() + UP
        while time.monotonic() < deadline and (not gauge or _norm(gauge[-1]) < 0.65):
            pub.publish(Float64MultiArray(data=[0.03, 0.0, 0.0, 0.0, 0.0, 0.0]))
            probe.spin_for(0.01)
        assert _norm(gauge[-1]) >= 0.65, 'the arm did not press the gauge'
        end = time.monotonic() + 3.0                # hold still (stale commands -> zero)
        while time.monotonic() < end:
            probe.spin_for(0.05)
        truth = {(g.header.stamp.sec, g.header.stamp.nanosec): _norm(g) for g in gauge}
        pairs = [(truth[k], _norm(w)) for w in wrenches[-20:]
                 if (k := (w.header.stamp.sec, w.header.stamp.nanosec)) in truth]
        assert len(pairs) >= 5, 'no estimate stamped like the ground truth'
        true_f, est_f = np.array(pairs).T
        assert true_f.mean() > 0.5
        # Eq. 5 with the calibrated alpha_f against the simulated gauge
        assert est_f.mean() == pytest.approx(true_f.mean(), rel=0.25)


def test_a_bad_camera_image_is_a_sensor_fault_not_no_contact(procs):
    estimator = _start_chain(procs)
    with GraphProbe() as probe:
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        wrenches = probe.collect(WrenchStamped, '/contact/wrench')
        assert probe.spin_until(lambda: wrenches, UP), procs.log(estimator)
        pub = probe.publisher(Image, '/taclink/cam0/image_raw')
        bad = Image(height=10, width=10, encoding='rgb8', step=30, data=bytes(300))

        def fault_reported():
            for msg in diags:
                for st in msg.status:
                    if st.name == 'force_estimator: taclink' and st.level == st.ERROR:
                        return True
            return False
        deadline = time.monotonic() + UP
        while not fault_reported() and time.monotonic() < deadline:
            pub.publish(bad)
            probe.spin_for(0.05)
        assert fault_reported(), 'no sensor fault on /diagnostics'
    assert 'sensor fault' in procs.log(estimator)
