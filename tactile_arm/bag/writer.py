"""Write rosbag2 bags with MCAP storage, as ``ros2 bag record -s mcap`` on Jazzy does.

A bag is a directory ``<dir>/`` holding ``<name>_0.mcap``, ``<name>_1.mcap``... (``<name>`` is
the directory's name) and ``metadata.yaml``. Each MCAP file: profile ``ros2``; per message type
a schema with encoding ``ros2msg`` and the full definition (see msgdefs); per topic a channel
with message encoding ``cdr`` and the metadata ``offered_qos_profiles`` (YAML text) and
``topic_type_hash`` (RIHS01), both generated from the same TopicMetadata as the topic's entry in
metadata.yaml, so the two always agree; and, written when the file is closed, a ``rosbag2``
metadata record holding the bag's metadata as ``serialized_metadata`` (rosbag2 reads its
``version`` to parse the channels' QoS). Unlike rosbag2 (``noChunkCRC``), chunks carry a CRC, so
damage is detected. MCAP chunk compression (zstd, lz4) is internal to the
storage: ``compression_format``/``compression_mode`` in metadata.yaml stay '' as with rosbag2's
MCAP storage options.

Crash safety (SIGKILL, power loss): messages are grouped in chunks that are closed and handed to
the OS when they reach ``chunk_size`` bytes or when the oldest buffered message has waited
``flush_interval`` seconds (checked on each write; call :meth:`BagWriter.flush` from a timer when
messages may stop). Each closed chunk is a self-contained, CRC-checked record, so after a SIGKILL
every chunk already written is readable by BagReader (which scans a file without summary) and
:func:`tactile_arm.bag.reindex` rewrites the files with summary and metadata.yaml. With
``fsync=True`` each chunk is also fsynced (power loss). metadata.yaml is written atomically at
every split and at close; after a crash it may be missing or list fewer files: BagReader then
reads the .mcap files themselves, and reindex rebuilds it. Messages still buffered in the open
chunk (at most one chunk, or ``flush_interval`` seconds) are lost on SIGKILL, and so are topics
added but without any message in a written chunk (schemas and channels live in the chunks).
"""

from dataclasses import dataclass, field, replace
import os
from pathlib import Path
import threading
import time
from typing import BinaryIO, Dict, Iterable, List, Optional, Union

from mcap.well_known import MessageEncoding, Profile
from mcap.writer import CompressionType, LIBRARY_IDENTIFIER, Writer as McapWriter

from .errors import BagError
from .metadata import (BagMetadata, FileInformation, MCAP_METADATA_KEY, MCAP_METADATA_NAME,
                       ROS_DISTRO, TIME_POINT_MAX, TopicInformation, TopicMetadata,
                       write_metadata)
from .msgdefs import message_definition, MessageDefinition, normalize_type_name
from .qos import as_qos_profiles

DEFAULT_CHUNK_SIZE = 768 * 1024      # the MCAP C++ writer's default, which rosbag2 uses
DEFAULT_FLUSH_INTERVAL = 1.0         # s: at most this much data waits in memory
COMPRESSIONS = {'none': CompressionType.NONE, 'zstd': CompressionType.ZSTD,
                'lz4': CompressionType.LZ4}
# Bytes a message adds to a file besides its data: Message record (9 + 22) and its entry in
# the chunk's MessageIndex (16); a chunk adds its record header and fields, about 64 bytes.
_MESSAGE_OVERHEAD = 9 + 22 + 16
_INDEX_OVERHEAD = 9 + 6
_CHUNK_OVERHEAD = 64
LIBRARY = f'tactile_arm.bag; {LIBRARY_IDENTIFIER}'


@dataclass
class _OpenFile:
    """The MCAP file being written."""

    relative_path: str
    stream: BinaryIO
    writer: McapWriter
    schema_ids: Dict[str, int] = field(default_factory=dict)
    channel_ids: Dict[str, int] = field(default_factory=dict)
    flushed_bytes: int = 0               # file size after the last chunk was handed over
    pending_bytes: int = 0               # estimated size of the chunk being built
    pending_messages: int = 0
    pending_channels: set = field(default_factory=set)
    pending_since: Optional[float] = None
    first_ns: Optional[int] = None
    last_ns: Optional[int] = None
    message_count: int = 0


