"""The common ``main`` of every node (the demo_nodes_py pattern), with a clean refusal."""

from typing import Callable, Optional, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from tactile_arm.ros.parameters import ParameterError

CONFIG_ERROR = 2


def run_node(factory: Callable[[], Node], name: str,
             args: Optional[Sequence[str]] = None, events_executor: bool = False) -> int:
    """Init, build the node, spin until Ctrl-C / SIGTERM / shutdown.

    A refused parameter or a bad configuration while building the node is logged with its
    reason and gives exit code 2; errors while running propagate (a crash is a bug), except
    the errors rclpy raises when Ctrl-C / SIGTERM shut the context down under a node that is
    still starting or inside a callback (a clean stop, exit code 0).
    ``events_executor`` spins with rclpy's EventsExecutor (about half the CPU per callback),
    for the high-rate nodes.
    """
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = factory()
        except (ParameterError, ValueError, FileNotFoundError) as exc:
            rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
            return CONFIG_ERROR
        if events_executor:
            # EventsExecutor.spin() does not return on SIGINT/SIGTERM (rclpy 7.1); spinning in
            # short slices lets the shutdown that rclpy's signal handler triggers end the loop.
            executor = EventsExecutor()
            executor.add_node(node)
            while node.context.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RCLError, RuntimeError):
        if rclpy.ok():
            raise   # not a shutdown race: a bug
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
