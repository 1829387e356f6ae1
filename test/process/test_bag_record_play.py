"""`tactile-arm bag record` and `bag play` as processes on a live graph, checked independently.

The bags are read back with mcap's own reader and mcap_ros2's decoder (not tactile_arm.bag).
"""

import signal
import time
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from conftest import tactile_arm_cmd, wait_for_log
from ros_probe import GraphProbe

pytestmark = pytest.mark.process
UP = 40.0   # s: start-up and discovery under load on a 2-core machine


def start_recorder(procs, directory: Path, *arguments: str):
    return procs.start(tactile_arm_cmd() + ['bag', 'record', '-o', str(directory), *arguments],
                       name='recorder')


def read_independently(directory: Path):
    """metadata.yaml, and per topic the (log time, publish time, data, decoded) in file order."""
    metadata = yaml.safe_load((directory / 'metadata.yaml').read_text())
    info = metadata['rosbag2_bagfile_information']
    messages: Dict[str, List] = {}
    channels = {}
    for entry in info['relative_file_paths']:
        with open(directory / entry, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            assert summary is not None, f'{entry} has no summary'
            for channel in summary.channels.values():
                schema = summary.schemas[channel.schema_id]
                assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
                channels[channel.topic] = (schema.name, dict(channel.metadata))
            for _, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=False):
                messages.setdefault(channel.topic, []).append(
                    (message.log_time, message.publish_time, message.data, decoded))
    return info, channels, messages


def check_metadata_agrees(info, channels, messages) -> None:
    """Counts, types, QoS and type hashes of metadata.yaml match the MCAP files."""
    total = 0
    for entry in info['topics_with_message_count']:
        topic = entry['topic_metadata']
        name = topic['name']
        assert entry['message_count'] == len(messages.get(name, [])), name
        total += entry['message_count']
        type_name, metadata = channels[name]
        assert type_name == topic['type']
        assert yaml.safe_load(metadata['offered_qos_profiles']) == topic['offered_qos_profiles']
        assert metadata['topic_type_hash'] == topic['type_description_hash']
        assert topic['type_description_hash'].startswith('RIHS01_')
    assert info['message_count'] == total


def stamps_s(items) -> np.ndarray:
    return np.array([d.header.stamp.sec + d.header.stamp.nanosec * 1e-9 for *_, d in items])


def _let_it_record(count: int) -> None:
    """Until a probe has received ``count`` joint states (the recorder, subscribed before,
    has them too): by the stream, not by seconds, which a slow driver fills with fewer."""
    with GraphProbe() as probe:
        states = probe.collect(JointState, '/joint_states')
        assert probe.spin_until(lambda: len(states) >= count, UP), \
            f'{len(states)} joint states in {UP:g} s'


def test_record_the_driver_then_read_back_independently(procs, tmp_path):
    driver = procs.start(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                              'publish_clock:=true'], name='arm_driver')
    bag = tmp_path / 'driver_bag'
    recorder = start_recorder(procs, bag, '/joint_states', '/clock', '/diagnostics')
    wait_for_log(procs, recorder, ['recording /joint_states', 'recording /clock',
                                   'recording /diagnostics'])
    wait_for_log(procs, driver, ['the world runs'])     # after its start check
    _let_it_record(1600)
    assert procs.stop(recorder, signal.SIGINT, timeout=20) == 0, procs.log(recorder)
    log = procs.log(recorder)
    assert 'SIGINT: closing the bag' in log and 'recorded ' in log

    info, channels, messages = read_independently(bag)
    check_metadata_agrees(info, channels, messages)
    assert set(messages) == {'/joint_states', '/clock', '/diagnostics'}
    qos = {e['topic_metadata']['name']: e['topic_metadata']['offered_qos_profiles']
           for e in info['topics_with_message_count']}
    assert qos['/joint_states'][0]['reliability'] == 'reliable'

    for topic, items in messages.items():      # receive order = log time order, per topic
        log_times = [m[0] for m in items]
        assert log_times == sorted(log_times), topic
    joint_states = messages['/joint_states']
    assert all(len(d.name) == 6 and len(d.position) == 6 for *_, d in joint_states)
    stamps = stamps_s(joint_states)
    steps = np.diff(stamps)
    assert (steps > 0).all(), 'header stamps not strictly increasing'
    assert steps.max() <= 0.050, f'a gap of {steps.max() * 1e3:.1f} ms in /joint_states'
    sim_rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert sim_rate == pytest.approx(500.0, rel=0.02), sim_rate   # 500 Hz in sim time
    assert len(joint_states) > 1000
    clock = np.array([d.clock.sec + d.clock.nanosec * 1e-9 for *_, d in messages['/clock']])
    assert (np.diff(clock) > 0).all() and np.diff(clock).max() <= 0.050
    assert all(d.status for *_, d in messages['/diagnostics'])


