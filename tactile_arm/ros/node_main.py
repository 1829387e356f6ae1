"""The common ``main`` of every node (the demo_nodes_py pattern), with a clean refusal."""

from typing import Callable, List, Optional, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from tactile_arm.ros.parameters import ParameterError

CONFIG_ERROR = 2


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
    rclpy.init(args=args)
    nodes: List[Node] = []
    try:
        for factory in factories:
            try:
                nodes.append(factory())
            except (ParameterError, ValueError, FileNotFoundError) as exc:
                rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
                return CONFIG_ERROR
        if events_executor:
            # EventsExecutor.spin() does not return on SIGINT/SIGTERM (rclpy 7.1); spinning in
            # short slices lets the shutdown that rclpy's signal handler triggers end the loop.
            executor = EventsExecutor()
            for node in nodes:
                executor.add_node(node)
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        elif len(nodes) == 1:
            rclpy.spin(nodes[0])
        else:
            executor = rclpy.executors.SingleThreadedExecutor()
            for node in nodes:
                executor.add_node(node)
            executor.spin()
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
