"""taclink_camera as its own process, fed by the arm driver's process (the CLI as a user runs
them): images of the right size, encoding and stamps, camera_info as the calibration file,
images the estimator reads as the skin the driver simulates, and bad node clouds refused."""

import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud2
from std_msgs.msg import Float64MultiArray

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros.conversions import from_time, point_cloud, read_point_cloud
from tactile_arm.ros.qos import STREAM
from tactile_arm.taclink.camera import CameraIntrinsics
from tactile_arm.taclink.estimator import Status, TacLinkEstimator
from tactile_arm.taclink.geometry import BarrelGeometry

pytestmark = pytest.mark.process
ROOT = Path(__file__).resolve().parents[2]
UP = 40.0          # s: discovery and start-up under load on a 2-core machine
COMMANDS = '/joint_velocity_controller/commands'
FIELDS = ('x', 'y', 'z', 'dx', 'dy', 'dz')


def _start(procs, executable, *params):
    cmd = tactile_arm_cmd() + ['run', executable, '--ros-args']
    for p in params:
        cmd += ['-p', p]
    return procs.start(cmd, name=executable)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _array(msg: Image) -> np.ndarray:
    return np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width)


def test_camera_renders_the_driver_skin_with_stamps_and_calibration(procs):
    driver = _start(procs, 'arm_driver')
    camera = _start(procs, 'taclink_camera')
    with GraphProbe() as probe:
        images = [probe.collect(Image, f'/taclink/cam{i}/image_raw') for i in (0, 1)]
        infos = [probe.collect(CameraInfo, f'/taclink/cam{i}/camera_info') for i in (0, 1)]
        clouds = probe.collect(PointCloud2, '/sim/taclink/nodes')
        states = probe.collect(JointState, '/joint_states', depth=10, reliable=False)
        def seen(i):
            # image stamps while the probe also received the clouds (its cloud subscription
            # may have matched later than the camera's)
            if not clouds:
                return set()
            first, last = _stamp(clouds[0]), _stamp(clouds[-1])
            return {_stamp(m) for m in images[i] if first <= _stamp(m) <= last}

        assert probe.spin_until(lambda: all(len(m) >= 20 for m in images + infos)
                                and len(seen(0)) >= 10 and len(seen(1)) >= 10, UP), \
            procs.log(camera) + procs.log(driver)
        cloud_stamps = {_stamp(m) for m in clouds}
        for i in (0, 1):
            for msg in images[i]:
                assert (msg.width, msg.height, msg.step) == (320, 240, 320)
                assert msg.encoding == 'mono8' and len(msg.data) == 320 * 240
                assert msg.header.frame_id == f'taclink_cam{i}'
            assert seen(i) <= cloud_stamps     # stamped with the cloud it was rendered from
            yaml_info = CameraIntrinsics.load_yaml(ROOT / 'config' / f'taclink_cam{i}.yaml')
            info = infos[i][-1]
            assert (info.width, info.height) == (yaml_info.width, yaml_info.height)
            assert info.distortion_model == 'equidistant'
            np.testing.assert_allclose(info.k, yaml_info.camera_matrix.ravel())
            np.testing.assert_allclose(info.d, yaml_info.distortion)
            assert info.header.frame_id == f'taclink_cam{i}'
        assert {_stamp(m) for m in images[0]} & {_stamp(m) for m in images[1]}
        assert not np.array_equal(_array(images[0][-1]), _array(images[0][-2]))   # noise

        # press the skin into the gauge fixture, then read the images with the estimator
        pub = probe.publisher(Float64MultiArray, COMMANDS)
        deadline = time.monotonic() + UP
        while time.monotonic() < deadline and not (states and states[-1].position[0] > 0.083):
            pub.publish(Float64MultiArray(data=[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]))
            probe.spin_for(0.01)
        assert states and states[-1].position[0] > 0.083, 'joint 1 did not reach the fixture'
        for _ in range(30):                                           # hold: zero velocity
            pub.publish(Float64MultiArray(data=[0.0] * 6))
            probe.spin_for(0.01)
        for m in images + [clouds]:
            m.clear()

        def paired():
            common = {_stamp(m) for m in images[0]} & {_stamp(m) for m in images[1]} \
                & {_stamp(m) for m in clouds}
            return sorted(common)
        assert probe.spin_until(lambda: len(paired()) >= 3, UP)
    stamp = paired()[-1]
    by = [{_stamp(m): m for m in ims} for ims in images]
    cloud = {_stamp(m): m for m in clouds}[stamp]
    names, data = read_point_cloud(cloud)
    assert names == FIELDS
    geometry = BarrelGeometry()
    true_depth = float(np.max(-(data[:, 3:6] * geometry.radial_directions()).sum(axis=1)))
    assert true_depth > 0.008
    out = TacLinkEstimator(geometry).estimate((_array(by[0][stamp]), _array(by[1][stamp])))
    assert out.status is Status.CONTACT, out.reason
    assert out.contact_depth == pytest.approx(true_depth, abs=1e-3)     # Eq. 2 from images
    assert from_time(cloud.header.stamp) > 0.0
    assert camera.poll() is None and driver.poll() is None


def test_camera_refuses_bad_node_clouds_and_counts_them(procs):
    camera = _start(procs, 'taclink_camera', 'diagnostics_period_s:=0.2')
    geometry = BarrelGeometry()
    rest = geometry.node_rest_positions()
    good = np.hstack([rest, np.zeros_like(rest)])
    nan = good.copy()
    nan[5, 0] = np.nan
    bad = [point_cloud(_time(1), 'taclink', FIELDS, good[:100]),
           point_cloud(_time(2), 'taclink', ('a', 'b', 'c'), good[:, :3]),
           point_cloud(_time(3), 'taclink', FIELDS, nan),
           point_cloud(_time(4), 'world', FIELDS, good)]
    with GraphProbe() as probe:
        images = probe.collect(Image, '/taclink/cam0/image_raw')
        diags = probe.collect(DiagnosticArray, '/diagnostics')
        pub = probe.node.create_publisher(PointCloud2, '/sim/taclink/nodes', STREAM)
        assert probe.spin_until(lambda: pub.get_subscription_count() > 0, UP), \
            procs.log(camera)
        probe.spin_for(0.5)

        def refused():
            for msg in reversed(diags):
                for st in msg.status:
                    if st.name == 'taclink_camera: images':
                        return {kv.key: kv.value for kv in st.values}
            return {}
        keys = ('refused_wrong_count', 'refused_wrong_fields', 'refused_non_finite',
                'refused_wrong_frame')
        # one at a time, as a stream the camera keeps up with (clouds that wait behind a newer
        # one are passed over unseen: the camera renders the newest)
        for n, msg in enumerate(bad, start=1):
            pub.publish(msg)
            assert probe.spin_until(lambda: refused().get('refused') == str(n), UP), \
                (n, refused(), procs.log(camera))
        pub.publish(point_cloud(_time(5), 'taclink', FIELDS, good))
        assert probe.spin_until(lambda: images and all(refused().get(k) == '1' for k in keys),
                                UP), (refused(), procs.log(camera))
        assert [msg.header.stamp.sec for msg in images] == [5]        # only the good cloud
        assert refused()['refused'] == '4' and refused()['clouds_passed_over'] == '0'
    assert camera.poll() is None
    assert 'node cloud refused' in procs.log(camera)


def _time(sec: int):
    from builtin_interfaces.msg import Time
    return Time(sec=sec, nanosec=0)
