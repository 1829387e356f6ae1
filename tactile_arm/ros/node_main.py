"""The common ``main`` of every node (the demo_nodes_py pattern), with a clean refusal."""

import signal
from typing import Callable, List, Optional, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from tactile_arm.ros.parameters import (
    check_params_files, load_params_file, ParameterError, params_files, unknown_parameters)

CONFIG_ERROR = 2


class _StopRequest:
    """SIGINT / SIGTERM ask the spin loop to end between two callbacks (a second one interrupts
    at once, for a node stuck outside its spin)."""

    def __init__(self) -> None:
        self.signal: Optional[int] = None

    def __call__(self, signum, frame) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signum

    def install(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self)


def run_node(factory: Callable[[], Node], name: str,
             args: Optional[Sequence[str]] = None, events_executor: bool = False) -> int:
    """Init, build the node, spin until Ctrl-C / SIGTERM / shutdown (:func:`run_nodes` with one
    node)."""
    return run_nodes([factory], name, args, events_executor)


def run_nodes(factories: Sequence[Callable[[], Node]], name: str,
              args: Optional[Sequence[str]] = None, events_executor: bool = False) -> int:
    """Init, build the nodes, spin them on one executor until Ctrl-C / SIGTERM / shutdown.

    A refused parameter or a bad configuration while building the node is logged with its
    reason and gives exit code 2; errors while running propagate (a crash is a bug), except
    the errors rclpy raises when Ctrl-C / SIGTERM shut the context down under a node that is
    still starting or inside a callback (a clean stop, exit code 0).
    ``events_executor`` spins with rclpy's EventsExecutor (about half the CPU per callback),
    for the high-rate nodes.
    """
    # Ctrl-C / SIGTERM end the spin loop between callbacks; then the nodes are destroyed and
    # the context shut down. rclpy's own handlers shut the context down at once, under a
    # callback that is still publishing (RCLError), and Python's KeyboardInterrupt lands inside
    # a callback: the executor logged either as a FATAL exception with its traceback.
    stop = _StopRequest()
    stop.install()
    log = rclpy.logging.get_logger(name)
    files = params_files(args)
    try:
        for path in files:          # a missing or broken file: one line, not rcl's traceback
            load_params_file(path)
    except ParameterError as exc:
        log.fatal(f'cannot start: {exc}')
        return CONFIG_ERROR
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:         # e.g. a malformed -p or remap
        log.fatal(f'cannot start: bad ROS arguments: {str(exc).splitlines()[0]}')
        return CONFIG_ERROR
    nodes: List[Node] = []
    try:
        for factory in factories:
            try:
                node = factory()
                nodes.append(node)
                unknown = unknown_parameters(node)
                if unknown:
                    raise ParameterError(
                        f'{node.get_fully_qualified_name()} has no parameter '
                        + ', '.join(unknown) + ' (`tactile-arm param specs '
                        f'{node.get_name()}` lists them)')
            except (ParameterError, ValueError, FileNotFoundError) as exc:
                log.fatal(f'cannot start: {exc}')
                return CONFIG_ERROR
        try:
            check_params_files(files, [n.get_fully_qualified_name() for n in nodes])
        except ParameterError as exc:
            log.fatal(f'cannot start: {exc}')
            return CONFIG_ERROR
        executor = EventsExecutor() if events_executor else SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        while rclpy.ok() and stop.signal is None:     # short slices: the stop is seen
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RCLError, RuntimeError):
        if rclpy.ok():
            raise   # not a shutdown race: a bug
    finally:
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
