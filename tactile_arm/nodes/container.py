"""container: several of the package's nodes in one process, on one executor (an option).

``container --node taclink_camera --ros-args ... --node force_estimator --ros-args ...``
builds each node with its own command-line arguments (``cli_args``: its name, parameter files,
``-p`` overrides and remaps apply to it alone) and spins them all on one EventsExecutor, as
ros2/examples' ``executors/composed.py`` does. rclpy has no component container like C++'s;
this is the same idea for Python nodes: one process, one DDS participant, so the messages
between the composed nodes are delivered inside the process (no shared-memory transport, no
extra DDS threads), and the 2-core machine carries fewer processes
(``tactile-arm launch <scenario> --compose``; docs/architecture.md, "Real time").

A node that cannot start (a refused parameter) stops the container with exit code 2, as the
node alone would.
"""

import importlib
import sys
from typing import Callable, List, Sequence, Tuple

from tactile_arm.ros.node_main import CONFIG_ERROR, run_nodes
from tactile_arm.ros.parameters import (
    check_params_files, load_params_file, ParameterError, params_files)

NODE_CLASSES = {
    'arm_driver': 'tactile_arm.nodes.arm_driver:ArmDriver',
    'taxel_skin': 'tactile_arm.nodes.taxel_skin:TaxelSkin',
    'torque_sensors': 'tactile_arm.nodes.torque_sensors:TorqueSensors',
    'force_estimator': 'tactile_arm.nodes.force_estimator:ForceEstimator',
    'taclink_camera': 'tactile_arm.nodes.taclink_camera:TacLinkCamera',
    'admittance_controller': 'tactile_arm.nodes.admittance_controller:AdmittanceController',
    'teleop': 'tactile_arm.nodes.teleop:Teleop',
    'scene': 'tactile_arm.nodes.scene:Scene',
    'viewer': 'tactile_arm.nodes.viewer:Viewer',
}


def parse_groups(argv: Sequence[str]) -> List[Tuple[str, List[str]]]:
    """``--node NAME ARGS... --node NAME ARGS...`` -> [(NAME, ARGS)]; ValueError with the
    reason for anything else."""
    groups: List[Tuple[str, List[str]]] = []
    args = list(argv)
    if not args or args[0] != '--node':
        raise ValueError('usage: container --node EXECUTABLE [--ros-args ...] '
                         '[--node EXECUTABLE [--ros-args ...] ...]')
    for token in args:
        if token == '--node':
            groups.append(('', []))
        elif not groups[-1][0]:
            if token not in NODE_CLASSES:
                raise ValueError(f'no node {token!r}; known: {", ".join(sorted(NODE_CLASSES))}')
            groups[-1] = (token, [])
        else:
            groups[-1][1].append(token)
    if not groups[-1][0]:
        raise ValueError('--node needs an executable name')
    return groups


def node_factory(executable: str, cli_args: List[str]) -> Callable:
    module, _, cls = NODE_CLASSES[executable].partition(':')

    def build():
        node_class = getattr(importlib.import_module(module), cls)
        files = params_files([executable] + cli_args)
        for path in files:
            load_params_file(path)          # ParameterError: one line, exit 2
        node = node_class(cli_args=cli_args)
        try:
            check_params_files(files, [node.get_fully_qualified_name()])
        except ParameterError:
            node.destroy_node()
            raise
        return node
    return build


def main(args=None) -> None:
    argv = list(sys.argv[1:] if args is None else args)
    try:
        groups = parse_groups(argv)
    except ValueError as exc:
        print(f'container: {exc}', file=sys.stderr)
        sys.exit(CONFIG_ERROR)
    names = '+'.join(name for name, _ in groups)
    sys.exit(run_nodes([node_factory(name, cli) for name, cli in groups], f'container({names})',
                       [sys.argv[0]], events_executor=True))


if __name__ == '__main__':
    main()
