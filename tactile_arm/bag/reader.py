"""Read rosbag2 bags with MCAP storage: a bag directory, or a single .mcap file.

The reader reads what can be read and says what cannot: problems (missing or stale
metadata.yaml, truncated or damaged files, disagreement between metadata.yaml and the MCAP
channels) are collected in ``BagReader.problems`` as BagError instances naming the file; with
``strict=True`` the first one is raised once every readable message has been yielded. A path
that is no bag at all (a foreign file, an empty directory) raises NotABagError at once.

metadata.yaml is used when it lists exactly the .mcap files present; otherwise (missing,
stale after a crash) the metadata is reconstructed from the MCAP files: topics from their
channels, counts and times from their statistics or, for files without summary, by reading
them.
"""

from dataclasses import dataclass, field
import heapq
from pathlib import Path
import re
from typing import Dict, Iterable, Iterator, List, NamedTuple, Optional, Set, Tuple, Union

import yaml

from .errors import BagError, MetadataError, NotABagError
from .mcapfile import FileMessage, McapFile
from .metadata import (BagMetadata, FileInformation, MCAP_METADATA_KEY, MCAP_METADATA_NAME,
                       METADATA_FILENAME, metadata_path, read_metadata, STORAGE_IDENTIFIER,
                       TIME_POINT_MAX, TopicInformation, TopicMetadata)

_SPLIT_INDEX = re.compile(r'_(\d+)\.mcap$')


class BagMessage(NamedTuple):
    """One recorded message: the CDR bytes as received, and its two timestamps (ns)."""

    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


@dataclass
class BagInfo:
    """What ``bag info`` shows: the metadata, whether it came from metadata.yaml, problems."""

    path: Path
    metadata: BagMetadata
    from_metadata_file: bool
    problems: List[str] = field(default_factory=list)

    @property
    def start_ns(self) -> Optional[int]:
        return self.metadata.starting_time_ns if self.metadata.message_count else None

    @property
    def end_ns(self) -> Optional[int]:
        return self.metadata.end_time_ns if self.metadata.message_count else None

    @property
    def duration_ns(self) -> int:
        return self.metadata.duration_ns

    @property
    def message_count(self) -> int:
        return self.metadata.message_count

    def topic_counts(self) -> Dict[str, Tuple[str, int]]:
        """Topic name -> (type, message count)."""
        return {t.topic_metadata.name: (t.topic_metadata.type_name, t.message_count)
                for t in self.metadata.topics_with_message_count}


def mcap_files_in(directory: Path) -> List[Path]:
    """List the .mcap files of a directory in split order (<name>_0, _1, ..., then by name)."""
    def key(path: Path) -> Tuple[int, int, str]:
        match = _SPLIT_INDEX.search(path.name)
        return (0, int(match.group(1)), path.name) if match else (1, 0, path.name)
    return sorted((p for p in Path(directory).glob('*.mcap') if p.is_file()), key=key)