def test_sigkill_loses_at_most_the_last_chunk_and_reindex_repairs(procs, tmp_path):
    driver = procs.start(tactile_arm_cmd() + ['run', 'arm_driver', '--ros-args', '-p',
                                              'publish_clock:=true'], name='arm_driver')
    bag = tmp_path / 'killed'
    recorder = start_recorder(procs, bag, '/joint_states', '/clock', '--flush-period', '0.5')
    wait_for_log(procs, recorder, ['recording /joint_states', 'recording /clock'])
    wait_for_log(procs, driver, ['the world runs'])     # after its start check
    _let_it_record(1600)
    killed_ns = time.time_ns()
    procs.stop(recorder, signal.SIGKILL)
    assert not (bag / 'metadata.yaml').exists()

    info = procs.run(tactile_arm_cmd() + ['bag', 'info', str(bag)])
    assert info.returncode == 1
    assert 'killed_0.mcap: truncated' in info.stderr and 'metadata.yaml is missing' in info.stderr
    assert 'Topic: /joint_states' in info.stdout
    reindex = procs.run(tactile_arm_cmd() + ['bag', 'reindex', str(bag)])
    assert reindex.returncode == 0, reindex.stderr
    assert 'rewrote killed_0.mcap' in reindex.stdout

    info, channels, messages = read_independently(bag)
    check_metadata_agrees(info, channels, messages)
    joint_states = messages['/joint_states']
    assert len(joint_states) > 1000
    last_ns = max(m[0] for items in messages.values() for m in items)
    assert killed_ns - last_ns < 1.5e9, f'{(killed_ns - last_ns) * 1e-9:.2f} s lost'
    steps = np.diff(stamps_s(joint_states))
    assert (steps > 0).all() and steps.max() <= 0.050
    again = procs.run(tactile_arm_cmd() + ['bag', 'info', str(bag)])
    assert again.returncode == 0 and again.stderr == ''


def test_record_what_appears_later_then_play_it_back(procs, tmp_path):
    bag = tmp_path / 'probe_bag'
    count = 1000
    recorder = start_recorder(procs, bag, '-a', '--exclude', '^/(rosout|parameter_events)$')
    reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    with GraphProbe('bag_test_source') as probe:
        wait_for_log(procs, recorder, ['recording every topic'])   # before the topics exist
        js_pub = probe.node.create_publisher(JointState, '/test/joint_states', reliable)
        clock_pub = probe.node.create_publisher(Clock, '/clock', reliable)
        assert probe.spin_until(lambda: js_pub.get_subscription_count() > 0
                                and clock_pub.get_subscription_count() > 0, UP), \
            procs.log(recorder)
        for i in range(count):
            msg = JointState(name=['a', 'b'], position=[float(i), -float(i)])
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 1_000_000, 10 ** 9)
            js_pub.publish(msg)
            clock_pub.publish(Clock(clock=msg.header.stamp))
            time.sleep(0.001)
        from rclpy.duration import Duration
        assert js_pub.wait_for_all_acked(Duration(seconds=10))
        assert clock_pub.wait_for_all_acked(Duration(seconds=10))
    assert procs.stop(recorder, signal.SIGTERM, timeout=20) == 0, procs.log(recorder)
    assert 'SIGTERM: closing the bag' in procs.log(recorder)
    info, channels, messages = read_independently(bag)
    check_metadata_agrees(info, channels, messages)
    assert set(messages) == {'/test/joint_states', '/clock'}
    recorded = messages['/test/joint_states']
    assert len(recorded) == count and len(messages['/clock']) == count
    assert [d.position[0] for *_, d in recorded] == [float(i) for i in range(count)]
    span_s = (recorded[-1][0] - recorded[0][0]) * 1e-9

    with GraphProbe('bag_test_sink') as probe:
        replayed: List[bytes] = []
        arrivals: List[float] = []

        def on_replayed(data: bytes) -> None:
            replayed.append(data)
            arrivals.append(time.monotonic())

        clocks: List[Clock] = []
        probe.node.create_subscription(JointState, '/replayed/joint_states', on_replayed,
                                       QoSProfile(depth=1000), raw=True)
        probe.node.create_subscription(Clock, '/clock', clocks.append, QoSProfile(depth=1000))
        player = procs.start(tactile_arm_cmd() + [
            'bag', 'play', str(bag), '--rate', '2', '--clock', '50', '--wait-for-subscribers',
            str(UP), '--remap', '/test/joint_states:=/replayed/joint_states'], name='player')
        # every message, or the player failing: its exit follows DDS's acknowledgement,
        # which can come before the probe has taken the last messages
        assert probe.spin_until(lambda: len(replayed) >= count or player.poll() not in (None, 0),
                                UP + 20), (len(replayed), count, procs.log(player)[-2000:])
        probe.spin_until(lambda: player.poll() is not None, 20)
    assert player.returncode == 0, procs.log(player)
    assert 'played 1000 messages on 1 topics' in procs.log(player)
    assert replayed == [m[2] for m in recorded], 'replayed bytes differ from the bag'
    played_s = arrivals[-1] - arrivals[0]
    assert 0.5 * span_s / 2 < played_s < 2.0 * span_s / 2 + 0.5, (played_s, span_s)
    start_ns, end_ns = recorded[0][0], recorded[-1][0]
    clock_ns = [c.clock.sec * 10 ** 9 + c.clock.nanosec for c in clocks]
    assert clock_ns and all(start_ns <= t <= end_ns + 10 ** 9 for t in clock_ns), \
        'the bag\'s own /clock was played, or /clock is not bag time'
    assert clock_ns == sorted(clock_ns)


