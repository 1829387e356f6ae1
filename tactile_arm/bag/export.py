"""Export one topic's numeric fields to CSV.

Messages are decoded with mcap_ros2's decoder from the schema stored in the bag. Every numeric
or boolean field becomes a column named by its path (``wrench.force.x``); arrays are flattened
(``position[0]``, ``status[1].level``); a ``builtin_interfaces`` Time or Duration becomes one
column in seconds (``header.stamp``), written exactly as ``sec.nanosec``. Strings and byte
arrays (``uint8[]`` such as image data) are left out. The first column, ``log_time``, is the
recording time in seconds. The columns are those of all messages, in the order first seen; a
message without a column (a shorter array) leaves its cell empty.
"""

import csv
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Tuple, Union

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from .errors import BagError
from .reader import BagReader

_TIME_TYPES = frozenset({'builtin_interfaces/Time', 'builtin_interfaces/Duration',
                         'builtin_interfaces/msg/Time', 'builtin_interfaces/msg/Duration'})


def seconds_text(sec: int, nanosec: int) -> str:
    """Exact decimal seconds of a (sec, nanosec) pair, e.g. (1, 5) -> '1.000000005'."""
    total = int(sec) * 10 ** 9 + int(nanosec)
    sign = '-' if total < 0 else ''
    whole, fraction = divmod(abs(total), 10 ** 9)
    return f'{sign}{whole}.{fraction:09d}'


def flatten_message(message: Any, prefix: str = '') -> List[Tuple[str, Any]]:
    """(column, value) pairs of a decoded message's numeric fields, in field order."""
    if getattr(message, '_type', None) in _TIME_TYPES:
        return [(prefix, seconds_text(message.sec, message.nanosec))]
    columns: List[Tuple[str, Any]] = []
    for name in getattr(message, '__slots__', ()):
        path = f'{prefix}.{name}' if prefix else name
        columns.extend(_flatten_value(getattr(message, name), path))
    return columns


def _flatten_value(value: Any, path: str) -> List[Tuple[str, Any]]:
    if isinstance(value, bool):
        return [(path, int(value))]
    if isinstance(value, (int, float)):
        return [(path, value)]
    if isinstance(value, (str, bytes, bytearray)) or value is None:
        return []
    if isinstance(value, (list, tuple)):
        columns: List[Tuple[str, Any]] = []
        for index, item in enumerate(value):
            columns.extend(_flatten_value(item, f'{path}[{index}]'))
        return columns
    if hasattr(value, '__slots__'):
        return flatten_message(value, path)
    return []


class _TopicDecoder:
    """Decode one topic's messages with mcap_ros2 from the schema stored in the bag."""

    def __init__(self, reader: BagReader, topic: str) -> None:
        self.reader = reader
        self.topic = topic
        self.schema = self._schema()
        decoder = DecoderFactory().decoder_for('cdr', self.schema)
        if decoder is None:
            raise BagError(reader.path, f'topic {topic}: cannot decode its messages '
                                        f'(schema encoding {self.schema.encoding!r})')
        self.decode = decoder

    def _schema(self) -> Schema:
        for file in self.reader.files:
            for channel in file.channels.values():
                if channel.topic == self.topic and channel.schema_id in file.schemas:
                    return file.schemas[channel.schema_id]
        if self.topic not in self.reader.topics():
            raise BagError(self.reader.path, f'no topic {self.topic} in the bag (topics: '
                                             f'{", ".join(sorted(self.reader.topics()))})')
        raise BagError(self.reader.path, f'topic {self.topic}: no schema in the bag files')

    def rows(self) -> Iterator[Dict[str, Any]]:
        for message in self.reader.messages([self.topic]):
            row: Dict[str, Any] = {'log_time': seconds_text(0, message.log_time_ns)}
            row.update(flatten_message(self.decode(message.data)))
            yield row


def export_csv(bag_path: Union[str, Path], topic: str, csv_path: Union[str, Path],
               reader: Optional[BagReader] = None) -> int:
    """Write ``topic``'s numeric fields to ``csv_path``; returns the number of rows."""
    reader = reader or BagReader(bag_path)
    decoder = _TopicDecoder(reader, topic)
    columns: Dict[str, None] = {'log_time': None}
    for row in decoder.rows():          # first pass: the columns of all messages
        columns.update(dict.fromkeys(row))
    count = 0
    with open(csv_path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.DictWriter(stream, fieldnames=list(columns), restval='')
        writer.writeheader()
        for row in decoder.rows():      # second pass: the values
            writer.writerow(row)
            count += 1
    return count
