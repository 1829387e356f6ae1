"""Message definitions for MCAP schemas, as rosbag2 Jazzy builds them."""

import json
from pathlib import Path

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
import pytest

from tactile_arm.bag import message_definition, UnknownMessageTypeError
from tactile_arm.bag.msgdefs import search_prefixes, split_type_name

SEPARATOR = '\n' + '=' * 80 + '\n'


def share_file(relative: str) -> Path:
    for prefix in search_prefixes():
        path = prefix / 'share' / relative
        if path.is_file():
            return path
    raise AssertionError(f'{relative} not installed')


def test_joint_state_text_is_root_then_each_dependency_once():
    definition = message_definition('sensor_msgs/msg/JointState')
    root = share_file('sensor_msgs/msg/JointState.msg').read_text()
    header = share_file('std_msgs/msg/Header.msg').read_text()
    time = share_file('builtin_interfaces/msg/Time.msg').read_text()
    assert definition.text == (root + SEPARATOR + 'MSG: std_msgs/Header\n' + header
                               + SEPARATOR + 'MSG: builtin_interfaces/Time\n' + time)
    assert definition.encoding == 'ros2msg'
    assert definition.type_name == 'sensor_msgs/msg/JointState'


def test_dependencies_sorted_depth_first_and_not_repeated():
    # WrenchStamped: Header, Wrench(force: Vector3, torque: Vector3); Vector3 appears once.
    definition = message_definition('geometry_msgs/WrenchStamped')
    assert definition.dependencies == ('geometry_msgs/Wrench', 'geometry_msgs/Vector3',
                                       'std_msgs/Header', 'builtin_interfaces/Time')
    assert definition.text.count('MSG: geometry_msgs/Vector3\n') == 1
    assert definition.text.count(SEPARATOR) == 4


def test_same_package_field_types_get_their_package():
    definition = message_definition('std_msgs/msg/Float64MultiArray')
    assert definition.dependencies == ('std_msgs/MultiArrayLayout',
                                       'std_msgs/MultiArrayDimension')


def test_schema_text_parses_with_mcap_ros2():
    definition = message_definition('sensor_msgs/msg/CameraInfo')
    schema = Schema(id=1, name=definition.type_name, encoding=definition.encoding,
                    data=definition.text.encode())
    assert callable(DecoderFactory().decoder_for('cdr', schema))


def test_type_hash_comes_from_the_type_description():
    definition = message_definition('sensor_msgs/msg/JointState')
    description = json.loads(share_file('sensor_msgs/msg/JointState.json').read_text())
    expected = [entry['hash_string'] for entry in description['type_hashes']
                if entry['type_name'] == 'sensor_msgs/msg/JointState']
    assert definition.type_hash == expected[0]
    assert definition.type_hash.startswith('RIHS01_') and len(definition.type_hash) == 71


def test_unknown_type_is_a_clear_error():
    with pytest.raises(UnknownMessageTypeError, match='nonexistent_msgs/msg/Thing'):
        message_definition('nonexistent_msgs/msg/Thing')
    with pytest.raises(UnknownMessageTypeError, match='sensor_msgs/msg/NoSuchType'):
        message_definition('sensor_msgs/msg/NoSuchType')
    with pytest.raises(UnknownMessageTypeError, match='not of the form'):
        split_type_name('JointState')


def test_ament_prefix_path_is_searched(tmp_path, monkeypatch):
    msg_dir = tmp_path / 'share' / 'fake_msgs' / 'msg'
    msg_dir.mkdir(parents=True)
    (msg_dir / 'Thing.msg').write_text('Part[] parts\nint32 id\n')
    (msg_dir / 'Part.msg').write_text('float64 value\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    definition = message_definition('fake_msgs/msg/Thing')
    assert definition.text == ('Part[] parts\nint32 id\n' + SEPARATOR
                               + 'MSG: fake_msgs/Part\nfloat64 value\n')
    assert definition.type_hash == ''
