"""One MCAP file, read with tolerance for truncation and damage.

A complete file is read through its summary (mcap's SeekingReader). A file without a valid
summary (as a SIGKILL leaves it) is scanned record by record from the start: every complete
record before the first truncated or invalid one is used. Each chunk is decoded on its own, so
a damaged chunk costs only its own messages. Problems are collected as CorruptFileError in
``problems``; nothing here raises for damage, only for a file that is not MCAP at all.

Record parsing, chunk decompression and CRC checks are mcap's; this module only locates the
records and orders the messages by log time across chunks.
"""

from dataclasses import dataclass
import heapq
import io
import itertools
from pathlib import Path
import struct
from typing import BinaryIO, Dict, Iterator, List, Optional, Set, Tuple, Union

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema, Statistics
from mcap.stream_reader import breakup_chunk
from mcap.writer import MCAP0_MAGIC

from .errors import CorruptFileError, NotABagError

_RECORD_HEADER = struct.Struct('<BQ')
_MESSAGE_TIMES = struct.Struct('<HIQQ')   # channel id, sequence, log time, publish time
_CHUNK_TIMES = struct.Struct('<QQ')       # message start time, message end time
_VALID_OPCODES = frozenset(int(op) for op in Opcode)


@dataclass(frozen=True)
class DataRef:
    """Where messages are: a Chunk record, or a single top-level Message record."""

    offset: int          # offset of the record's opcode byte
    length: int          # whole record length, opcode and length field included
    start_ns: int
    end_ns: int
    is_chunk: bool = True
    channel_ids: Optional[frozenset] = None   # from the chunk index, if known


@dataclass(frozen=True)
class FileMessage:
    """A message with its channel and schema (schema None for schemaless channels)."""

    channel: Channel
    schema: Optional[Schema]
    message: Message


def is_mcap_file(path: Union[str, Path]) -> bool:
    try:
        with open(path, 'rb') as stream:
            return stream.read(len(MCAP0_MAGIC)) == MCAP0_MAGIC
    except OSError:
        return False


