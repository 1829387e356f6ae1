"""Rebuild a complete bag from the files a crash (SIGKILL, power loss) left behind.

Every .mcap file without a valid summary is rewritten with what can be read from it (all
complete chunks, in log time order, schemas, channels and their metadata unchanged, the same
chunk compression) into a temporary file that then replaces it; complete files are left as
they are. Then metadata.yaml is written from the files. Attachments of a damaged file are not
carried over (the recorder writes none).
"""

from dataclasses import dataclass, field
import io
import os
from pathlib import Path
from typing import Dict, List, Optional, Union

from mcap.data_stream import ReadDataStream
from mcap.records import Chunk
from mcap.writer import Writer as McapWriter

from .errors import BagError, NotABagError
from .mcapfile import McapFile
from .metadata import (BagMetadata, MCAP_METADATA_KEY, MCAP_METADATA_NAME, read_metadata,
                       write_metadata)
from .reader import mcap_files_in, reconstruct_metadata
from .writer import COMPRESSIONS, LIBRARY


@dataclass
class ReindexResult:
    """What reindex did: the new metadata, which files it rewrote, what it found wrong."""

    metadata: BagMetadata
    rewritten: List[str] = field(default_factory=list)
    recovered_messages: Dict[str, int] = field(default_factory=dict)
    problems: List[str] = field(default_factory=list)


def reindex(directory: Union[str, Path]) -> ReindexResult:
    """Make ``directory`` a complete, readable bag again; returns what was done."""
    directory = Path(directory)
    if not directory.is_dir():
        raise NotABagError(directory, 'reindex needs a bag directory')
    paths = mcap_files_in(directory)
    if not paths:
        raise NotABagError(directory, 'no .mcap files to reindex')
    files, problems = _open_all(paths)
    metadata = reconstruct_metadata(files, directory, _previous_metadata(directory))
    result = ReindexResult(metadata, problems=problems)
    for file in files:
        result.problems.extend(str(problem) for problem in file.problems)
        if not file.complete:
            result.recovered_messages[file.path.name] = _rewrite(file, metadata)
            result.rewritten.append(file.path.name)
    write_metadata(directory, metadata)
    return result


def _previous_metadata(directory: Path) -> Optional[BagMetadata]:
    """Return the old metadata.yaml's content if readable (custom_data, ros_distro)."""
    try:
        return read_metadata(directory)
    except BagError:
        return None


def _open_all(paths: List[Path]):
    files, problems = [], []
    for path in paths:
        try:
            files.append(McapFile(path))
        except NotABagError as error:
            problems.append(f'{error} (left out)')
    if not files:
        raise NotABagError(paths[0].parent, 'none of the .mcap files is an MCAP file')
    return files, problems


def _chunk_compression(file: McapFile) -> str:
    """Return the compression of the file's first chunk ('' for none or no chunks)."""
    for ref in file.data_refs:
        if not ref.is_chunk:
            continue
        with open(file.path, 'rb') as stream:
            stream.seek(ref.offset + 9)
            try:
                return Chunk.read(ReadDataStream(io.BytesIO(stream.read(ref.length - 9)))
                                  ).compression
            except Exception:  # damaged first chunk: fall back to no compression
                return ''
    return ''


def _rewrite(file: McapFile, metadata: BagMetadata) -> int:
    """Rewrite ``file`` completely; returns the number of messages kept."""
    compression = _chunk_compression(file) or 'none'
    if compression not in COMPRESSIONS:
        raise BagError(file.path, f'unsupported chunk compression {compression!r}')
    temporary = file.path.with_name(file.path.name + '.reindex')
    with open(temporary, 'wb') as stream:
        writer = McapWriter(stream, compression=COMPRESSIONS[compression])
        header = file.header
        writer.start(profile=header.profile if header else 'ros2',
                     library=header.library if header else LIBRARY)
        count = _copy_messages(file, writer)
        _copy_metadata_records(file, writer, metadata)
        writer.finish()
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(temporary, file.path)
    return count


def _copy_messages(file: McapFile, writer: McapWriter) -> int:
    schema_ids: Dict[int, int] = {}
    channel_ids: Dict[int, int] = {}
    count = 0
    for item in file.iter_messages():
        channel_id = _channel_id(file, writer, item.channel, schema_ids, channel_ids)
        message = item.message
        writer.add_message(channel_id, message.log_time, message.data, message.publish_time,
                           message.sequence)
        count += 1
    for channel in list(file.channels.values()):  # topics without any message kept
        _channel_id(file, writer, channel, schema_ids, channel_ids)
    return count


def _channel_id(file: McapFile, writer: McapWriter, channel, schema_ids: Dict[int, int],
                channel_ids: Dict[int, int]) -> int:
    """Return the new file's id of ``channel``, registering it (and its schema) if new."""
    if channel.id in channel_ids:
        return channel_ids[channel.id]
    schema = file.schemas.get(channel.schema_id) if channel.schema_id else None
    schema_id = 0
    if schema is not None:
        if schema.id not in schema_ids:
            schema_ids[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                           schema.data)
        schema_id = schema_ids[schema.id]
    channel_ids[channel.id] = writer.register_channel(
        channel.topic, channel.message_encoding, schema_id, dict(channel.metadata))
    return channel_ids[channel.id]


def _copy_metadata_records(file: McapFile, writer: McapWriter, metadata: BagMetadata) -> None:
    for record in file.metadata_records:
        if record.name != MCAP_METADATA_NAME:
            writer.add_metadata(record.name, dict(record.metadata))
    writer.add_metadata(MCAP_METADATA_NAME,
                        {MCAP_METADATA_KEY: metadata.to_serialized_metadata()})
