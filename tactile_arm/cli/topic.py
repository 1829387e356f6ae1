"""tactile-arm topic list | echo | hz | pub, and service call: the live graph from the shell."""

import importlib
import json
import sys
import time
from typing import Any, List, Optional

import yaml

MAX_ARRAY = 32


def import_type(name: str):
    """'sensor_msgs/msg/JointState' (or 'sensor_msgs/JointState') -> the message class."""
    parts = name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f'bad type name {name!r}: expected pkg/msg/Type')
    pkg, kind, cls = parts
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
        return getattr(module, cls)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f'unknown type {name!r}: {exc}') from None


def to_plain(msg: Any, full_length: bool = False) -> Any:
    """A message as plain Python (dicts, lists, numbers), long arrays summarised."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {f: to_plain(getattr(msg, f), full_length)
                for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)):
        msg = list(msg)
    if hasattr(msg, 'tolist'):   # numpy / array.array
        msg = msg.tolist()
    if isinstance(msg, (list, tuple)):
        if not full_length and len(msg) > MAX_ARRAY:
            kind = type(msg[0]).__name__ if msg else 'value'
            return f'<sequence of {kind}, length {len(msg)}>'
        return [to_plain(v, full_length) for v in msg]
    return msg


def get_field(plain: Any, path: str) -> Any:
    """Dotted path with optional indices: 'header.stamp.sec', 'position[0]'."""
    value = plain
    for part in path.split('.'):
        name, _, rest = part.partition('[')
        if name:
            if not isinstance(value, dict) or name not in value:
                raise KeyError(f'no field {name!r} in {path!r}')
            value = value[name]
        while rest:
            index, _, rest = rest.partition(']')
            value = value[int(index)]
            rest = rest.lstrip('[')
    return value


def from_plain(cls, values: Any):
    """Build a message of class ``cls`` from a mapping (recursively)."""
    msg = cls()
    if values is None:
        return msg
    if not isinstance(values, dict):
        raise ValueError(f'{cls.__name__} needs a mapping of fields, got {values!r}')
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        if key not in fields:
            raise ValueError(f'{cls.__name__} has no field {key!r}; fields: '
                             f'{", ".join(fields)}')
        current = getattr(msg, key)
        if hasattr(current, 'get_fields_and_field_types'):
            setattr(msg, key, from_plain(type(current), value))
        elif fields[key].startswith('double') or fields[key].startswith('float'):
            setattr(msg, key, float(value))
        elif 'sequence<double' in fields[key] or 'sequence<float' in fields[key] or \
                (fields[key].startswith(('double[', 'float[')) and isinstance(value, list)):
            setattr(msg, key, [float(v) for v in value])
        else:
            setattr(msg, key, value)
    return msg


def _node(name: str):
    import rclpy
    rclpy.init()
    return rclpy.create_node(f'{name}_{int(time.time() * 1000) % 100000}')


def _shutdown(node) -> None:
    import rclpy
    node.destroy_node()
    rclpy.try_shutdown()


def wait_for_type(node, topic: str, timeout: float) -> Optional[str]:
    import rclpy
    end = time.monotonic() + timeout
    while True:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return types[0]
        if time.monotonic() > end:
            return None
        rclpy.spin_once(node, timeout_sec=0.05)


def matching_qos(node, topic: str, reliability: str = 'auto', live: bool = False):
    """A subscription QoS that matches the topic's publishers (reliable only if all are;
    transient local only if all are, as ``ros2 topic echo`` does: a late joiner then gets the
    history they keep). ``live``: volatile, only what is published from now on (for rates)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    infos = node.get_publishers_info_by_topic(topic)
    qos = QoSProfile(depth=100)
    if reliability == 'reliable':
        qos.reliability = ReliabilityPolicy.RELIABLE
    elif reliability == 'best_effort' or any(
            i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    else:
        qos.reliability = ReliabilityPolicy.RELIABLE
    if not live and infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                  for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


def topic_list(args) -> int:
    import rclpy
    node = _node('tactile_arm_topic_list')
    try:
        end = time.monotonic() + args.spin_time
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        for name, types in sorted(node.get_topic_names_and_types()):
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    finally:
        _shutdown(node)
    return 0


def echo(args) -> int:
    import rclpy
    node = _node('tactile_arm_topic_echo')
    try:
        type_name = wait_for_type(node, args.topic, args.timeout or 10.0)
        if type_name is None:
            print(f'topic {args.topic} not found', file=sys.stderr)
            return 1
        cls = import_type(type_name)
        received: List[Any] = []
        limit = 1 if args.once else args.count

        def callback(msg) -> None:
            if limit and len(received) >= limit:
                return
            received.append(1)
            plain = to_plain(msg, args.full_length)
            if args.field:
                plain = get_field(plain, args.field)
            text = yaml.safe_dump(plain, default_flow_style=None, sort_keys=False,
                                  width=99) if not isinstance(plain, (int, float, str)) \
                else f'{plain}\n'
            sys.stdout.write(text + '---\n')
            sys.stdout.flush()

        node.create_subscription(cls, args.topic, callback,
                                 matching_qos(node, args.topic, args.qos_reliability))
        start = time.monotonic()
        while not (limit and len(received) >= limit):
            rclpy.spin_once(node, timeout_sec=0.05)
            if args.timeout and not received and time.monotonic() - start > args.timeout:
                print(f'no message on {args.topic} within {args.timeout} s', file=sys.stderr)
                return 1
    except KeyboardInterrupt:
        pass
    finally:
        _shutdown(node)
    return 0


def rate_figures(stamps: List[float]) -> dict:
    """Rate and inter-arrival jitter of receive times (s)."""
    if len(stamps) < 2:
        return {'count': len(stamps), 'rate_hz': 0.0}
    import numpy as np
    dt = np.diff(np.asarray(stamps))
    return {'count': len(stamps), 'rate_hz': float((len(stamps) - 1) / (stamps[-1] - stamps[0])),
            'min_s': float(dt.min()), 'max_s': float(dt.max()), 'std_s': float(dt.std()),
            'p99_s': float(np.percentile(dt, 99))}


def hz(args) -> int:
    import rclpy
    node = _node('tactile_arm_topic_hz')
    stamps: List[float] = []
    try:
        type_name = wait_for_type(node, args.topic, 10.0)
        if type_name is None:
            print(f'topic {args.topic} not found', file=sys.stderr)
            return 1
        cls = import_type(type_name)
        node.create_subscription(cls, args.topic,
                                 lambda _msg: stamps.append(time.monotonic()),
                                 matching_qos(node, args.topic, live=True), raw=True)
        start = time.monotonic()
        last_print = start
        while not args.duration or time.monotonic() - start < args.duration:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - last_print >= 1.0 and len(stamps) > 1:
                last_print = time.monotonic()
                f = rate_figures(stamps[-args.window:])
                print(f'average rate: {f["rate_hz"]:.3f}\n\tmin: {f["min_s"]:.6f}s max: '
                      f'{f["max_s"]:.6f}s std dev: {f["std_s"]:.6f}s window: {f["count"]}',
                      flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        _shutdown(node)
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(rate_figures(stamps), fh, indent=2)
    return 0 if stamps else 1


def pub(args) -> int:
    import rclpy
    from tactile_arm.ros.qos import COMMAND
    try:
        cls = import_type(args.type)
        msg = from_plain(cls, yaml.safe_load(args.values))
    except (ValueError, TypeError, AssertionError, yaml.YAMLError) as exc:
        print(f'tactile-arm topic pub: {exc}', file=sys.stderr)
        return 2
    node = _node('tactile_arm_topic_pub')
    try:
        publisher = node.create_publisher(cls, args.topic, COMMAND)
        end = time.monotonic() + args.wait_matching
        while publisher.get_subscription_count() == 0 and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        times = 1 if args.once else args.times
        count = 0
        period = 1.0 / args.rate if args.rate > 0 else 1.0
        next_time = time.monotonic()
        while not times or count < times:
            publisher.publish(msg)
            count += 1
            next_time += period
            while time.monotonic() < next_time:
                rclpy.spin_once(node, timeout_sec=max(0.0, next_time - time.monotonic()))
        # let reliable delivery finish before the process goes away
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    finally:
        _shutdown(node)
    return 0


def service_call(args) -> int:
    import rclpy
    try:
        parts = args.type.split('/')
        if len(parts) == 2:
            parts = [parts[0], 'srv', parts[1]]
        srv = getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])
        request = from_plain(srv.Request, yaml.safe_load(args.values))
    except (ValueError, AttributeError, ImportError, IndexError, yaml.YAMLError) as exc:
        print(f'tactile-arm service call: bad type or request: {exc}', file=sys.stderr)
        return 2
    node = _node('tactile_arm_service_call')
    try:
        client = node.create_client(srv, args.service)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'service {args.service} not available', file=sys.stderr)
            return 1
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=args.timeout)
        if not future.done():
            print(f'service {args.service} did not answer within {args.timeout} s',
                  file=sys.stderr)
            return 1
        sys.stdout.write(yaml.safe_dump(to_plain(future.result()), sort_keys=False))
    finally:
        _shutdown(node)
    return 0


def main(args) -> int:
    handlers = {'list': topic_list, 'echo': echo, 'hz': hz, 'pub': pub}
    try:
        return handlers[args.topic_cmd](args)
    except (ValueError, KeyError) as exc:
        print(f'tactile-arm topic {args.topic_cmd}: {exc}', file=sys.stderr)
        return 2