class McapFile:
    """An MCAP file's schemas, channels, metadata records and messages, read tolerantly."""

    def __init__(self, path: Union[str, Path]) -> None:
        self.path = Path(path)
        self.problems: List[CorruptFileError] = []
        self.header: Optional[Header] = None
        self.schemas: Dict[int, Schema] = {}
        self.channels: Dict[int, Channel] = {}
        self.metadata_records: List[Metadata] = []
        self.statistics: Optional[Statistics] = None
        self.complete = False
        self._refs: List[DataRef] = []
        self._size = self._check_magic()
        with open(self.path, 'rb') as stream:
            self.header = self._read_header(stream)
            if not self._read_summary(stream):
                self._scan(stream)

    # -- opening ----------------------------------------------------------------------------

    def _check_magic(self) -> int:
        try:
            with open(self.path, 'rb') as stream:
                magic = stream.read(len(MCAP0_MAGIC))
                size = stream.seek(0, io.SEEK_END)
        except IsADirectoryError:
            raise NotABagError(self.path, 'is a directory, not an MCAP file') from None
        except OSError as error:
            raise NotABagError(self.path, f'cannot open: {error.strerror}') from None
        if magic != MCAP0_MAGIC:
            raise NotABagError(self.path, 'not an MCAP file (no MCAP magic at the start)')
        return size

    def add_problem(self, text: str) -> None:
        """Record a problem once (a file read twice reports it once)."""
        if all(problem.problem != text for problem in self.problems):
            self.problems.append(CorruptFileError(self.path, text))

    def _read_header(self, stream: BinaryIO) -> Optional[Header]:
        record = self._read_record_at(stream, len(MCAP0_MAGIC))
        if record is None or record[0] != Opcode.HEADER:
            self.add_problem('no Header record after the magic')
            return None
        return Header.read(_data_stream(record[1]))

    def _read_summary(self, stream: BinaryIO) -> bool:
        """Use a valid footer and summary: True when they locate all chunks (no scan needed).

        ``complete`` tells whether the file was closed cleanly (valid footer and summary).
        """
        stream.seek(self._size - len(MCAP0_MAGIC))
        if self._size < 2 * len(MCAP0_MAGIC) or stream.read(8) != MCAP0_MAGIC:
            self.add_problem('truncated: no footer and closing magic (not closed cleanly); '
                             'messages recovered by scanning')
            return False
        try:
            stream.seek(0)
            summary = SeekingReader(stream).get_summary()
        except Exception as error:  # any damage in the summary section
            self.add_problem(f'unreadable summary ({error}); messages recovered by scanning')
            return False
        self.complete = True
        if summary is None:
            return False  # closed cleanly without a summary: scan
        self.schemas = dict(summary.schemas)
        self.channels = dict(summary.channels)
        self.statistics = summary.statistics
        if not summary.chunk_indexes:
            return False  # an unchunked file: its messages are found by scanning
        self._refs = [DataRef(index.chunk_start_offset, index.chunk_length,
                              index.message_start_time, index.message_end_time, True,
                              frozenset(index.message_index_offsets) or None)
                      for index in summary.chunk_indexes]
        self._read_indexed_metadata(stream, summary)
        return True

    def _read_indexed_metadata(self, stream: BinaryIO, summary) -> None:
        for index in summary.metadata_indexes:
            record = self._read_record_at(stream, index.offset)
            if record is not None and record[0] == Opcode.METADATA:
                self.metadata_records.append(Metadata.read(_data_stream(record[1])))

    def _read_record_at(self, stream: BinaryIO,
                        offset: int) -> Optional[Tuple[int, bytes]]:
        stream.seek(offset)
        head = stream.read(_RECORD_HEADER.size)
        if len(head) < _RECORD_HEADER.size:
            return None
        opcode, length = _RECORD_HEADER.unpack(head)
        if offset + _RECORD_HEADER.size + length > self._size:
            return None
        return opcode, stream.read(length)

    # -- scanning ---------------------------------------------------------------------------

    def _scan(self, stream: BinaryIO) -> None:
        """Walk the records from the start; stop at the end of the data or at damage."""
        offset = len(MCAP0_MAGIC)
        while True:
            stream.seek(offset)
            head = stream.read(_RECORD_HEADER.size)
            if len(head) < _RECORD_HEADER.size:
                if head or offset < self._size:
                    self.add_problem(f'truncated record header at offset {offset}')
                return
            opcode, length = _RECORD_HEADER.unpack(head)
            end = offset + _RECORD_HEADER.size + length
            if opcode not in _VALID_OPCODES:
                self.add_problem(f'invalid record opcode 0x{opcode:02x} at offset {offset}; '
                                 'the rest of the file is ignored')
                return
            if end > self._size:
                lost = ('its messages are lost' if opcode in (Opcode.CHUNK, Opcode.MESSAGE)
                        else 'it holds no messages')
                self.add_problem(f'truncated {Opcode(opcode).name} record at offset {offset} '
                                 f'({end - self._size} bytes missing; {lost})')
                return
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                return
            self._scan_record(stream, opcode, offset, length)
            offset = end

    def _scan_record(self, stream: BinaryIO, opcode: int, offset: int, length: int) -> None:
        if opcode == Opcode.CHUNK:
            start_ns, end_ns = _CHUNK_TIMES.unpack(stream.read(_CHUNK_TIMES.size))
            self._refs.append(DataRef(offset, _RECORD_HEADER.size + length, start_ns, end_ns))
        elif opcode == Opcode.MESSAGE:
            _, _, log_time, _ = _MESSAGE_TIMES.unpack(stream.read(_MESSAGE_TIMES.size))
            self._refs.append(DataRef(offset, _RECORD_HEADER.size + length, log_time,
                                      log_time, is_chunk=False))
        elif opcode == Opcode.SCHEMA:
            self._add_schema(Schema.read(_data_stream(stream.read(length))))
        elif opcode == Opcode.CHANNEL:
            self._add_channel(Channel.read(_data_stream(stream.read(length))))
        elif opcode == Opcode.METADATA:
            self.metadata_records.append(Metadata.read(_data_stream(stream.read(length))))

    def _add_schema(self, schema: Schema) -> None:
        self.schemas.setdefault(schema.id, schema)

    def _add_channel(self, channel: Channel) -> None:
        self.channels.setdefault(channel.id, channel)

    # -- messages ---------------------------------------------------------------------------

    @property
    def data_refs(self) -> List[DataRef]:
        return list(self._refs)

    def load(self, ref: DataRef, stream: BinaryIO) -> List[Message]:
        """Return the messages of one chunk (registering its schemas, channels) or record."""
        record = self._read_record_at(stream, ref.offset)
        if record is None:
            self.add_problem(f'record at offset {ref.offset} is cut off')
            return []
        opcode, body = record
        try:
            if not ref.is_chunk:
                return [Message.read(_data_stream(body), len(body))]
            chunk = Chunk.read(_data_stream(body))
            records = breakup_chunk(chunk, validate_crc=True)
        except Exception as error:  # decompression, CRC or record damage inside the chunk
            self.add_problem(f'damaged chunk at offset {ref.offset} ({type(error).__name__}: '
                             f'{error}); its messages are lost')
            return []
        messages = []
        for item in records:
            if isinstance(item, Schema):
                self._add_schema(item)
            elif isinstance(item, Channel):
                self._add_channel(item)
            elif isinstance(item, Message):
                messages.append(item)
        return messages

    def iter_messages(self, topics: Optional[Set[str]] = None) -> Iterator[FileMessage]:
        """Messages in log time order (file order for equal times), optionally filtered."""
        with open(self.path, 'rb') as stream:
            yield from _OrderedMessages(self, stream, topics)

    def message_counts(self) -> Tuple[Dict[int, int], Optional[int], Optional[int]]:
        """Per-channel counts and first/last log time; from statistics when complete."""
        if self.complete and self.statistics is not None:
            stats = self.statistics
            if stats.message_count == 0:
                return dict(stats.channel_message_counts), None, None
            return (dict(stats.channel_message_counts), stats.message_start_time,
                    stats.message_end_time)
        counts: Dict[int, int] = {}
        first = last = None
        for item in self.iter_messages():
            counts[item.channel.id] = counts.get(item.channel.id, 0) + 1
            time = item.message.log_time
            first = time if first is None else min(first, time)
            last = time if last is None else max(last, time)
        return counts, first, last