def test_launch_record_has_every_stream_from_its_first_message(procs, tmp_path):
    """``launch ur5e_taclink teleop:=true --record``: each publisher numbers its messages 1, 2,
    3, ... (the DDS publication sequence number, stored as the MCAP message sequence), and the
    bag holds every one of them from the first, with no gap, on every topic of the graph (issue
    11: the bag started 4 s into the run and missed the contact). /parameter_events is the
    exception: rclpy's own publisher, volatile, whose first messages (the parameters declared
    while a node is built) come before any recorder has matched it."""
    bag = tmp_path / 'run'
    # --duration counts from the launch: on a loaded CI machine the start-up and the driver's
    # hold until the recorder listens took 6.7 of 8 s once (648 joint states)
    out = procs.run(tactile_arm_cmd() + ['launch', 'ur5e_taclink', 'teleop:=true', '--record',
                                         str(bag), '--duration', '12'], timeout=180)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    info, channels, messages = read_independently(bag)
    check_metadata_agrees(info, channels, messages)
    sequences: Dict[str, List[int]] = {}
    for entry in info['relative_file_paths']:
        with open(bag / entry, 'rb') as stream:
            for _, channel, message in make_reader(stream).iter_messages(log_time_order=False):
                sequences.setdefault(channel.topic, []).append(message.sequence)
    for topic in ('/joint_states', '/sim/taclink/nodes', '/taclink/cam0/image_raw',
                  '/taclink/cam1/image_raw', '/contact/wrench', '/contact/point',
                  '/admittance_controller/commanded_velocity', '/admittance_controller/mode',
                  '/joint_velocity_controller/commands', '/teleop/joint_velocity',
                  '/ground_truth/gauge_wrench', '/arm_driver/protective_stop', '/diagnostics',
                  '/rosout'):
        assert sequences.get(topic), f'{topic} is not in the bag: {sorted(sequences)}'
    report = []
    for topic, seq in sorted(sequences.items()):
        if topic == '/parameter_events':
            continue
        per_number = np.bincount(np.asarray(seq))     # messages numbered 0, 1, 2, ...
        writers = int(per_number[1]) if len(per_number) > 1 else 0
        # w writers, each 1..n_i without a gap: n(k) messages numbered k never grows with k,
        # and n(1) = w. One writer: exactly 1..n.
        complete = (per_number[0] == 0 and writers >= 1
                    and bool(np.all(np.diff(per_number[1:]) <= 0)))
        report.append(f'{topic}: {len(seq)} messages, {writers} writer(s), numbers '
                      f'{min(seq)}..{max(seq)}')
        assert complete, '\n'.join(report)
        if writers == 1:
            assert sorted(seq) == list(range(1, len(seq) + 1)), report[-1]
    assert len(sequences['/joint_states']) > 1000, report        # 500 Hz for seconds
    assert len({*sequences['/diagnostics']}) > 1
    forces = [np.linalg.norm([d.wrench.force.x, d.wrench.force.y, d.wrench.force.z])
              for *_, d in messages['/contact/wrench']]
    assert max(forces) > 0.1, 'the press cycle touched the gauge: a contact force in the bag'
    assert 'bag_recorder subscribes to every topic of the graph: starting' in out.stdout
