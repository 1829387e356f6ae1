"""`tactile-arm bag` without a graph: info, export, reindex and every error path of the CLI."""

import argparse
import csv
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from tactile_arm.bag import BagReader, BagWriter, QosProfile
from tactile_arm.cli import main as cli_main
from tactile_arm.cli.bag import _parse_remaps

T0 = 1_700_000_000_000_000_000
JOINTS = ['j1', 'j2', 'j3']


def joint_state_cdr(i: int) -> bytes:
    msg = JointState(name=JOINTS, position=[0.001 * i, 0.0, -0.001 * i],
                     velocity=[1.0, 2.0, 3.0], effort=[])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 1_000_000, 10 ** 9)
    return serialize_message(msg)


def clock_cdr(i: int) -> bytes:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(i * 1_000_000, 10 ** 9)
    return serialize_message(msg)


def write_bag(directory: Path, count: int = 3000, **options) -> Path:
    """A 3 s bag: /joint_states at 1 kHz, /clock at 1 kHz, small chunks (many of them)."""
    with BagWriter(directory, chunk_size=16 * 1024, flush_interval=None, **options) as writer:
        writer.add_topic('/joint_states', 'sensor_msgs/msg/JointState',
                         offered_qos_profiles=[QosProfile(depth=100)])
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock',
                         offered_qos_profiles=[QosProfile(depth=1, reliability='best_effort')])
        for i in range(count):
            writer.write('/joint_states', joint_state_cdr(i), T0 + i * 1_000_000)
            writer.write('/clock', clock_cdr(i), T0 + i * 1_000_000 + 1)
    return directory


