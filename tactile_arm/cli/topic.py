"""tactile-arm topic list | echo | hz | pub, and service call: the live graph from the shell."""

import importlib
import json
import signal
import threading
import sys
import time
from typing import Any, List, Optional

import yaml

from tactile_arm.ros.messages import from_plain, get_field, import_type, to_plain


_STOP = threading.Event()     # Ctrl-C or SIGTERM asked the command to end


def _interrupt(signum, frame) -> None:
    _STOP.set()


def _spin(node, timeout_sec: float) -> None:
    """One spin; then, if Ctrl-C or SIGTERM came, KeyboardInterrupt, raised here between two
    spins. Raised by the signal itself it can land anywhere inside rclpy's executor and its
    entities' context managers (even between an ``__enter__`` and its block), and once a
    ``topic echo`` did not end within 10 s of a SIGINT (killed, in a suite run); where it hung
    was not seen, so the exception now comes only at this one safe point."""
    import rclpy
    rclpy.spin_once(node, timeout_sec=timeout_sec)
    if _STOP.is_set():
        raise KeyboardInterrupt


def _node(name: str):
    """The command's node. Ctrl-C and SIGTERM set a flag that the next spin turns into a
    KeyboardInterrupt (then the ``finally``): rclpy's own handler would shut the context down
    under the loop, which then ends in ExternalShutdownException or a wait-set RCLError
    traceback."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, _interrupt)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    return rclpy.create_node(f'{name}_{int(time.time() * 1000) % 100000}')


def _shutdown(node) -> None:
    import rclpy
    node.destroy_node()
    rclpy.try_shutdown()


def wait_for_type(node, topic: str, timeout: float) -> Optional[str]:
    end = time.monotonic() + timeout
    while True:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return types[0]
        if time.monotonic() > end:
            return None
        _spin(node, timeout_sec=0.05)


def topic_list(args) -> int:
    node = _node('tactile_arm_topic_list')
    try:
        end = time.monotonic() + args.spin_time
        while time.monotonic() < end:
            _spin(node, timeout_sec=0.05)
        for name, types in sorted(node.get_topic_names_and_types()):
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    finally:
        _shutdown(node)
    return 0


def echo(args) -> int:
    from tactile_arm.ros.qos import matching_qos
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
            _spin(node, timeout_sec=0.05)
            if args.timeout and not received and time.monotonic() - start > args.timeout:
                print(f'no message on {args.topic} within {args.timeout} s', file=sys.stderr)
                return 1
    except KeyboardInterrupt:     # Ctrl-C or SIGTERM (_node): a quiet end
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
    from tactile_arm.ros.qos import matching_qos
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
            _spin(node, timeout_sec=0.05)
            if time.monotonic() - last_print >= 1.0 and len(stamps) > 1:
                last_print = time.monotonic()
                f = rate_figures(stamps[-args.window:])
                print(f'average rate: {f["rate_hz"]:.3f}\n\tmin: {f["min_s"]:.6f}s max: '
                      f'{f["max_s"]:.6f}s std dev: {f["std_s"]:.6f}s window: {f["count"]}',
                      flush=True)
    except KeyboardInterrupt:     # Ctrl-C or SIGTERM (_node): a quiet end
        pass
    finally:
        _shutdown(node)
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump(rate_figures(stamps), fh, indent=2)
    return 0 if stamps else 1


def pub(args) -> int:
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
            _spin(node, timeout_sec=0.05)
        times = 1 if args.once else args.times
        count = 0
        period = 1.0 / args.rate if args.rate > 0 else 1.0
        next_time = time.monotonic()
        while not times or count < times:
            publisher.publish(msg)
            count += 1
            next_time += period
            while time.monotonic() < next_time:
                _spin(node, timeout_sec=max(0.0, next_time - time.monotonic()))
        # let reliable delivery finish before the process goes away
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            _spin(node, timeout_sec=0.05)
    except KeyboardInterrupt:     # Ctrl-C or SIGTERM (_node): a quiet end
        pass
    finally:
        _shutdown(node)
    return 0


def service_call(args) -> int:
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
        end = time.monotonic() + args.timeout
        while not client.service_is_ready() and time.monotonic() < end:
            _spin(node, 0.05)                   # Ctrl-C ends the wait at once
        if not client.service_is_ready():
            print(f'service {args.service} not available', file=sys.stderr)
            return 1
        future = client.call_async(request)
        end = time.monotonic() + args.timeout
        while not future.done() and time.monotonic() < end:
            _spin(node, min(0.05, max(0.0, end - time.monotonic())))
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
