"""The recorder node in this process: topic selection, late publishers that do not match."""

import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32

from ros_probe import GraphProbe
from tactile_arm.bag import BagReader, BagWriter
from tactile_arm.ros.bag_recorder import BagRecorder, is_hidden, RecorderOptions

pytestmark = pytest.mark.process
UP = 30.0


def test_hidden_topics():
    assert is_hidden('/_private/x') and is_hidden('/a/_b')
    assert not is_hidden('/joint_states')


def counts(writer: BagWriter):
    return {t.topic_metadata.name: t.message_count
            for t in writer.metadata.topics_with_message_count}


@pytest.fixture
def recorder(ros_env, tmp_path):
    """(probe, recorder node, writer) with -a, excluding /rosout and /parameter_events."""
    with GraphProbe('recorder_test') as probe:
        writer = BagWriter(tmp_path / 'bag')
        options = RecorderOptions(directory=str(tmp_path / 'bag'), all_topics=True,
                                  exclude='^/(rosout|parameter_events)$', discovery_period=0.1)
        node = BagRecorder(options, writer, context=probe.context)
        probe.executor.add_node(node)
        try:
            yield probe, node, writer
        finally:
            probe.executor.remove_node(node)
            node.destroy_node()
            writer.close()


def test_late_publishers_that_do_not_match_are_subscribed_again(recorder):
    probe, node, writer = recorder
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    numbers = probe.node.create_publisher(Int32, '/numbers', reliable)
    state = probe.node.create_publisher(Int32, '/state', latched)
    hidden = probe.node.create_publisher(Int32, '/_hidden', reliable)
    state.publish(Int32(data=-1))   # latched: the recorder gets it when it joins
    assert probe.spin_until(lambda: {'/numbers', '/state'} <= set(node.subscriptions_by_topic)
                            and numbers.get_subscription_count() > 0, UP)
    assert node.subscriptions_by_topic['/state'].qos_profile.durability == \
        DurabilityPolicy.TRANSIENT_LOCAL
    assert '/_hidden' not in node.subscriptions_by_topic and hidden.topic_name == '/_hidden'

    numbers.publish(Int32(data=1))
    assert probe.spin_until(lambda: counts(writer).get('/numbers', 0) == 1, UP)
    weak = probe.node.create_publisher(
        Int32, '/numbers', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    volatile = probe.node.create_publisher(Int32, '/state', reliable)
    assert probe.spin_until(
        lambda: node.subscriptions_by_topic['/numbers'].qos_profile.reliability
        == ReliabilityPolicy.BEST_EFFORT
        and node.subscriptions_by_topic['/state'].qos_profile.durability
        == DurabilityPolicy.VOLATILE, UP)
    assert probe.spin_until(lambda: weak.get_subscription_count() > 0
                            and volatile.get_subscription_count() > 0, UP)
    end = time.monotonic() + UP
    while min(counts(writer).values()) < 3 and time.monotonic() < end:
        weak.publish(Int32(data=2))
        volatile.publish(Int32(data=3))
        probe.spin_for(0.05)
    node.writer_thread.close()   # what was queued is written
    writer.close()
    values = {}
    for message in BagReader(writer.directory).messages():
        values.setdefault(message.topic, set()).add(int.from_bytes(message.data[4:8], 'little',
                                                                   signed=True))
    assert values['/state'] >= {-1, 3}
    assert values['/numbers'] >= {1, 2}
    topics = BagReader(writer.directory).topics()
    assert set(topics) == {'/numbers', '/state'}
    assert topics['/state'].offered_qos_profiles[0].durability == 'transient_local'