class BagReader:
    """Open a bag (directory, its metadata.yaml, or one .mcap file) for reading."""

    def __init__(self, path: Union[str, Path], strict: bool = False) -> None:
        self.path = Path(path)
        self.strict = strict
        self._problems: List[BagError] = []
        self._fallback: Optional[BagMetadata] = None
        self.directory, files, yaml_metadata = self._locate()
        self.files: List[McapFile] = self._open_files(files)
        if yaml_metadata is not None:
            yaml_metadata = self._unless_damaged(yaml_metadata)
        self.from_metadata_file = yaml_metadata is not None
        self.metadata: BagMetadata = (yaml_metadata if yaml_metadata is not None
                                      else reconstruct_metadata(self.files, self.directory,
                                                                self._fallback))
        if yaml_metadata is not None:
            self._check_agreement()

    # -- opening ----------------------------------------------------------------------------

    def _locate(self) -> Tuple[Path, List[Path], Optional[BagMetadata]]:
        path = self.path
        if path.is_file() and path.name == METADATA_FILENAME:
            path = path.parent
        if path.is_file():
            return path.parent, [path], None
        if not path.is_dir():
            raise NotABagError(path, 'no such file or directory')
        present = mcap_files_in(path)
        if not metadata_path(path).exists():
            if not present:
                raise NotABagError(path, 'not a rosbag2 bag: no metadata.yaml and no .mcap '
                                         'files')
            self._add_problem(MetadataError(metadata_path(path), 'metadata.yaml is missing; '
                                            'metadata reconstructed from the .mcap files'))
            return path, present, None
        try:
            metadata = read_metadata(path)
        except MetadataError as error:
            if not present:
                raise
            self._add_problem(MetadataError(error.path, f'{error.problem}; metadata '
                                            'reconstructed from the .mcap files'))
            return path, present, None
        _check_storage(path, metadata)
        listed = [_resolve_listed(path, name) for name in metadata.relative_file_paths]
        return path, *self._choose_files(path, metadata, listed, present)

    def _choose_files(self, directory: Path, metadata: BagMetadata, listed: List[Path],
                      present: List[Path]) -> Tuple[List[Path], Optional[BagMetadata]]:
        missing = [p for p in listed if not p.is_file()]
        unlisted = [p for p in present if p not in listed]
        if not missing and not unlisted:
            return listed, metadata
        where = metadata_path(directory)
        self._fallback = metadata
        if missing:
            self._add_problem(MetadataError(where, 'lists missing files: '
                                            + ', '.join(p.name for p in missing)))
        if unlisted:
            self._add_problem(MetadataError(where, 'does not list ' + ', '.join(
                p.name for p in unlisted) + ' (stale after a crash? run reindex); metadata '
                'reconstructed from the .mcap files'))
        return [p for p in listed if p.is_file()] + unlisted, None

    def _open_files(self, paths: List[Path]) -> List[McapFile]:
        files = []
        for path in paths:
            try:
                files.append(McapFile(path))
            except NotABagError as error:
                if len(paths) == 1 and paths[0] == self.path:
                    raise
                self._add_problem(error)
        if not files and paths:
            raise NotABagError(self.path, 'none of the bag files is an MCAP file: ' + '; '.join(
                f'{problem.path.name}: {problem.problem}' for problem in self._problems
                if isinstance(problem, NotABagError)))
        return files

    def _unless_damaged(self, metadata: BagMetadata) -> Optional[BagMetadata]:
        """metadata.yaml cannot describe a damaged file's content: None then (reconstruct)."""
        damaged = [file.path.name for file in self.files if not file.complete]
        if not damaged:
            return metadata
        self._add_problem(MetadataError(
            metadata_path(self.directory), f'lists {", ".join(damaged)}, which cannot be read '
            'completely; metadata reconstructed from what the files hold'))
        self._fallback = metadata
        return None

    def _check_agreement(self) -> None:
        """metadata.yaml and MCAP channels must say the same of each topic."""
        listed = self.metadata.topics()
        for file in self.files:
            for channel in file.channels.values():
                topic = listed.get(channel.topic)
                found = _topic_of_channel(file, channel)
                if topic is None:
                    self._add_problem(MetadataError(
                        metadata_path(self.directory), f'topic {channel.topic} of '
                        f'{file.path.name} is not in metadata.yaml'))
                elif topic != found:
                    self._add_problem(MetadataError(
                        metadata_path(self.directory), f'topic {channel.topic}: metadata.yaml '
                        f'and the channel of {file.path.name} disagree ({topic} != {found})'))

    def _add_problem(self, problem: BagError) -> None:
        if all(str(known) != str(problem) for known in self._problems):
            self._problems.append(problem)

    # -- reading ----------------------------------------------------------------------------

    @property
    def problems(self) -> List[BagError]:
        """Problems found so far: metadata, then each file's (grows while reading)."""
        result = list(self._problems)
        for file in self.files:
            result.extend(p for p in file.problems if str(p) not in map(str, result))
        return result

    def topics(self) -> Dict[str, TopicMetadata]:
        """Topic name -> TopicMetadata (type, offered QoS, type hash)."""
        return self.metadata.topics()

    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[BagMessage]:
        """Yield every message, or only those of the given topics, in log time order."""
        wanted: Optional[Set[str]] = None if topics is None else set(topics)
        streams = [_bag_messages(file.iter_messages(wanted)) for file in self.files]
        yield from heapq.merge(*streams, key=lambda message: message.log_time_ns)
        if self.strict and self.problems:
            raise self.problems[0]

    def __iter__(self) -> Iterator[BagMessage]:
        return self.messages()

    def info(self) -> BagInfo:
        return BagInfo(self.path, self.metadata, self.from_metadata_file,
                       [str(problem) for problem in self.problems])


def _bag_messages(items: Iterator[FileMessage]) -> Iterator[BagMessage]:
    for item in items:
        type_name = item.schema.name if item.schema is not None else ''
        yield BagMessage(item.channel.topic, type_name, item.message.data,
                         item.message.log_time, item.message.publish_time)


def _check_storage(directory: Path, metadata: BagMetadata) -> None:
    if metadata.storage_identifier != STORAGE_IDENTIFIER:
        raise BagError(metadata_path(directory), f'storage {metadata.storage_identifier!r} is '
                                                 'not supported (only mcap)')
    if metadata.compression_mode == 'file':
        raise BagError(metadata_path(directory), 'file-compressed bags '
                       f'({metadata.compression_format}) are not supported; decompress them')


def _resolve_listed(directory: Path, name: str) -> Path:
    """rosbag2 lists files relative to the bag; very old bags prefixed the bag's name."""
    candidate = directory / name
    if candidate.is_file():
        return candidate
    fallback = directory / Path(name).name
    return fallback if fallback.is_file() else candidate


