"""Declare a node's ParamSpecs as ROS parameters with descriptors, ranges and validation."""

from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

from tactile_arm.params import ParamSpec, validate


class ParameterError(RuntimeError):
    """A parameter given at start is refused; the message names it and says why."""


def _descriptor(spec: ParamSpec) -> ParameterDescriptor:
    desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.choices:
        desc.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    kind = spec.kind
    if kind is float and (spec.min_value is not None or spec.max_value is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.min_value if spec.min_value is not None else -1e308),
            to_value=float(spec.max_value if spec.max_value is not None else 1e308),
            step=0.0)]
    elif kind is int and (spec.min_value is not None or spec.max_value is not None):
        desc.integer_range = [IntegerRange(
            from_value=int(spec.min_value if spec.min_value is not None else -2 ** 62),
            to_value=int(spec.max_value if spec.max_value is not None else 2 ** 62), step=1)]
    return desc


def _range_text(spec: ParamSpec) -> str:
    if spec.choices:
        return 'one of ' + ', '.join(spec.choices)
    if spec.min_value is not None or spec.max_value is not None:
        return f'{spec.kind.__name__} in [{spec.min_value}, {spec.max_value}]'
    return f'type {spec.kind.__name__}'


def _coerce(spec: ParamSpec, value: Any) -> Any:
    """YAML writes 1 for 1.0: accept an integer for a float parameter."""
    if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if spec.kind is list and value is not None:
        return [float(v) for v in value]
    return value


def declare(node: Node, specs: Iterable[ParamSpec],
            on_change: Optional[Callable[[Dict[str, Any]], None]] = None,
            check: Optional[Callable[[Dict[str, Any]], Optional[str]]] = None
            ) -> Dict[str, Any]:
    """Declare every spec, check the start values, and guard later changes.

    Returns the validated values. A bad start value raises ParameterError with the reason; a
    bad change at run time is refused (SetParametersResult(successful=False, reason=...)).
    ``check`` (optional) sees all the values, as they would be after the change, and returns
    the reason they are refused together (rules across parameters) or None.
    ``on_change`` receives the accepted changed values.
    """
    specs = list(specs)
    by_name = {s.name: s for s in specs}
    values: Dict[str, Any] = {}
    problems: List[str] = []
    for spec in specs:
        desc = _descriptor(spec)
        desc.type = {bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER,
                     float: Parameter.Type.DOUBLE, str: Parameter.Type.STRING,
                     list: Parameter.Type.DOUBLE_ARRAY}[spec.kind].value
        try:
            value = node.declare_parameter(spec.name, spec.default, desc).value
        except Exception as exc:  # noqa: BLE001 - rclpy raises several types (range, type)
            problems.append(f'{spec.name}: {exc} ({spec.description}; '
                            f'{_range_text(spec)})')
            continue
        value = _coerce(spec, value)
        reason = validate(spec, value)
        if reason:
            problems.append(reason)
        values[spec.name] = value
    if not problems and check is not None:
        reason = check(dict(values))
        if reason:
            problems.append(reason)
    if problems:
        raise ParameterError('refused parameters: ' + '; '.join(problems))

    def on_set(params: List[Parameter]) -> SetParametersResult:
        changed = {}
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            if spec.read_only:
                return SetParametersResult(successful=False,
                                           reason=f'{p.name} is read-only: restart the node')
            value = _coerce(spec, p.value)
            reason = validate(spec, value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            changed[p.name] = value
        if changed and check is not None:
            reason = check({**values, **changed})
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        values.update(changed)
        if changed and on_change is not None:
            on_change(changed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


# --- what a user passed that no node takes (issue 11) --------------------------------------

IGNORED_PREFIXES = ('qos_overrides.',)      # rclpy's own, declared only with the option on


def _nearest(name: str, known: Iterable[str]) -> str:
    import difflib
    close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
    return f' (did you mean {close[0]!r}?)' if close else ''


def unknown_parameters(node: Node) -> List[str]:
    """The parameters given to ``node`` (``-p``, a params file's section for it, ``--set``)
    that it does not declare, each with the nearest one it does: a typo that would otherwise
    start the node with the default."""
    declared = set(node._parameters)                      # rclpy keeps them by name
    given = getattr(node, '_parameter_overrides', {})
    return [f'{name!r}{_nearest(name, declared)}' for name in sorted(given)
            if name not in declared and not name.startswith(IGNORED_PREFIXES)]


def params_files(args: Optional[Sequence[str]]) -> List[str]:
    """The ``--params-file`` paths among the ROS arguments of a command line."""
    import sys
    argv = list(sys.argv if args is None else args)
    files, in_ros = [], False
    for i, a in enumerate(argv):
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def load_params_file(path: str) -> Dict[str, Any]:
    """A params file as rcl will read it, or ParameterError with a one-line reason (a missing
    file, a YAML error with its line, a file that is not node sections of parameters)."""
    import yaml
    from pathlib import Path
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f'params file {path}: no such file')
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise ParameterError(f'params file {path}: not YAML{where}: {problem}') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f'params file {path}: cannot be read: {exc}') from None
    if not isinstance(doc, dict) or not doc:
        raise ParameterError(f'params file {path}: needs node sections '
                             '("<node>: {ros__parameters: {...}}")')
    return doc


def _sections(doc: Dict[str, Any], prefix: str = '') -> List[str]:
    """The node keys of a params file: 'name', '/ns/name', '/**', nested namespaces."""
    out = []
    for key, value in doc.items():
        key = str(key)
        if not isinstance(value, dict):
            continue
        full = f'{prefix}/{key.lstrip("/")}' if prefix else key
        if 'ros__parameters' in value:
            out.append(full)
        else:
            out.extend(_sections(value, full))
    return out


def section_applies(key: str, node_fqn: str) -> bool:
    """Whether a params file's node key applies to the node (rcl's wildcards: ``*`` one
    token, ``**`` any; a key without a leading slash names the node in any namespace)."""
    import re
    name = node_fqn.rsplit('/', 1)[-1]
    if not key.startswith('/'):
        if '/' not in key:
            return _match(key, name)
        key = '/' + key
    pattern = re.escape(key).replace(r'/\*\*', '(/[^/]+)*').replace(r'\*\*', '.*') \
        .replace(r'\*', '[^/]+')
    return re.fullmatch(pattern, node_fqn) is not None


def _match(key: str, name: str) -> bool:
    import fnmatch
    return key in ('*', '**') or fnmatch.fnmatchcase(name, key.replace('**', '*'))


def check_params_files(files: Sequence[str], node_fqns: Sequence[str]) -> None:
    """ParameterError when a params file given to these nodes has no section for any of them
    (a misspelt node key drops the whole file), naming the nearest key."""
    for path in files:
        keys = _sections(load_params_file(path))
        if not keys:
            raise ParameterError(f'params file {path}: no "<node>: ros__parameters:" section')
        if not any(section_applies(k, fqn) for k in keys for fqn in node_fqns):
            names = [f.rsplit('/', 1)[-1] for f in node_fqns]
            hint = ''
            for k in keys:
                hint = hint or _nearest(k.rsplit('/', 1)[-1], names)
            raise ParameterError(
                f'params file {path} has no section for {", ".join(node_fqns)}: its node keys '
                f'are {", ".join(keys)}{hint}; nothing in it would be applied')
