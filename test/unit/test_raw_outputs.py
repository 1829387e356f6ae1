"""The serialized-message templates of the high-rate publishers against rclpy's own CDR."""

import math

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tactile_arm.ros import raw_inputs, raw_outputs

NAMES = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
         'wrist_2_joint', 'wrist_3_joint')


@pytest.mark.parametrize('names', [NAMES, ('a',), ('j1', 'joint_two', 'x3', 'elbow')])
def test_joint_state_template_is_what_rclpy_reads_and_writes(names):
    rng = np.random.default_rng(len(names))
    q, qd, tau = (rng.normal(size=len(names)) for _ in range(3))
    stamp_ns = 1_797_000_123_456_789_123
    data = raw_outputs.JointStateTemplate(names).serialize(stamp_ns, q, qd, tau)
    msg = deserialize_message(data, JointState)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(stamp_ns, 10 ** 9)
    assert list(msg.name) == list(names) and msg.header.frame_id == ''
    np.testing.assert_array_equal(msg.position, q)
    np.testing.assert_array_equal(msg.velocity, qd)
    np.testing.assert_array_equal(msg.effort, tau)
    # as long as what rclpy writes (its alignment padding bytes are not zeroed, and its
    # buffer may run past the CDR length)
    assert len(serialize_message(msg)) >= len(data)
    fields = raw_inputs.joint_state_fields(data)
    assert fields.name == list(names)
    np.testing.assert_array_equal(fields.velocity, qd)


def test_joint_state_template_refuses_a_wrong_count():
    with pytest.raises(ValueError, match='5 values for 6 joints'):
        raw_outputs.JointStateTemplate(NAMES).serialize(0, np.zeros(5), np.zeros(6),
                                                        np.zeros(6))


def test_joint_state_template_without_positions():
    template = raw_outputs.JointStateTemplate(NAMES[:2], arrays=('velocity', 'effort'))
    msg = deserialize_message(template.serialize(5, velocity=[0.5, -0.5], effort=[1.0, 2.0]),
                              JointState)
    assert len(msg.position) == 0 and list(msg.velocity) == [0.5, -0.5]
    assert list(msg.effort) == [1.0, 2.0]
    with pytest.raises(ValueError, match='has no position'):
        template.serialize(5, position=[0.0, 0.0], velocity=[0, 0], effort=[0, 0])
    with pytest.raises(ValueError, match='no JointState array'):
        raw_outputs.JointStateTemplate(NAMES, arrays=('accel',))


@pytest.mark.parametrize('cls,count', [(WrenchStamped, 6), (PointStamped, 3)])
def test_stamped_doubles_templates(cls, count):
    values = np.arange(1.0, count + 1.0) * math.pi
    data = raw_outputs.StampedDoublesTemplate('world', count).serialize(12_000_000_001, values)
    msg = deserialize_message(data, cls)
    assert msg.header.frame_id == 'world'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 1)
    if cls is WrenchStamped:
        got = [msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z,
               msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z]
    else:
        got = [msg.point.x, msg.point.y, msg.point.z]
    np.testing.assert_array_equal(got, values)
    assert len(serialize_message(msg)) >= len(data)
    with pytest.raises(ValueError):
        raw_outputs.StampedDoublesTemplate('world', count).serialize(0, values[:-1])


def test_command_and_clock_templates():
    values = [0.25, -0.5, 0.0, 1e-9]
    data = raw_outputs.Float64ArrayTemplate(4).serialize(values)
    msg = deserialize_message(data, Float64MultiArray)
    assert list(msg.data) == values and not msg.layout.dim and msg.layout.data_offset == 0
    assert len(serialize_message(msg)) >= len(data)
    with pytest.raises(ValueError, match='the command has 4'):
        raw_outputs.Float64ArrayTemplate(4).serialize([1.0])
    clock = deserialize_message(raw_outputs.clock(3_500_000_000), Clock)
    assert (clock.clock.sec, clock.clock.nanosec) == (3, 500_000_000)


def _fields_equal(a, b):
    assert (a.sec, a.nanosec, a.frame_id, list(a.name)) == (b.sec, b.nanosec, b.frame_id,
                                                            list(b.name))
    for x, y in ((a.position, b.position), (a.velocity, b.velocity), (a.effort, b.effort)):
        np.testing.assert_array_equal(x, y)


