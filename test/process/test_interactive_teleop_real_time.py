"""The operator at the keyboard, in real time: interactive teleop through a pseudo-terminal.

``tactile-arm launch ur5e_taclink`` (driver, cameras, estimator, controller at real-time factor
1.0, system-clock stamps, no /clock) and ``teleop mode:=interactive`` in a terminal of its own,
as a user runs them. The test types the keys: ``d`` jogs joint 1 toward the force gauge at the
jog speed; the soft TacLink touches the gauge, the cameras see it, the estimate crosses eps_c and
the controller backs off (reactive); the teleop's status line shows the contact force while the
operator still holds the key's command. The keys are read without blocking (the teleop process
polls its terminal; the control loop lives in the controller), so the loop keeps its rate while
the operator types.
"""

import os
import pty
import re
import select
import struct
import subprocess
import time

import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from conftest import tactile_arm_cmd
from ros_probe import GraphProbe
from tactile_arm.ros import raw_inputs
from tactile_arm.ros.qos import LATCHED, SENSOR

pytestmark = pytest.mark.process
UP = 60.0
FORCE = re.compile(r'\|F\|\s+([0-9.]+) N \| controller: (\w+)')


def test_keys_jog_into_the_gauge_the_controller_backs_off_and_the_status_shows_the_force(procs):
    graph = procs.start(tactile_arm_cmd() + ['launch', 'ur5e_taclink', '--color', 'never'],
                        name='graph')
    master, slave = pty.openpty()
    teleop = subprocess.Popen(tactile_arm_cmd() + ['run', 'teleop', '--ros-args', '-p',
                                                   'mode:=interactive', '-p',
                                                   'status_rate_hz:=10.0'],
                              stdin=slave, stdout=slave, stderr=slave, env=procs.env,
                              start_new_session=True)
    os.close(slave)
    procs.procs.append(teleop)        # stopped at teardown like the others
    screen = bytearray()

    def drain() -> str:
        try:
            while select.select([master], [], [], 0.0)[0]:
                screen.extend(os.read(master, 4096))
        except OSError:
            pass
        return screen.decode(errors='replace')

    try:
        with GraphProbe() as probe:
            # light on the 2 cores: the 500 Hz streams serialized, a few fields read
            modes, gauge, states = [], [0.0], []
            gauge_samples = [0]
            reader = raw_inputs.JointStateReader()

            def on_gauge(data: bytes) -> None:
                fx, fy, fz = struct.unpack_from('<3d', data, len(data) - 48)
                gauge[0] = max(gauge[0], (fx * fx + fy * fy + fz * fz) ** 0.5)
                gauge_samples[0] += 1

            def on_state(data: bytes) -> None:
                f = reader.read(data)
                states.append((f.sec + 1e-9 * f.nanosec, f.position[0], f.velocity[0]))
                del states[:-50]
            probe.node.create_subscription(String, '/admittance_controller/mode',
                                           lambda m: modes.append(m.data), LATCHED)
            probe.node.create_subscription(WrenchStamped, '/ground_truth/gauge_wrench',
                                           on_gauge, SENSOR, raw=True)
            probe.node.create_subscription(JointState, '/joint_states', on_state, SENSOR,
                                           raw=True)

            def shown(pattern: str):
                return lambda: pattern in drain()
            # every node up: the operator's commands pass, the estimate flows, the teleop
            # receives it (its status line shows a force) and this probe the gauge and the
            # joint states (best-effort readers miss what comes before they match, and
            # discovery takes seconds under load)

            def ready() -> bool:
                text = drain()
                return bool(modes and modes[-1] == 'pass_through' and gauge_samples[0]
                            and states
                            and 'controller: pass_through' in text
                            and FORCE.search(text) is not None)
            assert probe.spin_until(ready, UP), \
                (modes, drain()[-2000:], procs.log(graph)[-3000:])
            os.write(master, b'd')            # jog joint 1 toward the gauge (+0.2 rad/s)
            assert probe.spin_until(lambda: 'reactive' in modes, 30.0), \
                (modes, drain()[-2000:], procs.log(graph)[-3000:])
            # the controller backs off: joint 1 turns negative while the key still says +0.2
            assert probe.spin_until(lambda: states and states[-1][2] < -0.02, 10.0), states[-5:]
            assert probe.spin_until(shown('controller: reactive'), 10.0), drain()[-2000:]
            forces = [float(f) for f, mode in FORCE.findall(drain()) if mode == 'reactive']
            assert forces and max(forces) > 0.05, drain()[-2000:]   # the force is shown
            assert 0.2 < gauge[0] < 5.0, gauge[0]       # touched, and let go of early
            # real time: the stamps follow the system clock (no /clock: a wall-clock driver)
            assert abs(states[-1][0] - time.time()) < 1.0, states[-1][0]
            # (the fail-safe trips and the loop's latency at 1.0x are figures of `tactile-arm
            # bench graph` and `bench demo`, not a timed assertion here)
            os.write(master, b' ')
            os.write(master, b'q')
            end = time.monotonic() + 20.0
            while teleop.poll() is None and time.monotonic() < end:
                probe.spin_for(0.05)
                drain()
            assert teleop.returncode == 0, drain()[-2000:]
    finally:
        os.close(master)
    assert graph.poll() is None, procs.log(graph)[-3000:]
