"""The whole-sensitive arm's node graph as separate processes (paper 000).

1. ``tactile-arm launch whole_arm_4dof``: arm_driver + taxel_skin + torque_sensors +
   force_estimator; the probe presses the upper arm, then the forearm; ``/contact/wrench`` and
   ``/contact/point`` against the driver's ground truth of the same stamp.
2. force_estimator alone, fed by the test (its own ``/clock``): bad inputs are refused, counted
   on ``/diagnostics`` and give no estimate; then good inputs do.
"""

import math
import time
from typing import Dict, List, Tuple

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros.conversions import from_time, to_time
from tactile_arm.skin.taxel import TaxelArray, TaxelArrayConfig

pytestmark = pytest.mark.process
UP = 60.0          # s: four nodes starting on a loaded 2-core machine
JOINTS = ['shoulder_pitch', 'shoulder_roll', 'upper_arm_yaw', 'elbow']
# Tolerances of the graph against the ground truth at the same stamp (median over the frames
# with a true force >= 2 N; the batch figures of docs/whole_arm.md are about 0.5 % and 1 deg).
TOL_MAGNITUDE_PCT = 5.0
TOL_DIRECTION_DEG = 5.0
TOL_POINT_MM = 5.0
FRAMES = 30


def _vec(msg) -> np.ndarray:
    if isinstance(msg, WrenchStamped):
        f = msg.wrench.force
        return np.array([f.x, f.y, f.z])
    return np.array([msg.point.x, msg.point.y, msg.point.z])


def _target(x: float, y: float, z: float) -> PointStamped:
    msg = PointStamped()
    msg.header.frame_id = 'world'
    msg.point.x, msg.point.y, msg.point.z = x, y, z
    return msg


class Matcher:
    """Estimates and ground truth of the same stamp, for frames with a true force >= 2 N."""

    def __init__(self, probe: GraphProbe) -> None:
        self.wrench = probe.collect(WrenchStamped, '/contact/wrench', depth=2000)
        self.point = probe.collect(PointStamped, '/contact/point', depth=2000)
        self.gt_wrench = probe.collect(WrenchStamped, '/ground_truth/contact_wrench', depth=2000)
        self.gt_point = probe.collect(PointStamped, '/ground_truth/contact_point', depth=2000)

    def clear(self) -> None:
        for stream in (self.wrench, self.point, self.gt_wrench, self.gt_point):
            stream.clear()

    def gt_force(self) -> float:
        return float(np.linalg.norm(_vec(self.gt_wrench[-1]))) if self.gt_wrench else 0.0

    def errors(self, settle_s: float = 0.3,
               max_dt_s: float = 0.006) -> List[Tuple[float, float, float]]:
        """Each estimate against the ground truth nearest in time (within ``max_dt_s``): the
        estimator stamps like the newest taxel images it used (500 Hz steps), the truth comes
        at 100 Hz, and the phase between the two depends on when the estimator runs (an exact
        stamp match found 14 frames in 60 s once in CI); the press is held still."""
        gt_t = np.array([from_time(m.header.stamp) for m in self.gt_wrench])
        gt_f = [_vec(m) for m in self.gt_wrench]
        gt_p = {from_time(m.header.stamp): _vec(m) for m in self.gt_point}
        est_p = {from_time(m.header.stamp): _vec(m) for m in self.point}
        pressed = sorted(t for t, f in zip(gt_t, gt_f) if np.linalg.norm(f) >= 2.0)
        if not pressed:
            return []
        order = np.argsort(gt_t)
        gt_sorted = gt_t[order]
        out = []
        for m in self.wrench:
            t = from_time(m.header.stamp)
            if t < pressed[0] + settle_s or t not in est_p:
                continue
            i = int(np.clip(np.searchsorted(gt_sorted, t), 1, len(gt_sorted) - 1))
            j = order[i if abs(gt_sorted[i] - t) < abs(gt_sorted[i - 1] - t) else i - 1]
            if abs(gt_t[j] - t) > max_dt_s or gt_t[j] not in gt_p:
                continue
            f, g = _vec(m), gt_f[j]
            if np.linalg.norm(g) < 2.0:
                continue
            cos = f @ g / (np.linalg.norm(f) * np.linalg.norm(g) + 1e-12)
            out.append((100.0 * abs(np.linalg.norm(f) - np.linalg.norm(g)) / np.linalg.norm(g),
                        math.degrees(math.acos(max(-1.0, min(1.0, cos)))),
                        1e3 * float(np.linalg.norm(est_p[t] - gt_p[gt_t[j]]))))
        return out


