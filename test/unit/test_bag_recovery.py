"""Bad input: SIGKILLed recordings, truncated or damaged files, missing metadata, foreign files."""

import os
from pathlib import Path
import shutil
import signal
import struct
import subprocess
import sys

from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk, StreamReader
from mcap_ros2.decoder import DecoderFactory
import pytest
import yaml

from tactile_arm.bag import (BagError, BagMetadata, BagReader, BagWriter, CorruptFileError,
                             info, MetadataError, NotABagError, QosProfile, reindex)

T0 = 1_600_000_000_000_000_000
REPO = Path(__file__).resolve().parents[2]


def clock_cdr(i):
    """rosgraph_msgs/Clock, CDR built by hand: encapsulation header, int32 sec, uint32 nsec."""
    return b'\x00\x01\x00\x00' + struct.pack('<iI', i // 1000, (i % 1000) * 1_000_000)


def write_clock_bag(directory, count, **options):
    with BagWriter(directory, **options) as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock',
                         offered_qos_profiles=[QosProfile(depth=1, reliability='best_effort')])
        writer.add_topic('/idle', 'std_msgs/msg/Float64MultiArray')
        for i in range(count):
            writer.write('/clock', clock_cdr(i), T0 + i * 1_000_000)
    return directory


def chunk_layout(path):
    """(start, end offset, message count) of each chunk of a complete file, by mcap's reader."""
    with open(path, 'rb') as stream:
        indexes = make_reader(stream).get_summary().chunk_indexes
    with open(path, 'rb') as stream:
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records
                  if isinstance(r, Chunk)]
    return [(index.chunk_start_offset, index.chunk_start_offset + index.chunk_length,
             sum(isinstance(r, Message) for r in breakup_chunk(chunk)))
            for index, chunk in zip(indexes, chunks)]


def decode_all(path):
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_summary() is not None
        return [(m.log_time, d.clock.sec, d.clock.nanosec)
                for _, _, m, d in reader.iter_decoded_messages(topics=['/clock'])]


CHILD = r"""
import sys, struct, time
from tactile_arm.bag import BagWriter
def cdr(i):
    return b'\x00\x01\x00\x00' + struct.pack('<iI', i // 1000, (i % 1000) * 1_000_000)
writer = BagWriter(sys.argv[1], compression='zstd', chunk_size=2048, flush_interval=None,
                   max_bag_size=30_000)
writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
for i in range(3000):
    writer.write('/clock', cdr(i), 1_600_000_000_000_000_000 + i * 1_000_000)
writer.flush()
for i in range(3000, 3005):   # still in memory when the process is killed
    writer.write('/clock', cdr(i), 1_600_000_000_000_000_000 + i * 1_000_000)
print('ready', flush=True)
time.sleep(60)
"""


@pytest.fixture
def killed_bag(tmp_path):
    """Record in a child process, SIGKILLed after 3000 flushed (and 5 buffered) messages."""
    bag = tmp_path / 'killed'
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    child = subprocess.Popen([sys.executable, '-c', CHILD, str(bag)], stdout=subprocess.PIPE,
                             env=env, text=True)
    try:
        assert child.stdout.readline().strip() == 'ready'
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL
    return bag


def test_sigkilled_recording_is_readable_without_reindex(killed_bag):
    files = sorted(killed_bag.glob('*.mcap'))
    assert len(files) >= 3
    stale = BagMetadata.from_yaml((killed_bag / 'metadata.yaml').read_text())
    assert len(stale.relative_file_paths) == len(files) - 1   # written at each split
    reader = BagReader(killed_bag)
    times = [m.log_time_ns for m in reader]
    assert times == [T0 + i * 1_000_000 for i in range(3000)]
    assert reader.metadata.message_count == 3000
    kinds = {type(p) for p in reader.problems}
    assert kinds == {CorruptFileError, MetadataError}
    last = max(files, key=lambda p: int(p.stem.split('_')[-1]))
    assert any(p.path == last and 'no footer' in p.problem for p in reader.problems)
    strict = BagReader(killed_bag, strict=True)
    read = []
    with pytest.raises(BagError):
        for message in strict:
            read.append(message)
    assert len(read) == 3000


