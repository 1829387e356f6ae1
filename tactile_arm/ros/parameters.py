"""Declare a node's ParamSpecs as ROS parameters with descriptors, ranges and validation."""

from typing import Any, Callable, Dict, Iterable, List, Optional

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
