"""The entry points of the node executables (``lib/tactile_arm/<node>``, ``ros2 run``).

Each installs the process's stop request before it imports its node module, and with it rclpy,
MuJoCo and the message packages. A Ctrl-C or SIGTERM that comes while the process is still
importing ends it with exit code 0 and no traceback, as one that comes while it spins does.
"""

import importlib
from typing import Callable

from tactile_arm.stopping import PROCESS_STOP

NODE_MODULES = {
    'arm_driver': 'tactile_arm.nodes.arm_driver',
    'taxel_skin': 'tactile_arm.nodes.taxel_skin',
    'torque_sensors': 'tactile_arm.nodes.torque_sensors',
    'force_estimator': 'tactile_arm.nodes.force_estimator',
    'taclink_camera': 'tactile_arm.nodes.taclink_camera',
    'admittance_controller': 'tactile_arm.nodes.admittance_controller',
    'teleop': 'tactile_arm.nodes.teleop',
    'scene': 'tactile_arm.nodes.scene',
    'viewer': 'tactile_arm.nodes.viewer',
    'container': 'tactile_arm.nodes.container',   # several nodes in one process
}


def _entry(module: str) -> Callable[[], int]:
    def main() -> int:
        PROCESS_STOP.install()
        try:
            node_main = importlib.import_module(module).main
        except KeyboardInterrupt:       # a second stop signal while still importing
            return 0
        if PROCESS_STOP.requested:      # stopped before it started: nothing to clean up
            return 0
        return node_main()
    main.__name__ = main.__qualname__ = module.rsplit('.', 1)[1]
    main.__doc__ = f'Run {module}.main with the stop request installed first.'
    return main


arm_driver = _entry(NODE_MODULES['arm_driver'])
taxel_skin = _entry(NODE_MODULES['taxel_skin'])
torque_sensors = _entry(NODE_MODULES['torque_sensors'])
force_estimator = _entry(NODE_MODULES['force_estimator'])
taclink_camera = _entry(NODE_MODULES['taclink_camera'])
admittance_controller = _entry(NODE_MODULES['admittance_controller'])
teleop = _entry(NODE_MODULES['teleop'])
scene = _entry(NODE_MODULES['scene'])
viewer = _entry(NODE_MODULES['viewer'])
container = _entry(NODE_MODULES['container'])