class _OrderedMessages:
    """Merge the messages of all chunks by log time, decoding a chunk only when needed."""

    def __init__(self, file: McapFile, stream: BinaryIO, topics: Optional[Set[str]]) -> None:
        self.file = file
        self.stream = stream
        self.topics = topics
        self.pending = sorted(self._wanted_refs(), key=lambda ref: (ref.start_ns, ref.offset))
        self.loaded: Set[int] = set()
        self.unknown_channels: Set[int] = set()
        self.heap: List[Tuple[int, int, int, Message]] = []
        self.counter = itertools.count()

    def _wanted_refs(self) -> List[DataRef]:
        if self.topics is None:
            return self.file.data_refs
        wanted = {cid for cid, ch in self.file.channels.items() if ch.topic in self.topics}
        return [ref for ref in self.file.data_refs
                if ref.channel_ids is None or ref.channel_ids & wanted]

    def _load(self, ref: DataRef) -> None:
        if ref.offset in self.loaded:
            return
        self.loaded.add(ref.offset)
        for message in self.file.load(ref, self.stream):
            heapq.heappush(self.heap, (message.log_time, next(self.counter), ref.offset,
                                       message))

    def _load_earlier_in_file(self, offset: int) -> None:
        """Load the earlier chunks not loaded yet: one of them defines a needed channel."""
        for ref in self.pending:
            if ref.offset < offset:
                self._load(ref)

    def __iter__(self) -> Iterator[FileMessage]:
        position = 0
        while position < len(self.pending) or self.heap:
            while position < len(self.pending) and (
                    not self.heap or self.pending[position].start_ns <= self.heap[0][0]):
                self._load(self.pending[position])
                position += 1
            if not self.heap:
                continue
            _, _, offset, message = heapq.heappop(self.heap)
            item = self._resolve(message, offset)
            if item is not None and (self.topics is None or item.channel.topic in self.topics):
                yield item

    def _resolve(self, message: Message, offset: int) -> Optional[FileMessage]:
        channel = self.file.channels.get(message.channel_id)
        if channel is None:
            self._load_earlier_in_file(offset)
            channel = self.file.channels.get(message.channel_id)
        if channel is None:
            if message.channel_id not in self.unknown_channels:
                self.unknown_channels.add(message.channel_id)
                self.file.add_problem(f'messages of unknown channel {message.channel_id} '
                                      f'(first in record at offset {offset}) are skipped')
            return None
        schema = self.file.schemas.get(channel.schema_id) if channel.schema_id else None
        return FileMessage(channel, schema, message)


def _data_stream(body: bytes) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))