def run(capsys, *argv):
    """Run the CLI in this process; (exit code, stdout, stderr)."""
    code = cli_main.main(['bag', *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def good_bag(tmp_path) -> Path:
    return write_bag(tmp_path / 'good')


@pytest.fixture
def truncated_bag(tmp_path) -> Path:
    bag = write_bag(tmp_path / 'cut')
    mcap = bag / 'cut_0.mcap'
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    return bag


def _subparsers(parser, path=()):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _subparsers(sub, path + (name,))


def test_help_on_every_level_of_bag_and_bench_bag():
    parsers = dict(_subparsers(cli_main.build_parser()))
    for path in [('bag',), ('bag', 'record'), ('bag', 'play'), ('bag', 'info'),
                 ('bag', 'export'), ('bag', 'reindex'), ('bench', 'bag')]:
        assert path in parsers, path
        assert parsers[path].description, path
        for action in parsers[path]._actions:
            if action.option_strings and action.dest != 'help':
                assert action.help, f'{" ".join(path)} {action.option_strings} has no help'


def test_info_of_a_good_bag(capsys, good_bag):
    code, out, err = run(capsys, 'info', good_bag)
    assert code == 0, err
    assert err == ''
    assert 'Messages:          6000' in out
    assert 'Topic: /joint_states | Type: sensor_msgs/msg/JointState | Count: 3000' in out
    assert 'Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 3000' in out
    assert 'Duration:          2.999000001s' in out


def test_info_of_a_truncated_bag_reads_what_can_be_read(capsys, truncated_bag):
    code, out, err = run(capsys, 'info', truncated_bag)
    assert code == 1
    assert 'cut_0.mcap: truncated' in err
    recovered = BagReader(truncated_bag).info().topic_counts()['/joint_states'][1]
    assert 0 < recovered < 3000
    assert f'Topic: /joint_states | Type: sensor_msgs/msg/JointState | Count: {recovered}' in out
    assert '(metadata reconstructed from the .mcap files)' in out


def test_info_without_metadata_yaml(capsys, good_bag):
    (good_bag / 'metadata.yaml').unlink()
    code, out, err = run(capsys, 'info', good_bag)
    assert code == 1
    assert 'metadata.yaml is missing' in err
    assert 'Count: 3000' in out


def test_info_errors_name_the_problem(capsys, tmp_path):
    code, _, err = run(capsys, 'info', tmp_path / 'nowhere')
    assert code == 1 and 'nowhere: no such file or directory' in err
    empty = tmp_path / 'empty'
    empty.mkdir()
    code, _, err = run(capsys, 'info', empty)
    assert code == 1 and 'no metadata.yaml and no .mcap files' in err
    foreign = tmp_path / 'notes.txt'
    foreign.write_text('not a bag\n')
    code, _, err = run(capsys, 'info', foreign)
    assert code == 1 and 'notes.txt: not an MCAP file' in err
    fake = tmp_path / 'fake'
    fake.mkdir()
    (fake / 'fake_0.mcap').write_bytes(b'PK\x03\x04 a zip file')
    code, _, err = run(capsys, 'info', fake)
    assert code == 1 and 'not an MCAP file' in err
    bad_yaml = write_bag(tmp_path / 'badyaml', count=10)
    (bad_yaml / 'metadata.yaml').write_text('just: [a, list\n')
    code, out, err = run(capsys, 'info', bad_yaml)
    assert code == 1 and 'metadata.yaml: not valid YAML' in err and 'Count: 10' in out


def test_export_csv(capsys, good_bag, tmp_path):
    target = tmp_path / 'js.csv'
    code, out, err = run(capsys, 'export', good_bag, '--topic', '/joint_states', '--csv', target)
    assert code == 0, err
    assert 'wrote 3000 rows' in out
    with open(target, newline='') as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 3000
    assert rows[1]['header.stamp'] == '0.001000000'
    assert float(rows[10]['position[0]']) == pytest.approx(0.01)
    assert rows[0]['log_time'] == '1700000000.000000000'


def test_export_errors_and_damaged_bag(capsys, good_bag, truncated_bag, tmp_path):
    code, _, err = run(capsys, 'export', good_bag, '--topic', '/nope', '--csv', tmp_path / 'x')
    assert code == 1 and 'no topic /nope in the bag' in err and '/joint_states' in err
    target = tmp_path / 'cut.csv'
    code, out, err = run(capsys, 'export', truncated_bag, '--topic', '/joint_states', '--csv',
                         target)
    assert code == 1 and 'truncated' in err
    rows = int(out.split()[1])
    assert 0 < rows < 3000
    assert len(target.read_text().splitlines()) == rows + 1


def test_reindex_repairs_a_truncated_bag(capsys, truncated_bag):
    readable = BagReader(truncated_bag).info().message_count
    code, out, err = run(capsys, 'reindex', truncated_bag)
    assert code == 0, err
    assert f'{readable} messages recovered' in out
    code, out, err = run(capsys, 'info', truncated_bag)
    assert code == 0 and err == ''
    assert f'Messages:          {readable}' in out


def test_reindex_errors(capsys, tmp_path, good_bag):
    code, _, err = run(capsys, 'reindex', tmp_path / 'nowhere')
    assert code == 1 and 'reindex needs a bag directory' in err
    code, out, err = run(capsys, 'reindex', good_bag)
    assert code == 0 and 'every .mcap file was complete' in out


def test_record_argument_errors_before_joining_the_graph(capsys, tmp_path, good_bag):
    code, _, err = run(capsys, 'record', '-o', tmp_path / 'new')
    assert code == 1 and 'name the topics to record, or give -a' in err
    code, _, err = run(capsys, 'record', '-a', '/x', '-o', tmp_path / 'new')
    assert code == 1 and 'either -a or topics' in err
    code, _, err = run(capsys, 'record', 'relative', '-o', tmp_path / 'new')
    assert code == 1 and 'absolute names: relative' in err
    code, _, err = run(capsys, 'record', '/a//b', '-o', tmp_path / 'new')
    assert code == 1 and 'Invalid topic name' in err and '/a//b' in err
    code, _, err = run(capsys, 'record', '-a', '--exclude', '(', '-o', tmp_path / 'new')
    assert code == 1 and 'not a regular expression' in err
    code, _, err = run(capsys, 'record', '/x', '-o', good_bag)
    assert code == 1 and 'output exists and is not an empty directory' in err
    with pytest.raises(SystemExit) as exit_info:
        run(capsys, 'record', '/x', '--compression', 'gzip')
    assert exit_info.value.code == 2


def test_play_argument_errors_before_joining_the_graph(capsys, tmp_path, good_bag):
    code, _, err = run(capsys, 'play', tmp_path / 'nowhere')
    assert code == 1 and 'no such file or directory' in err
    code, _, err = run(capsys, 'play', good_bag, '--topics', '/nope')
    assert code == 1 and 'no topic /nope in the bag' in err
    code, _, err = run(capsys, 'play', good_bag, '--remap', 'joint_states')
    assert code == 1 and "expected /from:=/to" in err
    code, _, err = run(capsys, 'play', good_bag, '--remap', '/clock:=/a b')
    assert code == 1 and "'/a b'" in err
    code, _, err = run(capsys, 'play', good_bag, '--rate', '0')
    assert code == 1 and '--rate must be > 0' in err


def test_parse_remaps():
    assert _parse_remaps(['/a:=/b', '/c:=/d/e']) == {'/a': '/b', '/c': '/d/e'}
    with pytest.raises(ValueError, match='/from:=/to'):
        _parse_remaps(['/a=/b'])