def _hold(probe, pub, target, done, timeout: float) -> bool:
    """Publish the probe target at 10 Hz and spin until ``done()`` (checked at 10 Hz)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        pub.publish(_target(*target))
        probe.spin_for(0.1)
        if done():
            return True
    return False


def _press(probe, pub, matcher: Matcher, target, label: str) -> np.ndarray:
    matcher.clear()
    assert _hold(probe, pub, target, lambda: len(matcher.errors()) >= FRAMES, UP), (
        f'{label}: {len(matcher.errors())} matched frames, {len(matcher.wrench)} estimates, '
        f'true force {matcher.gt_force():.2f} N')
    errors = np.array(matcher.errors())
    median = np.median(errors, axis=0)
    assert median[0] <= TOL_MAGNITUDE_PCT, f'{label}: magnitude errors {errors[:, 0]}'
    assert median[1] <= TOL_DIRECTION_DEG, f'{label}: direction errors {errors[:, 1]}'
    assert median[2] <= TOL_POINT_MM, f'{label}: point errors {errors[:, 2]}'
    return median


def _lift(probe, pub, matcher: Matcher, target) -> None:
    matcher.clear()
    assert _hold(probe, pub, target,
                 lambda: bool(matcher.gt_wrench) and matcher.gt_force() == 0.0, UP), \
        'the probe did not come free'


def test_launched_chain_estimates_the_probe_force(procs):
    launch = procs.start(tactile_arm_cmd() + ['launch', 'whole_arm_4dof', '--color', 'never'],
                         name='launch')
    with GraphProbe('test_whole_arm') as probe:
        matcher = Matcher(probe)
        pub = probe.publisher(_target(0, 0, 0).__class__, '/probe/target')
        assert probe.spin_until(lambda: matcher.wrench and matcher.gt_wrench, UP), \
            procs.log(launch)
        assert launch.poll() is None
        upper = _press(probe, pub, matcher, (0.15, 0.0, 1.055), 'upper arm')   # ~5 N down
        _lift(probe, pub, matcher, (0.15, 0.0, 1.15))
        _lift(probe, pub, matcher, (0.45, 0.02, 1.15))
        fore = _press(probe, pub, matcher, (0.45, 0.02, 1.045), 'forearm')
        print(f'median errors (%, deg, mm): upper arm {upper}, forearm {fore}')
    assert launch.poll() is None, procs.log(launch)


# --- bad input -------------------------------------------------------------------------------

def _image(patch: str, pixels: np.ndarray, encoding: str = 'mono16') -> Image:
    msg = Image()
    msg.header.frame_id = f'patch_{patch}'
    msg.height, msg.width = pixels.shape
    msg.encoding = encoding
    msg.step = pixels.itemsize * pixels.shape[1]
    msg.data = pixels.tobytes()
    return msg


def _diag(msgs, name: str) -> Dict[str, str]:
    for msg in reversed(msgs):
        for st in msg.status:
            if st.name == name:
                return {kv.key: kv.value for kv in st.values}
    return {}


def test_force_estimator_refuses_bad_input(procs):
    node = procs.start(tactile_arm_cmd() + [
        'run', 'force_estimator', '--ros-args', '-p', 'use_sim_time:=true',
        '-p', 'diagnostics_period_s:=0.1'], name='force_estimator')
    taxels = TaxelArray(TaxelArrayConfig(noise_std_counts=0.0))
    contact = taxels.intensity([[64.5, 110.0]], [4.0])
    good = {'upper_arm': contact, 'forearm': np.zeros((10, 6), dtype=np.uint16)}
    q = [math.pi / 2, 0.0, 0.0, 0.0]
    with GraphProbe('test_bad_input') as probe:
        wrenches = probe.collect(WrenchStamped, '/contact/wrench')
        points = probe.collect(PointStamped, '/contact/point')
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        clock = probe.publisher(Clock, '/clock')
        states = probe.publisher(JointState, '/joint_states')
        torques = probe.publisher(JointState, '/joint_torques')
        images = {p: probe.publisher(Image, f'/skin/{p}/taxels') for p in good}
        pubs = [states, torques] + list(images.values())
        assert probe.spin_until(lambda: all(p.get_subscription_count() for p in pubs), UP), \
            procs.log(node)
        sim = [1.0]

        def frame(joint_names=JOINTS, effort=(5.5, 0.0, 0.0, 1.1), torque_age=0.0,
                  pictures=None):
            sim[0] += 0.01
            stamp = to_time(sim[0])
            clock.publish(Clock(clock=stamp))
            js = JointState(name=list(joint_names), position=q[:len(joint_names)],
                            velocity=[0.0] * len(joint_names), effort=[0.0] * len(joint_names))
            js.header.stamp = stamp
            states.publish(js)
            tq = JointState(name=JOINTS, effort=[float(e) for e in effort])
            tq.header.stamp = to_time(sim[0] - torque_age)
            torques.publish(tq)
            if pictures is None:
                pictures = {p: _image(p, im) for p, im in good.items()}
            for patch, msg in pictures.items():
                msg.header.stamp = stamp
                images[patch].publish(msg)
            probe.spin_for(0.02)

        for _ in range(15):                      # joint states without the elbow, NaN torques
            frame(joint_names=JOINTS[:3], effort=(math.nan, 0.0, 0.0, 1.0))
        for _ in range(15):                      # images of the wrong size and encoding
            frame(pictures={'upper_arm': _image('upper_arm', np.zeros((5, 5), np.uint16)),
                            'forearm': _image('forearm', contact.astype(np.uint8), 'mono8')})
        for _ in range(15):                      # torques 0.5 s older than everything else
            frame(torque_age=0.5)

        def counted() -> bool:
            frame(pictures={})                   # more stamps while the diagnostics come
            joint = _diag(diags, 'force_estimator: joint inputs')
            taxel = _diag(diags, 'force_estimator: taxel path')
            # (>= 10 of 15: the estimator reads the sensor streams best effort, and the first
            # messages may be lost while the match forms)
            return bool(joint and taxel) and int(joint['joint_states_missing_joints']) >= 10 \
                and int(joint['torques_non_finite']) >= 10 \
                and int(joint['torques_stale']) >= 10 \
                and int(taxel['image_wrong_size']) >= 10 \
                and int(taxel['image_wrong_encoding']) >= 10
        assert probe.spin_until(counted, UP), (_diag(diags, 'force_estimator: joint inputs'),
                                               _diag(diags, 'force_estimator: taxel path'))
        assert not wrenches and not points, 'an estimate came from bad input'

        for _ in range(10):                      # then good input gives estimates
            frame()
        assert probe.spin_until(lambda: len(points) >= 5, UP)
        assert all(w.header.frame_id == 'world' for w in wrenches)
        assert np.isfinite(_vec(wrenches[-1])).all()
        # A parameter combination the taxel path cannot use is refused with the reason.
        bad = Parameter('taxel_min_peak_intensity', value=5.0).to_parameter_msg()
        answer = probe.call(SetParameters, '/force_estimator/set_parameters',
                            SetParameters.Request(parameters=[bad]))
        assert answer is not None and not answer.results[0].successful
        assert 'min_peak_intensity' in answer.results[0].reason
    assert node.poll() is None, procs.log(node)
