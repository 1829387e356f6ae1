"""A probe run inside a network namespace (``ip netns exec NS python netns_probe.py SECONDS``).

It prints one JSON line per event with the system clock's time of its arrival (the namespaces
share the machine's clock, so the test compares these times with its own): joint 1's position
and velocity from /joint_states and the controller's commanded joint-1 velocity when they
change, each with its stamp (the driver stamps from the system clock), the controller's mode,
and each /teleop/joint_velocity that reached this side.
"""

import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node('netns_probe')
    # reliable: a best-effort reader on a loaded machine lost the first zero command, and the
    # next report of an unchanged value came 50 messages (100 ms) later, a figure of the probe
    # depth 10000 (20 s at 500 Hz): on a loaded machine the probe lagged more than the 2 s
    # of a depth of 1000, and the oldest samples (the zero commands of the cut) were replaced
    stream = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

    def emit(kind, **values):
        print(json.dumps({'kind': kind, 't': time.time(), **values}), flush=True)

    def stamp(m) -> float:
        return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec

    # The 500 Hz streams: a line when joint 1's value changes (or every 50th message), so
    # that the probe keeps up on a loaded machine; the stamps carry the times that count.
    last = {}

    def changed(kind: str, value: float, tolerance: float) -> bool:
        before, n = last.get(kind, (None, 0))
        report = before is None or abs(value - before) > tolerance or n >= 49
        last[kind] = (value if report else before, 0 if report else n + 1)
        return report

    def on_state(m) -> None:
        if changed('state', m.velocity[0], 5e-4):
            emit('state', stamp=stamp(m), q1=m.position[0], qd1=m.velocity[0])

    def on_command(m) -> None:
        if changed('command', m.velocity[0], 1e-9):
            emit('command', stamp=stamp(m), qd1=m.velocity[0])

    node.create_subscription(JointState, '/joint_states', on_state, stream)
    node.create_subscription(JointState, '/admittance_controller/commanded_velocity',
                             on_command, stream)
    node.create_subscription(String, '/admittance_controller/mode',
                             lambda m: emit('mode', mode=m.data), latched)
    node.create_subscription(Float64MultiArray, '/teleop/joint_velocity',
                             lambda m: emit('operator', qd1=m.data[0]), stream)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
