"""rosbag2-compatible bags with MCAP storage, in plain Python (no rclpy).

A bag is what ``ros2 bag record -s mcap`` writes on Jazzy: a directory with ``metadata.yaml``
(version 9) and ``<name>_<i>.mcap`` files (profile ros2, schemas ros2msg, messages cdr).

- :class:`BagWriter`: add_topic / write(CDR bytes) / close, with splitting and zstd chunks.
- :class:`BagReader`, :func:`read_messages`, :func:`info`: read in time order, tolerant of
  truncated or damaged files, with or without metadata.yaml.
- :func:`reindex`: rebuild a complete bag after a crash.
- :func:`export_csv`: one topic's numeric fields as CSV.
- :func:`convert`: a subset of topics / a time window into a new bag (bytes and QoS kept).
"""

from .convert import convert, ConvertResult
from .errors import (BagError, CorruptFileError, MetadataError, NotABagError,
                     UnknownMessageTypeError)
from .export import export_csv, flatten_message
from .metadata import (BagMetadata, FileInformation, read_metadata, TopicInformation,
                       TopicMetadata, write_metadata)
from .msgdefs import message_definition, MessageDefinition
from .qos import INFINITE, qos_from_profile, QosDuration, QosProfile
from .reader import BagInfo, BagMessage, BagReader, format_info, info, read_messages
from .reindex import reindex, ReindexResult
from .writer import BagWriter

__all__ = [
    'BagError', 'BagInfo', 'ConvertResult', 'convert', 'BagMessage', 'BagMetadata', 'BagReader', 'BagWriter',
    'CorruptFileError', 'FileInformation', 'INFINITE', 'MessageDefinition', 'MetadataError',
    'NotABagError', 'QosDuration', 'QosProfile', 'ReindexResult', 'TopicInformation',
    'TopicMetadata', 'UnknownMessageTypeError', 'export_csv', 'flatten_message', 'format_info',
    'info', 'message_definition', 'qos_from_profile', 'read_messages', 'read_metadata',
    'reindex', 'write_metadata',
]
