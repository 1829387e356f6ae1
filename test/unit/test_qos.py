"""Publisher QoS: one second of history at the stream's rate, never less than the profile's."""

from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from tactile_arm.ros.qos import COMMAND, for_rate, LATCHED, PUBLISHER_HISTORY_S, STREAM


def test_for_rate_keeps_a_second_of_the_stream_and_the_policies():
    assert PUBLISHER_HISTORY_S == 1.0
    assert for_rate(STREAM, 1000.0).depth == 1000
    assert for_rate(STREAM, 10.0).depth == STREAM.depth          # never lowered
    assert for_rate(COMMAND, 500.0).depth == 500
    assert for_rate(STREAM, 333.3).depth == 334
    q = for_rate(LATCHED, 50.0)
    assert q.reliability == ReliabilityPolicy.RELIABLE
    assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL and q.history == LATCHED.history
    assert for_rate(STREAM, 1000.0).reliability == STREAM.reliability


def test_the_recorder_default_depth_is_one_constant():
    from tactile_arm.cli import bag as bag_cli
    from tactile_arm.ros import bag_recorder
    assert bag_cli.SUBSCRIPTION_DEPTH == bag_recorder.SUBSCRIPTION_DEPTH == 10000
    assert bag_recorder.RecorderOptions(directory='x').depth == 10000
