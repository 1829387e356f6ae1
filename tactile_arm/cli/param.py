"""tactile-arm param get | set | describe | specs."""

import sys
import time

import yaml

from tactile_arm.params import ParamSpec

NODE_SPECS = {
    'arm_driver': 'tactile_arm.sim.driver_config:ARM_DRIVER_PARAMS',
    'taxel_skin': 'tactile_arm.skin.node_config:TAXEL_SKIN_PARAMS',
    'torque_sensors': 'tactile_arm.torque.node_config:TORQUE_SENSORS_PARAMS',
    'force_estimator': 'tactile_arm.estimation.node_config:FORCE_ESTIMATOR_PARAMS',
    'admittance_controller': 'tactile_arm.control.node_config:ADMITTANCE_CONTROLLER_PARAMS',
    'teleop': 'tactile_arm.control.node_config:TELEOP_PARAMS',
    'taclink_camera': 'tactile_arm.taclink.node_config:TACLINK_CAMERA_PARAMS',
    'scene': 'tactile_arm.viz.node_config:SCENE_PARAMS',
    'viewer': 'tactile_arm.viz.node_config:VIEWER_PARAMS',
}


def node_specs(node: str):
    import importlib
    target = NODE_SPECS.get(node.lstrip('/'))
    if target is None:
        raise KeyError(f'no parameter specs for {node!r}; known: {", ".join(NODE_SPECS)}')
    module, _, attr = target.partition(':')
    return getattr(importlib.import_module(module), attr)


def _range(spec: ParamSpec) -> str:
    if spec.choices:
        return '{' + ', '.join(spec.choices) + '}'
    if spec.min_value is not None or spec.max_value is not None:
        return f'[{spec.min_value}, {spec.max_value}]'
    return ''


def specs(args) -> int:
    for s in node_specs(args.node):
        ro = ' (read-only)' if s.read_only else ''
        print(f'{s.name}: {s.default!r} {_range(s)}{ro}\n    {s.description}')
    return 0


def _call(node_name: str, service: str, srv_type, request, timeout: float = 10.0):
    import rclpy
    rclpy.init()
    node = rclpy.create_node(f'tactile_arm_param_{int(time.time() * 1000) % 100000}')
    try:
        client = node.create_client(srv_type, f'{node_name}/{service}')
        if not client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError(f'node {node_name} not found (no {service} service)')
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        if not future.done():
            raise RuntimeError(f'{node_name}/{service} did not answer')
        return future.result()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _value(pv):
    from rcl_interfaces.msg import ParameterType as T
    return {T.PARAMETER_BOOL: pv.bool_value, T.PARAMETER_INTEGER: pv.integer_value,
            T.PARAMETER_DOUBLE: pv.double_value, T.PARAMETER_STRING: pv.string_value,
            T.PARAMETER_DOUBLE_ARRAY: list(pv.double_array_value)}.get(pv.type)


def main(args) -> int:
    if args.param_cmd == 'specs':
        try:
            return specs(args)
        except KeyError as exc:
            print(exc, file=sys.stderr)
            return 2
    from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
    from rclpy.parameter import Parameter
    node = args.node if args.node.startswith('/') else '/' + args.node
    try:
        if args.param_cmd == 'get':
            res = _call(node, 'get_parameters', GetParameters,
                        GetParameters.Request(names=[args.name]))
            if not res.values or res.values[0].type == 0:
                print(f'parameter {args.name} not set on {node}', file=sys.stderr)
                return 1
            print(_value(res.values[0]))
            return 0
        if args.param_cmd == 'describe':
            res = _call(node, 'describe_parameters', DescribeParameters,
                        DescribeParameters.Request(names=[args.name]))
            d = res.descriptors[0]
            print(f'{d.name}: {d.description}')
            for r in d.floating_point_range:
                print(f'  range: [{r.from_value}, {r.to_value}]')
            for r in d.integer_range:
                print(f'  range: [{r.from_value}, {r.to_value}]')
            if d.additional_constraints:
                print(f'  constraints: {d.additional_constraints}')
            if d.read_only:
                print('  read-only')
            return 0
        value = yaml.safe_load(args.value)
        param = Parameter(args.name, value=value).to_parameter_msg()
        res = _call(node, 'set_parameters', SetParameters,
                    SetParameters.Request(parameters=[param]))
        result = res.results[0]
        if result.successful:
            print('Set parameter successful')
            return 0
        print(f'Setting parameter failed: {result.reason}', file=sys.stderr)
        return 1
    except RuntimeError as exc:
        print(exc, file=sys.stderr)
        return 1
