r"""Message definitions as rosbag2 stores them in MCAP schemas (encoding ``ros2msg``).

rosbag2 Jazzy (``rosbag2_cpp`` LocalMessageDefinitionSource) builds a schema's text from the
installed ``share/<pkg>/msg/<Type>.msg`` files: the root file's text verbatim, then, for each
dependency in sorted order and depth first, each one only once in the whole text::

    "\n" + "=" * 80 + "\n" + "MSG: " + "<pkg>/<Type>" + "\n" + <that file's text>

A dependency is named as the field type is written in the .msg (``std_msgs/Header``), or
``<own pkg>/<Type>`` when written without a package. The type hash (RIHS01) is read from the
``<Type>.json`` type description that rosidl generates next to the .msg.
"""

from dataclasses import dataclass
import functools
import json
import os
from pathlib import Path
import re
import sys
from typing import Iterable, List, Optional, Sequence, Set, Tuple

from .errors import UnknownMessageTypeError

SCHEMA_ENCODING = 'ros2msg'
SEPARATOR = '=' * 80

# A field's type in a .msg line ("pkg/Type[] name" -> "pkg/Type"), as rosbag2 matches it.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$')
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})


@dataclass(frozen=True)
class MessageDefinition:
    """A message type's full schema text and its type hash."""

    type_name: str      # 'pkg/msg/Type', the MCAP schema name
    encoding: str       # 'ros2msg'
    text: str           # root definition followed by every dependency
    type_hash: str      # 'RIHS01_<hex>' or '' when no type description is installed
    dependencies: Tuple[str, ...]  # 'pkg/Type' names in the order they appear in ``text``


def split_type_name(type_name: str) -> Tuple[str, str, str]:
    """Split 'pkg/msg/Type' or 'pkg/Type' into (pkg, 'msg', Type); BagError when malformed."""
    match = _TYPE_NAME.match(type_name or '')
    if match is None:
        raise UnknownMessageTypeError(
            None, f'message type {type_name!r} is not of the form pkg/msg/Type')
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


def normalize_type_name(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    package, namespace, name = split_type_name(type_name)
    return f'{package}/{namespace}/{name}'


def search_prefixes() -> List[Path]:
    """Install prefixes searched for ``share/<pkg>``: AMENT_PREFIX_PATH, then sys.prefix."""
    entries = [entry for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
               if entry]
    prefixes: List[Path] = []
    for entry in entries + [sys.prefix]:
        path = Path(entry)
        if path not in prefixes:
            prefixes.append(path)
    return prefixes


def find_definition_file(type_name: str, prefixes: Optional[Sequence[Path]] = None,
                         suffix: str = '.msg') -> Path:
    """Path of ``<prefix>/share/<pkg>/<ns>/<Type><suffix>`` in the first prefix that has it."""
    package, namespace, name = split_type_name(type_name)
    searched = list(prefixes) if prefixes is not None else search_prefixes()
    for prefix in searched:
        candidate = Path(prefix) / 'share' / package / namespace / f'{name}{suffix}'
        if candidate.is_file():
            return candidate
    raise UnknownMessageTypeError(
        None, f'unknown message type {type_name!r}: no share/{package}/{namespace}/'
              f'{name}{suffix} under {", ".join(str(p) for p in searched) or "no prefix"}'
              ' (AMENT_PREFIX_PATH, sys.prefix)')


def parse_dependencies(text: str, package: str) -> List[str]:
    """Sorted non-primitive field types of a .msg text, as 'pkg/Type'."""
    dependencies: Set[str] = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        dependencies.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(dependencies)


def read_type_hash(type_name: str, prefixes: Optional[Sequence[Path]] = None) -> str:
    """Return the RIHS01 hash from the installed ``<Type>.json`` ('' when there is none)."""
    try:
        path = find_definition_file(type_name, prefixes, suffix='.json')
    except UnknownMessageTypeError:
        return ''
    try:
        description = json.loads(path.read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return ''
    wanted = normalize_type_name(type_name)
    for entry in description.get('type_hashes', []):
        if entry.get('type_name') == wanted:
            return str(entry.get('hash_string', ''))
    return ''


def _load_text(type_name: str, prefixes: Sequence[Path]) -> str:
    return find_definition_file(type_name, prefixes).read_text(encoding='utf-8')


def _append_dependencies(text: str, package: str, prefixes: Sequence[Path],
                         seen: Set[str], order: List[str], depth: int) -> str:
    if depth <= 0:
        raise UnknownMessageTypeError(None, 'message definitions nest too deeply (cycle?)')
    result = text
    for dependency in parse_dependencies(text, package):
        if dependency in seen:
            continue
        seen.add(dependency)
        order.append(dependency)
        dependency_text = _load_text(dependency, prefixes)
        result += f'\n{SEPARATOR}\nMSG: {dependency}\n'
        result += _append_dependencies(dependency_text, dependency.split('/')[0], prefixes,
                                       seen, order, depth - 1)
    return result


@functools.lru_cache(maxsize=256)
def _cached_definition(type_name: str, prefixes: Tuple[Path, ...]) -> MessageDefinition:
    package, _, _ = split_type_name(type_name)
    order: List[str] = []
    text = _append_dependencies(_load_text(type_name, prefixes), package, prefixes,
                                set(), order, depth=50)
    return MessageDefinition(
        type_name=normalize_type_name(type_name), encoding=SCHEMA_ENCODING, text=text,
        type_hash=read_type_hash(type_name, prefixes), dependencies=tuple(order))


def message_definition(type_name: str,
                       prefixes: Optional[Iterable[Path]] = None) -> MessageDefinition:
    """Full ros2msg schema text and RIHS01 hash of ``type_name`` (UnknownMessageTypeError)."""
    searched = tuple(Path(p) for p in prefixes) if prefixes is not None \
        else tuple(search_prefixes())
    return _cached_definition(normalize_type_name(type_name), searched)
