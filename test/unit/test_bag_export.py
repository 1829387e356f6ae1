"""CSV export of a topic's numeric fields."""

import csv
import io

from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer as Ros2Writer
import pytest

from tactile_arm.bag import BagError, BagWriter, export_csv, message_definition

T0 = 1_650_000_000_123_456_789


def encode_cdr(type_name, messages):
    """CDR bytes of ``messages`` (dicts), encoded by mcap_ros2's own ROS 2 writer."""
    definition = message_definition(type_name)
    buffer = io.BytesIO()
    with Ros2Writer(buffer, compression=CompressionType.NONE) as writer:
        schema = writer.register_msgdef(type_name, definition.text)
        for message in messages:
            writer.write_message('/encode', schema, message, log_time=0)
    buffer.seek(0)
    return [m.data for _, _, m in make_reader(buffer).iter_messages(log_time_order=False)]


@pytest.fixture
def bag(tmp_path):
    states = [{'header': {'stamp': {'sec': 12, 'nanosec': 5 + i}, 'frame_id': 'base'},
               'name': ['shoulder', 'elbow'], 'position': [0.5 * i, -1.0],
               'velocity': [0.25] * (1 + i), 'effort': []} for i in range(3)]
    wrenches = [{'header': {'stamp': {'sec': 3, 'nanosec': 0}, 'frame_id': 'tool'},
                 'wrench': {'force': {'x': 1.5, 'y': -2.0, 'z': 0.0},
                            'torque': {'x': 0.0, 'y': 0.0, 'z': 0.125}}}]
    directory = tmp_path / 'bag'
    with BagWriter(directory) as writer:
        writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
        writer.add_topic('/contact/wrench', 'geometry_msgs/msg/WrenchStamped')
        for i, data in enumerate(encode_cdr('sensor_msgs/msg/JointState', states)):
            writer.write('/joint_states', data, T0 + i * 1_000_000)
        for data in encode_cdr('geometry_msgs/msg/WrenchStamped', wrenches):
            writer.write('/contact/wrench', data, T0 + 10)
    return directory


def read_csv(path):
    with open(path, newline='') as stream:
        return list(csv.reader(stream))


def test_joint_states_flattened_with_union_of_array_columns(bag, tmp_path):
    out = tmp_path / 'joint_states.csv'
    assert export_csv(bag, '/joint_states', out) == 3
    rows = read_csv(out)
    assert rows[0] == ['log_time', 'header.stamp', 'position[0]', 'position[1]', 'velocity[0]',
                       'velocity[1]', 'velocity[2]']
    assert rows[1] == ['1650000000.123456789', '12.000000005', '0.0', '-1.0', '0.25', '', '']
    assert rows[3] == ['1650000000.125456789', '12.000000007', '1.0', '-1.0', '0.25', '0.25',
                       '0.25']


def test_nested_fields_are_dotted(bag, tmp_path):
    out = tmp_path / 'wrench.csv'
    assert export_csv(bag, '/contact/wrench', out) == 1
    assert read_csv(out) == [
        ['log_time', 'header.stamp', 'wrench.force.x', 'wrench.force.y', 'wrench.force.z',
         'wrench.torque.x', 'wrench.torque.y', 'wrench.torque.z'],
        ['1650000000.123456799', '3.000000000', '1.5', '-2.0', '0.0', '0.0', '0.0', '0.125']]


def test_unknown_topic_names_the_topics_there_are(bag, tmp_path):
    with pytest.raises(BagError, match='no topic /nope.*/contact/wrench, /joint_states'):
        export_csv(bag, '/nope', tmp_path / 'x.csv')
