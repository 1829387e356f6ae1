"""Bag writer round trips, checked with an independent reader (mcap's, decoding with mcap_ros2)."""

import io
from pathlib import Path
import struct
from types import SimpleNamespace

from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer
import pytest
import yaml

from tactile_arm.bag import (BagError, BagReader, BagWriter, INFINITE, info, message_definition,
                             qos_from_profile, QosDuration, QosProfile,
                             UnknownMessageTypeError)

T0 = 1_700_000_000_000_000_000  # ns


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


def joint_state(i):
    return {'header': {'stamp': {'sec': i // 1000, 'nanosec': (i % 1000) * 10 ** 6},
                       'frame_id': 'base_link'},
            'name': ['j1', 'j2', 'j3', 'j4'],
            'position': [0.001 * i, -0.5, 1.25, 2.0 + i],
            'velocity': [0.1, 0.2, 0.3, 0.4], 'effort': []}


def wrench(i):
    return {'header': {'stamp': {'sec': 5, 'nanosec': i}, 'frame_id': 'tool'},
            'wrench': {'force': {'x': 0.5 * i, 'y': 0.0, 'z': -1.5},
                       'torque': {'x': 0.0, 'y': 0.25, 'z': float(i)}}}


def image(i):
    return {'header': {'stamp': {'sec': 1, 'nanosec': 2}, 'frame_id': 'skin'},
            'height': 6, 'width': 10, 'encoding': 'mono8', 'is_bigendian': 0, 'step': 10,
            'data': bytes((i + k) % 256 for k in range(60))}


SENSOR_QOS = QosProfile(history='keep_last', depth=5, reliability='best_effort',
                        durability='volatile', deadline=INFINITE, lifespan=INFINITE,
                        liveliness='automatic', liveliness_lease_duration=INFINITE)
LATCHED_QOS = QosProfile(history='keep_all', depth=0, reliability='reliable',
                         durability='transient_local',
                         lifespan=QosDuration(10, 0), liveliness='manual_by_topic')

STREAMS = {  # topic: (type, builder, count, period ns, qos)
    '/joint_states': ('sensor_msgs/msg/JointState', joint_state, 300, 1_000_000, [SENSOR_QOS]),
    '/contact/wrench': ('geometry_msgs/msg/WrenchStamped', wrench, 60, 5_000_000,
                        [SENSOR_QOS, LATCHED_QOS]),
    '/skin/forearm/taxels': ('sensor_msgs/msg/Image', image, 30, 10_000_000, []),
}


def expected_messages():
    """(log_time, topic, type, dict, cdr) for every stream, interleaved by time."""
    result = []
    for topic, (type_name, builder, count, period, _) in STREAMS.items():
        values = [builder(i) for i in range(count)]
        for i, (value, data) in enumerate(zip(values, encode_cdr(type_name, values))):
            result.append((T0 + i * period, topic, type_name, value, data))
    return sorted(result, key=lambda item: (item[0], list(STREAMS).index(item[1])))


def write_bag(directory, messages, **options):
    with BagWriter(directory, **options) as writer:
        for topic, (type_name, _, _, _, qos) in STREAMS.items():
            writer.add_topic(topic, type_name, offered_qos_profiles=qos)
        for log_time, topic, _, _, data in messages:
            writer.write(topic, data, log_time, publish_time_ns=log_time - 7)
    return writer


def independent_read(paths):
    """All messages of the files, decoded by mcap + mcap_ros2: (path, schema, channel, msg...)."""
    result = []
    for path in paths:
        with open(path, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            assert reader.get_header().profile == 'ros2'
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                result.append((path, schema, channel, message, decoded))
    return result


def assert_decoded_equals(decoded, expected):
    """Every field of the expected dict is in the decoded message with the same value."""
    for key, value in expected.items():
        actual = getattr(decoded, key)
        if isinstance(value, dict):
            assert_decoded_equals(actual, value)
        else:
            assert actual == value, key


@pytest.fixture(scope='module')
def messages():
    return expected_messages()


@pytest.mark.parametrize('compression', ['none', 'zstd', 'lz4'])
def test_round_trip_every_message_with_independent_reader(tmp_path, messages, compression):
    bag = tmp_path / 'run'
    write_bag(bag, messages, compression=compression, chunk_size=8 * 1024)
    files = sorted(bag.glob('*.mcap'))
    assert [f.name for f in files] == ['run_0.mcap']
    read = independent_read(files)
    assert len(read) == len(messages) == 390
    for (_, schema, channel, message, decoded), expected in zip(read, messages):
        log_time, topic, type_name, value, data = expected
        assert (channel.topic, schema.name, message.log_time) == (topic, type_name, log_time)
        assert message.publish_time == log_time - 7
        assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
        assert bytes(message.data) == data
        assert_decoded_equals(decoded, value)
    with open(files[0], 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert len(summary.chunk_indexes) > 3
    wanted = '' if compression == 'none' else compression
    assert {index.compression for index in summary.chunk_indexes} == {wanted}
    assert summary.statistics.message_count == 390


def test_bag_reader_yields_the_same_messages_in_time_order(tmp_path, messages):
    bag = tmp_path / 'run'
    write_bag(bag, messages)
    reader = BagReader(bag)
    read = list(reader)
    assert reader.problems == [] and reader.from_metadata_file
    assert [(m.log_time_ns, m.topic, m.type_name, m.data) for m in read] == [
        (t, topic, type_name, data) for t, topic, type_name, _, data in messages]
    assert all(m.publish_time_ns == m.log_time_ns - 7 for m in read)
    only = list(reader.messages(['/contact/wrench']))
    assert len(only) == 60 and {m.topic for m in only} == {'/contact/wrench'}


def test_metadata_yaml_agrees_with_mcap_channels(tmp_path, messages):
    bag = tmp_path / 'run'
    write_bag(bag, messages, compression='zstd')
    document = yaml.safe_load((bag / 'metadata.yaml').read_text())
    meta = document['rosbag2_bagfile_information']
    assert (meta['version'], meta['storage_identifier'], meta['ros_distro']) == (9, 'mcap',
                                                                                 'jazzy')
    assert meta['compression_format'] == '' and meta['compression_mode'] == ''
    assert meta['message_count'] == 390
    assert meta['starting_time']['nanoseconds_since_epoch'] == T0
    assert meta['duration']['nanoseconds'] == 299 * 1_000_000
    assert meta['relative_file_paths'] == ['run_0.mcap']
    assert meta['files'][0]['message_count'] == 390
    with open(bag / 'run_0.mcap', 'rb') as stream:
        summary = make_reader(stream).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    counts = dict.fromkeys(channels, 0)
    for channel_id, count in summary.statistics.channel_message_counts.items():
        counts[summary.channels[channel_id].topic] = count
    assert len(meta['topics_with_message_count']) == 3
    for entry in meta['topics_with_message_count']:
        topic = entry['topic_metadata']
        channel = channels[topic['name']]
        assert summary.schemas[channel.schema_id].name == topic['type']
        assert channel.message_encoding == topic['serialization_format'] == 'cdr'
        assert yaml.safe_load(channel.metadata['offered_qos_profiles']) == \
            topic['offered_qos_profiles']
        assert channel.metadata['topic_type_hash'] == topic['type_description_hash']
        assert topic['type_description_hash'] == message_definition(topic['type']).type_hash
        assert counts[topic['name']] == entry['message_count']
    qos = meta['topics_with_message_count'][1]['topic_metadata']['offered_qos_profiles']
    assert qos[1] == {'history': 'keep_all', 'depth': 0, 'reliability': 'reliable',
                      'durability': 'transient_local', 'deadline': {'sec': 0, 'nsec': 0},
                      'lifespan': {'sec': 10, 'nsec': 0}, 'liveliness': 'manual_by_topic',
                      'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
                      'avoid_ros_namespace_conventions': False}
    assert qos[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    assert list(qos[0]) == ['history', 'depth', 'reliability', 'durability', 'deadline',
                            'lifespan', 'liveliness', 'liveliness_lease_duration',
                            'avoid_ros_namespace_conventions']


def test_each_file_carries_the_rosbag2_metadata_record(tmp_path, messages):
    bag = tmp_path / 'run'
    write_bag(bag, messages)
    with open(bag / 'run_0.mcap', 'rb') as stream:
        records = [m for m in make_reader(stream).iter_metadata() if m.name == 'rosbag2']
    stored = yaml.safe_load(records[-1].metadata['serialized_metadata'])
    assert stored['version'] == 9 and stored['message_count'] == 390
    assert stored['ros_distro'] == 'jazzy'


def test_zstd_compresses(tmp_path):
    values = [joint_state(i) for i in range(400)]
    data = encode_cdr('sensor_msgs/msg/JointState', values)
    sizes = {}
    for compression in ('none', 'zstd'):
        with BagWriter(tmp_path / compression, compression=compression) as writer:
            writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
            for i, cdr in enumerate(data):
                writer.write('/joint_states', cdr, T0 + i * 1000)
        sizes[compression] = (tmp_path / compression / f'{compression}_0.mcap').stat().st_size
    assert sizes['zstd'] < 0.5 * sizes['none']
    assert len(list(BagReader(tmp_path / 'zstd'))) == 400


def test_split_by_size(tmp_path, messages):
    bag = tmp_path / 'big'
    write_bag(bag, messages, max_bag_size=12_000, chunk_size=2_000)
    files = sorted(bag.glob('*.mcap'), key=lambda p: int(p.stem.split('_')[-1]))
    assert len(files) >= 4
    meta = info(bag).metadata
    assert meta.relative_file_paths == [f.name for f in files]
    read = independent_read(files)
    assert [bytes(r[3].data) for r in read] == [m[4] for m in messages]
    for path, file_info in zip(files, meta.files):
        times = [r[3].log_time for r in read if r[0] == path]
        assert file_info.message_count == len(times)
        assert file_info.starting_time_ns == min(times)
        assert file_info.duration_ns == max(times) - min(times)
    for path in files[:-1]:
        with open(path, 'rb') as stream:
            summary = make_reader(stream).get_summary()
        data_end = max(c.chunk_start_offset + c.chunk_length for c in summary.chunk_indexes)
        assert data_end <= 12_000
        assert {c.topic for c in summary.channels.values()} == set(STREAMS)


def test_split_by_duration(tmp_path):
    values = [joint_state(i) for i in range(25)]
    with BagWriter(tmp_path / 'd', max_bag_duration=0.5) as writer:
        writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState')
        for i, cdr in enumerate(encode_cdr('sensor_msgs/msg/JointState', values)):
            writer.write('/joint_states', cdr, T0 + i * 100_000_000)  # 10 Hz for 2.5 s
    meta = info(tmp_path / 'd').metadata
    assert [f.message_count for f in meta.files] == [5, 5, 5, 5, 5]
    assert [f.starting_time_ns - T0 for f in meta.files] == [0, 5e8, 1e9, 1.5e9, 2e9]
    assert all(f.duration_ns == 400_000_000 for f in meta.files)
    assert meta.duration_ns == 2_400_000_000 and meta.message_count == 25


def test_writer_refuses_bad_input(tmp_path):
    with pytest.raises(UnknownMessageTypeError, match='nope_msgs/msg/Nothing'):
        with BagWriter(tmp_path / 'a') as writer:
            writer.add_topic('/x', 'nope_msgs/msg/Nothing')
    with BagWriter(tmp_path / 'b') as writer:
        with pytest.raises(BagError, match='/y was not added'):
            writer.write('/y', b'\x00\x01\x00\x00', T0)
        writer.add_topic('/y', 'std_msgs/msg/Float64MultiArray')
        with pytest.raises(BagError, match='already has type'):
            writer.add_topic('/y', 'sensor_msgs/msg/JointState')
    with pytest.raises(BagError, match='not an empty directory'):
        BagWriter(tmp_path / 'b')
    with pytest.raises(BagError, match='compression'):
        BagWriter(tmp_path / 'c', compression='gzip')


def test_empty_bag_is_readable(tmp_path):
    with BagWriter(tmp_path / 'e') as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
    bag_info = info(tmp_path / 'e')
    assert bag_info.message_count == 0 and bag_info.start_ns is None
    assert bag_info.metadata.starting_time_ns == 2 ** 63 - 1
    assert bag_info.topic_counts() == {'/clock': ('rosgraph_msgs/msg/Clock', 0)}
    assert list(BagReader(tmp_path / 'e')) == []


def test_hand_built_cdr_matches_mcap_ros2_encoding():
    # rosgraph_msgs/Clock {clock: {sec: 7, nanosec: 9}}: little-endian CDR header + 2 ints.
    by_hand = b'\x00\x01\x00\x00' + struct.pack('<iI', 7, 9)
    assert encode_cdr('rosgraph_msgs/msg/Clock', [{'clock': {'sec': 7, 'nanosec': 9}}]) == [
        by_hand]


def test_qos_from_an_rclpy_like_profile():
    policy = SimpleNamespace  # rclpy policies are IntEnums: only .value is read
    profile = SimpleNamespace(
        history=policy(value=3), depth=0, reliability=policy(value=2),
        durability=policy(value=1), deadline=SimpleNamespace(nanoseconds=2 ** 63 - 1),
        lifespan=SimpleNamespace(nanoseconds=1_500_000_000), liveliness=policy(value=1),
        liveliness_lease_duration=SimpleNamespace(nanoseconds=0),
        avoid_ros_namespace_conventions=False)
    qos = qos_from_profile(profile)
    assert qos == QosProfile(history='unknown', depth=0, reliability='best_effort',
                             durability='transient_local', deadline=INFINITE,
                             lifespan=QosDuration(1, 500_000_000), liveliness='automatic')
    assert QosProfile.from_dict({'history': 1, 'depth': 3, 'reliability': 1, 'durability': 2,
                                 'liveliness': 1}).history == 'keep_last'
    with pytest.raises(ValueError, match='reliability'):
        QosProfile(reliability='sometimes')


def test_no_rclpy_import_in_the_bag_library():
    source = Path(__file__).resolve().parents[2] / 'tactile_arm' / 'bag'
    for path in source.glob('*.py'):
        for line in path.read_text().splitlines():
            assert not line.lstrip().startswith(('import rclpy', 'from rclpy')), path