class BagWriter:
    """Write a rosbag2 bag directory with MCAP storage; see the module docstring.

    ``max_bag_size`` (bytes) and ``max_bag_duration`` (s) split the bag into files as rosbag2's
    options of the same names do; 0 means no limit.
    """

    def __init__(self, directory: Union[str, Path], *, compression: str = 'none',
                 max_bag_size: int = 0, max_bag_duration: float = 0.0,
                 chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval: Optional[float] = DEFAULT_FLUSH_INTERVAL,
                 fsync: bool = False, custom_data: Optional[Dict[str, str]] = None,
                 ros_distro: str = ROS_DISTRO) -> None:
        if compression not in COMPRESSIONS:
            raise BagError(directory, f'compression {compression!r} is not one of '
                                      f'{sorted(COMPRESSIONS)}')
        if max_bag_size < 0 or max_bag_duration < 0 or chunk_size <= 0:
            raise BagError(directory, 'max_bag_size and max_bag_duration must be >= 0 and '
                                      'chunk_size > 0')
        self.directory = Path(directory)
        self._make_directory()
        self.compression = compression
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(round(max_bag_duration * 1e9))
        self.chunk_size = int(chunk_size)
        self.flush_interval = flush_interval
        self.fsync = fsync
        self._lock = threading.RLock()
        self._topics: Dict[str, TopicMetadata] = {}
        self._definitions: Dict[str, MessageDefinition] = {}
        self._counts: Dict[str, int] = {}
        self._files: List[FileInformation] = []
        self._metadata = BagMetadata(custom_data=dict(custom_data or {}), ros_distro=ros_distro)
        self._file: Optional[_OpenFile] = None
        self._closed = False
        self._open_file()

    # -- public API -------------------------------------------------------------------------

    def add_topic(self, name: str, type_name: str, serialization_format: str = 'cdr',
                  offered_qos_profiles: Iterable = (),
                  type_description_hash: Optional[str] = None) -> TopicMetadata:
        """Declare a topic before writing to it; the type's definition must be installed.

        ``offered_qos_profiles``: QosProfile objects or mappings as in metadata.yaml.
        ``type_description_hash``: RIHS01 hash as the publisher reports it; defaults to the
        installed type description's. Declaring the same topic again with the same type is a
        no-op; with another type it is an error.
        """
        with self._lock:
            self._check_open()
            if serialization_format != MessageEncoding.CDR:
                raise BagError(self.directory, f'topic {name}: serialization format '
                                               f'{serialization_format!r} is not cdr')
            definition = message_definition(type_name)
            topic = TopicMetadata(
                name=name, type_name=normalize_type_name(type_name),
                serialization_format=serialization_format,
                offered_qos_profiles=as_qos_profiles(offered_qos_profiles),
                type_description_hash=(definition.type_hash if type_description_hash is None
                                       else type_description_hash))
            known = self._topics.get(name)
            if known is not None:
                if known.type_name != topic.type_name:
                    raise BagError(self.directory, f'topic {name} already has type '
                                                   f'{known.type_name}, not {topic.type_name}')
                return known
            self._topics[name] = topic
            self._definitions[topic.type_name] = definition
            self._counts[name] = 0
            self._register(self._file, topic)
            return topic

    def write(self, topic: str, data: Union[bytes, bytearray, memoryview], log_time_ns: int,
              publish_time_ns: Optional[int] = None, sequence: int = 0) -> None:
        """Store one serialised (CDR) message as received; times in ns since the epoch."""
        with self._lock:
            self._check_open()
            if topic not in self._topics:
                raise BagError(self.directory, f'topic {topic} was not added (add_topic)')
            if log_time_ns < 0:
                raise BagError(self.directory, f'negative log time {log_time_ns} on {topic}')
            size = len(data) + _MESSAGE_OVERHEAD
            if self._should_split(log_time_ns, size):
                self._split()
            self._add_message(topic, data, int(log_time_ns),
                              int(log_time_ns if publish_time_ns is None else publish_time_ns),
                              sequence, size)

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS (and fsync if asked)."""
        with self._lock:
            if self._file is not None:
                self._flush_chunk(self._file)

    def close(self) -> BagMetadata:
        """Finish the last file (summary, footer) and write metadata.yaml; idempotent."""
        with self._lock:
            if not self._closed:
                self._close_file()
                self._closed = True
                write_metadata(self.directory, self.metadata, fsync=self.fsync)
            return self.metadata

    @property
    def metadata(self) -> BagMetadata:
        """The bag's metadata as of now (files closed so far plus the open one)."""
        with self._lock:
            files = list(self._files)
            if self._file is not None:
                files.append(_file_information(self._file))
            return _bag_metadata(self._metadata, self._topics, self._counts, files)

    @property
    def topics(self) -> Dict[str, TopicMetadata]:
        return dict(self._topics)

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    # -- files ------------------------------------------------------------------------------

    def _make_directory(self) -> None:
        if self.directory.exists() and (not self.directory.is_dir()
                                        or any(self.directory.iterdir())):
            raise BagError(self.directory, 'output exists and is not an empty directory')
        self.directory.mkdir(parents=True, exist_ok=True)

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(self.directory, 'the bag writer is closed')

    def _open_file(self) -> None:
        relative_path = f'{self.directory.name}_{len(self._files)}.mcap'
        stream = open(self.directory / relative_path, 'wb')
        writer = McapWriter(stream, chunk_size=1 << 62,  # chunks are closed here, see flush
                            compression=COMPRESSIONS[self.compression])
        writer.start(profile=Profile.ROS2, library=LIBRARY)
        self._file = _OpenFile(relative_path, stream, writer, flushed_bytes=stream.tell())
        for topic in self._topics.values():
            self._register(self._file, topic)

    def _register(self, file: _OpenFile, topic: TopicMetadata) -> None:
        schema_id = file.schema_ids.get(topic.type_name)
        if schema_id is None:
            definition = self._definitions[topic.type_name]
            schema_id = file.writer.register_schema(
                name=topic.type_name, encoding=definition.encoding,
                data=definition.text.encode('utf-8'))
            file.schema_ids[topic.type_name] = schema_id
            file.pending_bytes += _record_size(topic.type_name, definition.encoding,
                                               definition.text)
        metadata = topic.channel_metadata()
        file.channel_ids[topic.name] = file.writer.register_channel(
            topic=topic.name, message_encoding=topic.serialization_format,
            schema_id=schema_id, metadata=metadata)
        file.pending_bytes += _record_size(topic.name, topic.serialization_format,
                                           *metadata.keys(), *metadata.values())

    def _write_bag_metadata_record(self) -> None:
        self._file.writer.add_metadata(
            MCAP_METADATA_NAME, {MCAP_METADATA_KEY: self.metadata.to_serialized_metadata()})

    def _should_split(self, log_time_ns: int, size: int) -> bool:
        file = self._file
        if file.message_count == 0:
            return False
        if self.max_bag_size and file.flushed_bytes + file.pending_bytes + size \
                + _CHUNK_OVERHEAD + _INDEX_OVERHEAD > self.max_bag_size:
            return True
        return bool(self.max_bag_duration_ns
                    and log_time_ns - file.first_ns >= self.max_bag_duration_ns)

    def _split(self) -> None:
        self._close_file()
        write_metadata(self.directory, self.metadata, fsync=self.fsync)
        self._open_file()

    def _close_file(self) -> None:
        file = self._file
        self._flush_chunk(file)           # the last chunk first, then the metadata record
        self._write_bag_metadata_record()
        file.writer.finish()
        file.stream.flush()
        if self.fsync:
            os.fsync(file.stream.fileno())
        file.stream.close()
        self._files.append(_file_information(file))
        self._file = None

    # -- messages ---------------------------------------------------------------------------

    def _add_message(self, topic: str, data, log_time_ns: int, publish_time_ns: int,
                     sequence: int, size: int) -> None:
        file = self._file
        file.writer.add_message(channel_id=file.channel_ids[topic], log_time=log_time_ns,
                                data=data, publish_time=publish_time_ns, sequence=sequence)
        self._counts[topic] += 1
        file.message_count += 1
        file.first_ns = log_time_ns if file.first_ns is None else min(file.first_ns, log_time_ns)
        file.last_ns = log_time_ns if file.last_ns is None else max(file.last_ns, log_time_ns)
        now = time.monotonic()
        if file.pending_since is None:
            file.pending_since = now
        file.pending_bytes += size
        file.pending_messages += 1
        if topic not in file.pending_channels:
            file.pending_channels.add(topic)
            file.pending_bytes += _INDEX_OVERHEAD
        if file.pending_bytes >= self.chunk_size or (
                self.flush_interval is not None
                and now - file.pending_since >= self.flush_interval):
            self._flush_chunk(file)

    def _flush_chunk(self, file: _OpenFile) -> None:
        if not file.pending_messages:
            return  # mcap writes no chunk without messages; its records stay pending
        file.writer.flush()
        if self.fsync:
            os.fsync(file.stream.fileno())
        file.flushed_bytes = file.stream.tell()
        file.pending_bytes = 0
        file.pending_messages = 0
        file.pending_channels.clear()
        file.pending_since = None


