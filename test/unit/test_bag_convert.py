"""bag convert: a topic subset over a time window, byte for byte, QoS and type hash kept."""

from pathlib import Path

import pytest
from mcap.reader import make_reader

from tactile_arm.bag import BagError, BagReader, BagWriter, convert
from test_bag_writer_reader import encode_cdr, joint_state, SENSOR_QOS, T0, wrench


def make_bag(directory: Path) -> None:
    states = encode_cdr('sensor_msgs/msg/JointState', [joint_state(i) for i in range(100)])
    wrenches = encode_cdr('geometry_msgs/msg/WrenchStamped', [wrench(i) for i in range(10)])
    with BagWriter(directory) as writer:
        writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState',
                         offered_qos_profiles=[SENSOR_QOS])
        writer.add_topic('/contact/wrench', 'geometry_msgs/msg/WrenchStamped')
        for i, data in enumerate(states):                        # 1 kHz for 0.1 s
            writer.write('/joint_states', data, T0 + i * 1_000_000, T0 + i * 1_000_000 - 7)
        for i, data in enumerate(wrenches):                      # 100 Hz
            writer.write('/contact/wrench', data, T0 + i * 10_000_000 + 500)


def test_a_window_of_one_topic_is_copied_byte_for_byte(tmp_path):
    make_bag(tmp_path / 'in')
    result = convert(tmp_path / 'in', tmp_path / 'out', topics=['/joint_states'],
                     start_s=0.020, duration_s=0.030)
    assert result.counts == {'/joint_states': 31}             # 20..50 ms inclusive
    source = {m.log_time_ns: m for m in BagReader(tmp_path / 'in').messages(['/joint_states'])}
    out = BagReader(tmp_path / 'out', strict=True)
    copied = list(out.messages())
    assert [m.log_time_ns - T0 for m in copied] == [i * 1_000_000 for i in range(20, 51)]
    for m in copied:
        assert m.data == source[m.log_time_ns].data
        assert m.publish_time_ns == source[m.log_time_ns].publish_time_ns
    before = BagReader(tmp_path / 'in').topics()['/joint_states']
    assert out.topics()['/joint_states'] == before              # type, hash, offered QoS
    assert set(out.topics()) == {'/joint_states'}
    with open(next((tmp_path / 'out').glob('*.mcap')), 'rb') as stream:   # independent reader
        reader = make_reader(stream)
        assert {c.compression for c in reader.get_summary().chunk_indexes} == {'zstd'}
        assert sum(1 for _ in reader.iter_messages()) == 31


def test_exclude_and_errors(tmp_path):
    make_bag(tmp_path / 'in')
    result = convert(tmp_path / 'in', tmp_path / 'out', exclude='^/joint', compression='none')
    assert result.counts == {'/contact/wrench': 10}
    with pytest.raises(BagError, match='no topic /nope'):
        convert(tmp_path / 'in', tmp_path / 'out2', topics=['/nope'])
    with pytest.raises(BagError, match='duration'):
        convert(tmp_path / 'in', tmp_path / 'out3', duration_s=0.0)
