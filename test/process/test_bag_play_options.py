"""`tactile-arm bag play`: bad input (unknown types, damaged files), --loop, SIGINT, pausing."""

import signal
import time
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.bag import BagWriter

pytestmark = pytest.mark.process
T0 = 1_700_000_000_000_000_000


@pytest.fixture
def foreign_prefix(tmp_path, monkeypatch) -> Path:
    """An install prefix with the .msg of a type that has no Python package (foo_msgs/Bar)."""
    prefix = tmp_path / 'foreign_prefix'
    (prefix / 'share' / 'foo_msgs' / 'msg').mkdir(parents=True)
    (prefix / 'share' / 'foo_msgs' / 'msg' / 'Bar.msg').write_text('float64 x\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{prefix}:{__import__("sys").prefix}')
    return prefix


def write_bag(directory: Path, known: int, unknown: int) -> Path:
    with BagWriter(directory, chunk_size=4096, flush_interval=None) as writer:
        if known:
            writer.add_topic('/numbers', 'std_msgs/msg/Float64MultiArray')
        if unknown:
            writer.add_topic('/foo', 'foo_msgs/msg/Bar')
        for i in range(max(known, unknown)):
            if i < known:
                writer.write('/numbers', serialize_message(Float64MultiArray(data=[float(i)])),
                             T0 + i * 1_000_000)
            if i < unknown:
                writer.write('/foo', b'\x00\x01\x00\x00' + bytes(8), T0 + i * 1_000_000 + 1)
    return directory


def test_play_plays_what_can_be_read_and_names_the_rest(procs, tmp_path, foreign_prefix):
    bag = write_bag(tmp_path / 'mixed', known=500, unknown=500)
    mcap = bag / 'mixed_0.mcap'
    mcap.write_bytes(mcap.read_bytes()[:mcap.stat().st_size * 2 // 3])
    out = procs.run(tactile_arm_cmd() + ['bag', 'play', str(bag), '--rate', '10'])
    assert out.returncode == 1, out.stdout + out.stderr
    assert "/foo: not played: unknown type 'foo_msgs/msg/Bar'" in out.stderr
    assert 'mixed_0.mcap: truncated' in out.stderr
    played = int(out.stdout.split()[1])
    assert 0 < played < 500


def test_play_with_nothing_playable_fails(procs, tmp_path, foreign_prefix):
    bag = write_bag(tmp_path / 'foreign', known=0, unknown=10)
    out = procs.run(tactile_arm_cmd() + ['bag', 'play', str(bag)])
    assert out.returncode == 1
    assert 'foo_msgs/msg/Bar' in out.stderr and 'nothing to play' in out.stderr


def test_play_loops_until_sigint(procs, tmp_path):
    bag = write_bag(tmp_path / 'short', known=100, unknown=0)   # 0.1 s
    player = procs.start(tactile_arm_cmd() + ['bag', 'play', str(bag), '--loop'], name='loop')
    end = time.monotonic() + 40.0
    while 'playing 1 topics' not in procs.log(player):
        assert player.poll() is None and time.monotonic() < end, procs.log(player)
        time.sleep(0.1)
    time.sleep(1.5)   # several passes at 0.1 s each (not an assertion)
    assert procs.stop(player, signal.SIGINT, timeout=20) == 0, procs.log(player)
    log = procs.log(player)
    assert '(interrupted)' in log
    played = int(log.split('played ')[1].split()[0])
    assert played > 100, log


def test_start_paused_until_the_resume_service(procs, tmp_path):
    bag = write_bag(tmp_path / 'paused', known=200, unknown=0)   # 0.2 s
    with GraphProbe('bag_pause_test') as probe:
        received = probe.collect(Float64MultiArray, '/numbers')
        player = procs.start(tactile_arm_cmd() + ['bag', 'play', str(bag), '--start-paused',
                                                  '--wait-for-subscribers', '40'], name='paused')
        assert probe.spin_until(
            lambda: probe.node.count_publishers('/numbers') > 0
            and 'playing 1 topics' in procs.log(player), 40.0), procs.log(player)
        probe.spin_for(1.0)
        assert received == [], 'played while paused'
        already = probe.call(Trigger, '/bag_player/pause', Trigger.Request())
        assert already is not None and not already.success and already.message == \
            'already paused', procs.log(player)
        response = probe.call(Trigger, '/bag_player/resume', Trigger.Request())
        assert response is not None and response.success, procs.log(player)
        assert probe.spin_until(lambda: len(received) == 200, 20.0), len(received)
        assert [m.data[0] for m in received] == [float(i) for i in range(200)]
    assert player.wait(20) == 0, procs.log(player)