def _record_size(*strings: str) -> int:
    """Upper bound of a Schema or Channel record's size: header, ids, prefixed strings."""
    return 9 + 8 + sum(4 + len(text.encode('utf-8')) for text in strings)


def _file_information(file: _OpenFile) -> FileInformation:
    if file.first_ns is None:
        return FileInformation(file.relative_path)
    return FileInformation(file.relative_path, file.first_ns, file.last_ns - file.first_ns,
                           file.message_count)


def _bag_metadata(base: BagMetadata, topics: Dict[str, TopicMetadata],
                  counts: Dict[str, int], files: List[FileInformation]) -> BagMetadata:
    """Aggregate per-file information into the bag's metadata, as rosbag2 does."""
    with_messages = [f for f in files if f.message_count]
    start = min((f.starting_time_ns for f in with_messages), default=TIME_POINT_MAX)
    end = max((f.starting_time_ns + f.duration_ns for f in with_messages), default=start)
    return replace(
        base,
        duration_ns=end - start,
        starting_time_ns=start,
        message_count=sum(counts.values()),
        topics_with_message_count=[TopicInformation(topic, counts[name])
                                   for name, topic in topics.items()],
        relative_file_paths=[f.path for f in files],
        files=files,
        custom_data=dict(base.custom_data))