def test_reindex_rebuilds_a_complete_bag_after_sigkill(killed_bag):
    result = reindex(killed_bag)
    last = max(killed_bag.glob('*.mcap'), key=lambda p: int(p.stem.split('_')[-1]))
    assert result.rewritten == [last.name]
    assert result.metadata.message_count == 3000
    decoded = []
    for path in sorted(killed_bag.glob('*.mcap'), key=lambda p: int(p.stem.split('_')[-1])):
        decoded += decode_all(path)
    assert decoded == [(T0 + i * 1_000_000, i // 1000, (i % 1000) * 1_000_000)
                       for i in range(3000)]
    meta = yaml.safe_load((killed_bag / 'metadata.yaml').read_text())
    meta = meta['rosbag2_bagfile_information']
    assert meta['message_count'] == 3000 and meta['version'] == 9
    assert sum(f['message_count'] for f in meta['files']) == 3000
    assert len(meta['relative_file_paths']) == len(list(killed_bag.glob('*.mcap')))
    reader = BagReader(killed_bag)
    assert reader.problems == [] and reader.from_metadata_file
    assert len(list(reader)) == 3000


@pytest.fixture(scope='module')
def complete_bag(tmp_path_factory):
    bag = write_clock_bag(tmp_path_factory.mktemp('bags') / 'whole', 2000,
                          compression='zstd', chunk_size=1500)
    return bag, chunk_layout(bag / 'whole_0.mcap')


@pytest.mark.parametrize('cut', ['header', 'chunk_boundary', 'mid_30', 'mid_70', 'footer'])
def test_truncated_file_yields_every_complete_chunk_and_reindex_recovers_them(
        tmp_path, complete_bag, cut):
    source, layout = complete_bag
    data = (source / 'whole_0.mcap').read_bytes()
    data_end = layout[-1][1]
    offsets = {'header': 40, 'chunk_boundary': layout[5][1], 'mid_30': int(0.3 * data_end),
               'mid_70': int(0.7 * data_end), 'footer': len(data) - 10}
    length = offsets[cut]
    expected = sum(count for _, end, count in layout if end <= length)
    assert expected == {'header': 0, 'chunk_boundary': sum(c for _, _, c in layout[:6]),
                        'footer': 2000}.get(cut, expected)
    bag = tmp_path / 'whole'
    bag.mkdir()
    (bag / 'whole_0.mcap').write_bytes(data[:length])
    reader = BagReader(bag)
    times = [m.log_time_ns for m in reader]
    assert times == [T0 + i * 1_000_000 for i in range(expected)]
    assert any(isinstance(p, CorruptFileError) and p.path.name == 'whole_0.mcap'
               for p in reader.problems)
    assert any(isinstance(p, MetadataError) and 'missing' in str(p) for p in reader.problems)
    assert info(bag).message_count == expected
    result = reindex(bag)
    assert result.recovered_messages == {'whole_0.mcap': expected}
    assert [t for t, _, _ in decode_all(bag / 'whole_0.mcap')] == times
    assert BagReader(bag).problems == []
    counts = info(bag).topic_counts()
    if expected:   # channels live in the chunks: with no complete chunk, no topic is known
        assert counts['/clock'] == ('rosgraph_msgs/msg/Clock', expected)
    else:
        assert counts == {}


def test_damaged_chunk_costs_only_its_messages(tmp_path, complete_bag):
    source, layout = complete_bag
    bag = tmp_path / 'whole'
    shutil.copytree(source, bag)
    path = bag / 'whole_0.mcap'
    data = bytearray(path.read_bytes())
    start, end, count = layout[4]
    for offset in range(start + 80, start + 120):  # inside the chunk's compressed data
        data[offset] ^= 0xFF
    path.write_bytes(bytes(data))
    reader = BagReader(bag)
    read = list(reader)
    assert len(read) == 2000 - count
    assert count > 10
    damaged = [p for p in reader.problems if isinstance(p, CorruptFileError)]
    assert len(damaged) == 1 and f'offset {start}' in str(damaged[0])
    assert 'whole_0.mcap' in str(damaged[0])
    with pytest.raises(CorruptFileError, match='damaged chunk'):
        list(BagReader(bag, strict=True))


def test_missing_metadata_is_reconstructed_exactly(tmp_path):
    bag = tmp_path / 'split'
    with BagWriter(bag, max_bag_size=8_000, chunk_size=1000,
                   custom_data={'scenario': 'soft_link_0.2'}) as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock',
                         offered_qos_profiles=[QosProfile(durability='transient_local')])
        writer.add_topic('/unused', 'sensor_msgs/msg/JointState')
        for i in range(600):
            writer.write('/clock', clock_cdr(i), T0 + i * 1000)
    original = BagMetadata.from_yaml((bag / 'metadata.yaml').read_text())
    assert len(original.files) > 2
    (bag / 'metadata.yaml').unlink()
    bag_info = info(bag)
    assert not bag_info.from_metadata_file
    assert bag_info.metadata.to_dict() == original.to_dict()
    assert any('metadata.yaml is missing' in p for p in bag_info.problems)
    assert len(list(BagReader(bag))) == 600