def test_joint_state_reader_reads_what_the_full_parse_reads():
    reader = raw_inputs.JointStateReader()
    template = raw_outputs.JointStateTemplate(NAMES)
    rng = np.random.default_rng(7)
    for k in range(5):                       # the fast path after the first message
        data = template.serialize(10 ** 9 * k + 5, *rng.normal(size=(3, 6)))
        _fields_equal(reader.read(data), raw_inputs.joint_state_fields(data))
    # other names, another count in one array, rclpy's own bytes, a frame: all read right
    other = raw_outputs.JointStateTemplate(('a', 'b', 'c', 'd', 'e', 'f'))
    no_velocity = raw_outputs.JointStateTemplate(NAMES, arrays=('position', 'effort'))
    msg = JointState(name=list(NAMES), position=[1.0] * 6, velocity=[2.0] * 6, effort=[])
    msg.header.frame_id = 'base'
    for data in (other.serialize(1, *np.ones((3, 6))),
                 no_velocity.serialize(2, position=np.ones(6), effort=np.ones(6)),
                 template.serialize(3, *np.zeros((3, 6))),
                 bytes(serialize_message(msg))):
        _fields_equal(reader.read(data), raw_inputs.joint_state_fields(data))
        _fields_equal(reader.read(data), raw_inputs.joint_state_fields(data))   # fast path
    # the counts moved between the arrays: not mistaken for the kept layout
    a = raw_outputs.JointStateTemplate(NAMES[:2], arrays=('position', 'velocity'))
    b = raw_outputs.JointStateTemplate(NAMES[:2], arrays=('position', 'effort'))
    first = a.serialize(1, position=[1.0, 2.0], velocity=[3.0, 4.0])
    second = b.serialize(2, position=[1.0, 2.0], effort=[5.0, 6.0])
    reader.read(first)
    got = reader.read(second)
    assert len(got.velocity) == 0 and list(got.effort) == [5.0, 6.0]
    with pytest.raises(raw_inputs.CdrError):
        reader.read(first[:-3])


def test_image_and_camera_info_templates():
    from sensor_msgs.msg import CameraInfo, Image
    pixels = bytes(range(256)) * 3
    data = raw_outputs.ImageTemplate('taclink_cam0', 24, 32, 'mono8', 32).serialize(
        7_000_000_003, pixels)
    msg = deserialize_message(data, Image)
    assert (msg.header.frame_id, msg.height, msg.width, msg.encoding, msg.step) == (
        'taclink_cam0', 24, 32, 'mono8', 32)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 3)
    assert bytes(msg.data) == pixels and msg.is_bigendian == 0
    fields = raw_inputs.image_fields(data)
    assert bytes(fields.data) == pixels and fields.frame_id == 'taclink_cam0'
    with pytest.raises(ValueError, match='the image has 768'):
        raw_outputs.ImageTemplate('c', 24, 32, 'mono8', 32).serialize(0, pixels[:-1])
    k = [float(v) for v in range(9)]
    info = raw_outputs.camera_info('taclink_cam1', 240, 320, 'equidistant', [0.1, -0.2, 0, 0],
                                   k, [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], [2.0] * 12)
    got = deserialize_message(info.serialize(5_500_000_000), CameraInfo)
    assert got.header.frame_id == 'taclink_cam1' and (got.height, got.width) == (240, 320)
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == (5, 500_000_000)
    assert got.distortion_model == 'equidistant' and list(got.d) == [0.1, -0.2, 0, 0]
    assert list(got.k) == k and list(got.p) == [2.0] * 12 and got.r[4] == 1.0
    assert got.binning_x == 0 and not got.roi.do_rectify


def test_float64_array_data_reads_commands_with_and_without_a_layout():
    from std_msgs.msg import MultiArrayDimension
    plain = raw_outputs.Float64ArrayTemplate(3).serialize([0.5, -1.0, 2.0])
    assert list(raw_inputs.float64_array_data(plain)) == [0.5, -1.0, 2.0]
    msg = Float64MultiArray(data=[1.0, 2.0])
    msg.layout.dim = [MultiArrayDimension(label='joints', size=2, stride=2)]
    assert list(raw_inputs.float64_array_data(bytes(serialize_message(msg)))) == [1.0, 2.0]
    assert len(raw_inputs.float64_array_data(bytes(serialize_message(Float64MultiArray()))
                                             )) == 0
    with pytest.raises(raw_inputs.CdrError):
        raw_inputs.float64_array_data(plain[:-8])
    with pytest.raises(raw_inputs.CdrError):
        raw_inputs.float64_array_data(b'\x00\x01\x00\x00' + b'\xff' * 12)
