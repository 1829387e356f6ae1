"""rosbag2 bag metadata: the ``metadata.yaml`` of a bag directory (rosbag2 Jazzy, version 9).

Layout written (rosbag2_storage ``yaml.hpp``, key order kept)::

    rosbag2_bagfile_information:
      version: 9
      storage_identifier: mcap
      duration: {nanoseconds: N}
      starting_time: {nanoseconds_since_epoch: N}
      message_count: N
      topics_with_message_count:
        - topic_metadata: {name, type, serialization_format, offered_qos_profiles: [...],
                           type_description_hash}
          message_count: N
      compression_format: ''
      compression_mode: ''
      relative_file_paths: [<bag>_0.mcap, ...]
      files:
        - {path, starting_time: {nanoseconds_since_epoch}, duration: {nanoseconds},
           message_count}
      custom_data: ~            # or a map of strings
      ros_distro: jazzy

The same mapping (without the ``rosbag2_bagfile_information`` key) is what the rosbag2 MCAP
plugin stores in each file's ``rosbag2`` metadata record under ``serialized_metadata``. An empty
bag has ``starting_time`` INT64_MAX (std::chrono::time_point::max) and duration 0.
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple

import yaml

from .errors import MetadataError
from .qos import qos_profiles_from_yaml, qos_profiles_to_list, qos_profiles_to_yaml, QosProfile

METADATA_FILENAME = 'metadata.yaml'
METADATA_VERSION = 9
STORAGE_IDENTIFIER = 'mcap'
ROS_DISTRO = 'jazzy'
TIME_POINT_MAX = 2 ** 63 - 1
ROOT_KEY = 'rosbag2_bagfile_information'

# MCAP channel metadata keys of the rosbag2 MCAP storage plugin.
CHANNEL_QOS_KEY = 'offered_qos_profiles'
CHANNEL_HASH_KEY = 'topic_type_hash'
# MCAP metadata record of the rosbag2 MCAP storage plugin.
MCAP_METADATA_NAME = 'rosbag2'
MCAP_METADATA_KEY = 'serialized_metadata'


@dataclass(frozen=True)
class TopicMetadata:
    """One topic: what both metadata.yaml and the MCAP channel say about it."""

    name: str
    type_name: str
    serialization_format: str = 'cdr'
    offered_qos_profiles: Tuple[QosProfile, ...] = ()
    type_description_hash: str = ''

    def to_yaml_dict(self) -> Dict[str, Any]:
        return {
            'name': self.name,
            'type': self.type_name,
            'serialization_format': self.serialization_format,
            'offered_qos_profiles': qos_profiles_to_list(self.offered_qos_profiles),
            'type_description_hash': self.type_description_hash,
        }

    def channel_metadata(self) -> Dict[str, str]:
        """Return the MCAP channel metadata rosbag2's MCAP plugin writes for this topic."""
        return {
            CHANNEL_QOS_KEY: qos_profiles_to_yaml(self.offered_qos_profiles),
            CHANNEL_HASH_KEY: self.type_description_hash,
        }

    @classmethod
    def from_yaml_dict(cls, data: Mapping[str, Any]) -> 'TopicMetadata':
        return cls(
            name=str(data['name']),
            type_name=str(data['type']),
            serialization_format=str(data.get('serialization_format', 'cdr')),
            offered_qos_profiles=qos_profiles_from_yaml(data.get('offered_qos_profiles')),
            type_description_hash=str(data.get('type_description_hash') or ''),
        )

    @classmethod
    def from_channel(cls, topic: str, type_name: str, message_encoding: str,
                     metadata: Mapping[str, str]) -> 'TopicMetadata':
        return cls(
            name=topic,
            type_name=type_name,
            serialization_format=message_encoding,
            offered_qos_profiles=qos_profiles_from_yaml(metadata.get(CHANNEL_QOS_KEY)),
            type_description_hash=metadata.get(CHANNEL_HASH_KEY, ''),
        )


@dataclass(frozen=True)
class TopicInformation:
    """A topic and how many messages the bag holds on it."""

    topic_metadata: TopicMetadata
    message_count: int = 0

    def to_yaml_dict(self) -> Dict[str, Any]:
        return {'topic_metadata': self.topic_metadata.to_yaml_dict(),
                'message_count': self.message_count}


@dataclass(frozen=True)
class FileInformation:
    """One storage file of the bag, its path relative to the bag directory."""

    path: str
    starting_time_ns: int = TIME_POINT_MAX
    duration_ns: int = 0
    message_count: int = 0

    def to_yaml_dict(self) -> Dict[str, Any]:
        return {'path': self.path,
                'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
                'duration': {'nanoseconds': self.duration_ns},
                'message_count': self.message_count}