def test_metadata_that_disagrees_with_the_channels_is_reported(tmp_path):
    bag = write_clock_bag(tmp_path / 'edit', 10)
    path = bag / 'metadata.yaml'
    path.write_text(path.read_text().replace('RIHS01_', 'RIHS01_0'))
    reader = BagReader(bag)
    assert len(list(reader)) == 10
    problems = [str(p) for p in reader.problems]
    assert any('topic /clock' in p and 'disagree' in p for p in problems)


def test_foreign_files_are_clear_errors(tmp_path):
    text = tmp_path / 'notes.txt'
    text.write_text('hello, not a bag\n')
    with pytest.raises(NotABagError, match='notes.txt: not an MCAP file'):
        BagReader(text)
    with pytest.raises(NotABagError, match='no such file'):
        BagReader(tmp_path / 'absent')
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(NotABagError, match='no metadata.yaml and no .mcap'):
        info(empty)
    fake = tmp_path / 'fake'
    fake.mkdir()
    (fake / 'fake_0.mcap').write_bytes(b'\x89PNG\r\n\x1a\n' + bytes(100))
    with pytest.raises(NotABagError, match='none of the bag files'):
        BagReader(fake)
    garbage = tmp_path / 'garbage'
    garbage.mkdir()
    (garbage / 'metadata.yaml').write_text('just: [a, list\n')
    with pytest.raises(MetadataError, match='metadata.yaml: not valid YAML'):
        BagReader(garbage)
    write_clock_bag(garbage / 'inner', 4)
    for path in (garbage / 'inner').glob('*.mcap'):
        path.rename(garbage / path.name)
    reader = BagReader(garbage)   # with .mcap files present, the bag is still read
    assert len(list(reader)) == 4
    assert any('not valid YAML' in str(p) for p in reader.problems)
    sqlite = tmp_path / 'sqlite'
    shutil.copytree(write_clock_bag(tmp_path / 'src', 3), sqlite)
    meta = sqlite / 'metadata.yaml'
    meta.write_text(meta.read_text().replace('storage_identifier: mcap',
                                             'storage_identifier: sqlite3'))
    with pytest.raises(BagError, match="storage 'sqlite3' is not supported"):
        BagReader(sqlite)


def test_foreign_file_inside_a_bag_is_reported_and_skipped(tmp_path):
    bag = write_clock_bag(tmp_path / 'mixed', 20, max_bag_size=3000, chunk_size=500)
    (bag / 'metadata.yaml').unlink()
    (bag / 'mixed_99.mcap').write_text('not mcap')
    reader = BagReader(bag)
    assert len(list(reader)) == 20
    assert any(isinstance(p, NotABagError) and p.path.name == 'mixed_99.mcap'
               for p in reader.problems)


def write_unchunked_mcap(path, count):
    """Write an MCAP without chunks (like rosbag2's 'fastwrite' preset) with mcap's writer."""
    from mcap.writer import Writer
    from tactile_arm.bag import message_definition
    definition = message_definition('rosgraph_msgs/msg/Clock')
    with open(path, 'wb') as stream:
        writer = Writer(stream, use_chunking=False)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema('rosgraph_msgs/msg/Clock', 'ros2msg',
                                        definition.text.encode())
        channel = writer.register_channel('/clock', 'cdr', schema,
                                          {'offered_qos_profiles': '[]',
                                           'topic_type_hash': definition.type_hash})
        for i in range(count):
            writer.add_message(channel, T0 + i, clock_cdr(i), T0 + i)
        writer.finish()


def test_single_unchunked_mcap_file_whole_and_truncated(tmp_path):
    path = tmp_path / 'fast.mcap'
    write_unchunked_mcap(path, 50)
    reader = BagReader(path)
    assert [m.data for m in reader] == [clock_cdr(i) for i in range(50)]
    assert reader.problems == [] and reader.metadata.message_count == 50
    assert reader.topics()['/clock'].type_name == 'rosgraph_msgs/msg/Clock'
    data = path.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    reader = BagReader(cut)
    count = len(list(reader))
    assert 10 < count < 50
    assert reader.metadata.message_count == count
    assert any(isinstance(p, CorruptFileError) for p in reader.problems)