def _topic_of_channel(file: McapFile, channel) -> TopicMetadata:
    schema = file.schemas.get(channel.schema_id)
    return TopicMetadata.from_channel(channel.topic, schema.name if schema else '',
                                      channel.message_encoding, channel.metadata)


def _stored_bag_metadata(file: McapFile) -> Optional[BagMetadata]:
    """Return the serialized metadata of a file's last readable ``rosbag2`` record, if any."""
    for record in reversed(file.metadata_records):
        if record.name != MCAP_METADATA_NAME or MCAP_METADATA_KEY not in record.metadata:
            continue
        try:
            return BagMetadata.from_dict(yaml.safe_load(record.metadata[MCAP_METADATA_KEY]))
        except (yaml.YAMLError, KeyError, TypeError, ValueError, AttributeError):
            file.add_problem('unreadable rosbag2 metadata record')
    return None


def reconstruct_metadata(files: List[McapFile], directory: Path,
                         fallback: Optional[BagMetadata] = None) -> BagMetadata:
    """Bag metadata from the MCAP files themselves (channels, statistics or a full read).

    custom_data and ros_distro come from the files' ``rosbag2`` records, else ``fallback``.
    """
    topics: Dict[str, TopicMetadata] = {}
    counts: Dict[str, int] = {}
    file_infos: List[FileInformation] = []
    stored: Optional[BagMetadata] = fallback
    for file in files:
        stored = _stored_bag_metadata(file) or stored
        channel_counts, first, last = file.message_counts()
        for channel_id, channel in file.channels.items():
            topics.setdefault(channel.topic, _topic_of_channel(file, channel))
            counts[channel.topic] = counts.get(channel.topic, 0) + channel_counts.get(
                channel_id, 0)
        total = sum(channel_counts.values())
        relative = _relative(file.path, directory)
        file_infos.append(FileInformation(relative, first, last - first, total) if total
                          else FileInformation(relative))
    return _aggregate(topics, counts, file_infos, stored)


def _relative(path: Path, directory: Path) -> str:
    try:
        return str(path.relative_to(directory))
    except ValueError:
        return path.name


def _aggregate(topics: Dict[str, TopicMetadata], counts: Dict[str, int],
               files: List[FileInformation], stored: Optional[BagMetadata]) -> BagMetadata:
    with_messages = [f for f in files if f.message_count]
    start = min((f.starting_time_ns for f in with_messages), default=TIME_POINT_MAX)
    end = max((f.starting_time_ns + f.duration_ns for f in with_messages), default=start)
    metadata = BagMetadata(
        duration_ns=end - start, starting_time_ns=start, message_count=sum(counts.values()),
        topics_with_message_count=[TopicInformation(topic, counts[name])
                                   for name, topic in topics.items()],
        relative_file_paths=[f.path for f in files], files=files)
    if stored is not None:
        metadata.custom_data = dict(stored.custom_data)
        metadata.ros_distro = stored.ros_distro or metadata.ros_distro
    return metadata


def read_messages(path: Union[str, Path], topics: Optional[Iterable[str]] = None,
                  strict: bool = False) -> Iterator[BagMessage]:
    """Messages of a bag in log time order; see BagReader."""
    return BagReader(path, strict=strict).messages(topics)


def info(path: Union[str, Path]) -> BagInfo:
    """Duration, start, end, message count and type per topic, and the problems found."""
    return BagReader(path).info()


def _seconds(nanoseconds: int) -> str:
    whole, fraction = divmod(int(nanoseconds), 10 ** 9)
    return f'{whole}.{fraction:09d}'


def format_info(bag_info: BagInfo) -> str:
    """Format a BagInfo as a ``ros2 bag info``-like text."""
    meta = bag_info.metadata
    lines = [f'Files:             {", ".join(meta.relative_file_paths)}',
             f'Storage id:        {meta.storage_identifier}',
             f'ROS distro:        {meta.ros_distro}',
             f'Duration:          {_seconds(meta.duration_ns)}s']
    if bag_info.message_count:
        lines += [f'Start:             {_seconds(bag_info.start_ns)}',
                  f'End:               {_seconds(bag_info.end_ns)}']
    lines.append(f'Messages:          {meta.message_count}')
    lines.append('Topic information:')
    for topic in meta.topics_with_message_count:
        about = topic.topic_metadata
        lines.append(f'  Topic: {about.name} | Type: {about.type_name} | Count: '
                     f'{topic.message_count} | Serialization Format: '
                     f'{about.serialization_format}')
    if not bag_info.from_metadata_file:
        lines.append('(metadata reconstructed from the .mcap files)')
    lines += [f'Problem: {problem}' for problem in bag_info.problems]
    return '\n'.join(lines)