@dataclass
class BagMetadata:
    """The content of metadata.yaml."""

    version: int = METADATA_VERSION
    storage_identifier: str = STORAGE_IDENTIFIER
    duration_ns: int = 0
    starting_time_ns: int = TIME_POINT_MAX
    message_count: int = 0
    topics_with_message_count: List[TopicInformation] = field(default_factory=list)
    compression_format: str = ''
    compression_mode: str = ''
    relative_file_paths: List[str] = field(default_factory=list)
    files: List[FileInformation] = field(default_factory=list)
    custom_data: Dict[str, str] = field(default_factory=dict)
    ros_distro: str = ROS_DISTRO

    @property
    def end_time_ns(self) -> int:
        return self.starting_time_ns + self.duration_ns if self.message_count else 0

    def topics(self) -> Dict[str, TopicMetadata]:
        return {info.topic_metadata.name: info.topic_metadata
                for info in self.topics_with_message_count}

    def to_dict(self) -> Dict[str, Any]:
        """Return the mapping under ``rosbag2_bagfile_information`` in rosbag2's key order."""
        return {
            'version': self.version,
            'storage_identifier': self.storage_identifier,
            'duration': {'nanoseconds': self.duration_ns},
            'starting_time': {'nanoseconds_since_epoch': self.starting_time_ns},
            'message_count': self.message_count,
            'topics_with_message_count': [
                topic.to_yaml_dict() for topic in self.topics_with_message_count],
            'compression_format': self.compression_format,
            'compression_mode': self.compression_mode,
            'relative_file_paths': list(self.relative_file_paths),
            'files': [f.to_yaml_dict() for f in self.files],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': self.ros_distro,
        }

    def to_yaml(self) -> str:
        """Return the text of metadata.yaml."""
        return _dump({ROOT_KEY: self.to_dict()})

    def to_serialized_metadata(self) -> str:
        """Return the text of the MCAP ``rosbag2`` record's ``serialized_metadata``."""
        return _dump(self.to_dict()).rstrip('\n')

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> 'BagMetadata':
        """Build from the mapping under ``rosbag2_bagfile_information`` (any version >= 3)."""
        files = [_file_from_dict(entry) for entry in data.get('files') or []]
        return cls(
            version=int(data['version']),
            storage_identifier=str(data['storage_identifier']),
            duration_ns=int(data['duration']['nanoseconds']),
            starting_time_ns=int(data['starting_time']['nanoseconds_since_epoch']),
            message_count=int(data['message_count']),
            topics_with_message_count=[
                TopicInformation(TopicMetadata.from_yaml_dict(entry['topic_metadata']),
                                 int(entry.get('message_count', 0)))
                for entry in data.get('topics_with_message_count') or []],
            compression_format=str(data.get('compression_format') or ''),
            compression_mode=str(data.get('compression_mode') or ''),
            relative_file_paths=[str(p) for p in data.get('relative_file_paths') or []],
            files=files,
            custom_data={str(k): str(v) for k, v in (data.get('custom_data') or {}).items()},
            ros_distro=str(data.get('ros_distro') or ''),
        )

    @classmethod
    def from_yaml(cls, text: str, source: Optional[Path] = None) -> 'BagMetadata':
        """Parse metadata.yaml text; MetadataError naming ``source`` if it is not one."""
        try:
            document = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise MetadataError(source, f'not valid YAML: {error}') from None
        if not isinstance(document, dict) or ROOT_KEY not in document:
            raise MetadataError(source, f'not a rosbag2 metadata file (no {ROOT_KEY} key)')
        try:
            return cls.from_dict(document[ROOT_KEY])
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise MetadataError(source, f'malformed rosbag2 metadata: {error!r}') from None


def _file_from_dict(entry: Mapping[str, Any]) -> FileInformation:
    return FileInformation(
        path=str(entry['path']),
        starting_time_ns=int(entry['starting_time']['nanoseconds_since_epoch']),
        duration_ns=int(entry['duration']['nanoseconds']),
        message_count=int(entry['message_count']))


class _MetadataDumper(yaml.SafeDumper):
    """yaml-cpp's block style: sequences indented under their key, '' as "", null as ~."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.Node:
    style = '"' if value == '' else None
    return dumper.represent_scalar('tag:yaml.org,2002:str', value, style=style)


def _represent_none(dumper: yaml.SafeDumper, _: None) -> yaml.Node:
    return dumper.represent_scalar('tag:yaml.org,2002:null', '~')


_MetadataDumper.add_representer(str, _represent_str)
_MetadataDumper.add_representer(type(None), _represent_none)


def _dump(document: Mapping[str, Any]) -> str:
    return yaml.dump(document, Dumper=_MetadataDumper, sort_keys=False,
                     default_flow_style=False, width=1 << 16, allow_unicode=True)


def metadata_path(directory: Path) -> Path:
    return Path(directory) / METADATA_FILENAME


def read_metadata(directory: Path) -> BagMetadata:
    """Read ``<directory>/metadata.yaml``; MetadataError when missing or malformed."""
    path = metadata_path(directory)
    try:
        text = path.read_text(encoding='utf-8')
    except FileNotFoundError:
        raise MetadataError(path, 'metadata.yaml is missing') from None
    except (OSError, UnicodeDecodeError) as error:
        raise MetadataError(path, f'cannot read: {error}') from None
    return BagMetadata.from_yaml(text, path)


def write_metadata(directory: Path, metadata: BagMetadata, fsync: bool = True) -> Path:
    """Write metadata.yaml atomically (temporary file, fsync, rename)."""
    path = metadata_path(directory)
    temporary = path.with_name(f'.{METADATA_FILENAME}.tmp')
    with open(temporary, 'w', encoding='utf-8') as stream:
        stream.write(metadata.to_yaml())
        stream.flush()
        if fsync:
            os.fsync(stream.fileno())
    os.replace(temporary, path)
    return path
