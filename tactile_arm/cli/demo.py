"""tactile-arm demo: the arm driver as its own process, a commanded motion, what to look at.

The UR5e turns its base joint toward the force-gauge fixture, the soft TacLink meets it and
deforms; the demo prints the joint states, the real-time factor from /diagnostics, the gauge
force and the skin's deepest node displacement, then stops commanding (the driver holds zero
velocity once the command is stale).
"""

import math
import os
import signal
import subprocess
import sys
import time


def demo_main(args) -> int:
    import numpy as np
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState, PointCloud2
    from std_msgs.msg import Bool, Float64MultiArray

    from tactile_arm.cli.run import executable_path
    from tactile_arm.ros.conversions import read_point_cloud
    from tactile_arm.ros.qos import COMMAND, LATCHED, STREAM

    driver_cmd = [str(executable_path('arm_driver')), '--ros-args', '-p',
                  'scenario:=ur5e_taclink', '-p', 'link:=soft']
    print('$ ' + ' '.join(['tactile-arm run arm_driver'] + driver_cmd[1:]), flush=True)
    driver = subprocess.Popen(driver_cmd, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('tactile_arm_demo')
    latest = {}

    def keep(key):
        return lambda msg: latest.__setitem__(key, msg)

    node.create_subscription(JointState, '/joint_states', keep('joints'), STREAM)
    node.create_subscription(WrenchStamped, '/ground_truth/gauge_wrench', keep('gauge'), STREAM)
    node.create_subscription(PointCloud2, '/sim/taclink/nodes', keep('nodes'), STREAM)
    node.create_subscription(DiagnosticArray, '/diagnostics', keep('diag'), 10)
    node.create_subscription(Bool, '/arm_driver/protective_stop', keep('stop'), LATCHED)
    command = node.create_publisher(Float64MultiArray, '/joint_velocity_controller/commands',
                                    COMMAND)
    code = 0
    try:
        deadline = time.monotonic() + 30.0
        while 'joints' not in latest:
            rclpy.spin_once(node, timeout_sec=0.05)
            if driver.poll() is not None or time.monotonic() > deadline:
                print('demo: the arm driver did not come up', file=sys.stderr)
                return 1
        print(f'driver up: joints {", ".join(latest["joints"].name)}\n'
              f'commanding shoulder_pan_joint at {args.speed:.2f} rad/s toward the gauge for '
              f'{args.duration:.1f} s (500 Hz commands), then stopping the command stream\n')
        print(f'{"sim t [s]":>9} {"q1 [rad]":>9} {"qd1 [rad/s]":>11} {"gauge [N]":>9} '
              f'{"skin d_c [mm]":>13} {"RTF":>6}  protective stop')
        start = time.monotonic()
        next_cmd = start
        next_print = start
        stop_at = start + args.duration
        end = stop_at + 1.5
        while time.monotonic() < end:
            now = time.monotonic()
            if now >= next_cmd and now < stop_at:
                command.publish(Float64MultiArray(data=[args.speed, 0.0, 0.0, 0.0, 0.0, 0.0]))
                next_cmd += 0.002
            rclpy.spin_once(node, timeout_sec=0.001)
            if now >= next_print:
                next_print += 0.5
                print(_row(latest, np, read_point_cloud), flush=True)
            if driver.poll() is not None:
                print('demo: the arm driver exited', file=sys.stderr)
                return 1
        print('\nWhat you saw: the base joint followed the command with the velocity loop\'s '
              'lag; once the TacLink touched the gauge the skin nodes were pushed in '
              '(d_c = max |d_i|, Eq. 1-2 of the TacLink paper) and the gauge force rose; '
              'after the command stream stopped the driver held zero velocity. Next: '
              '`tactile-arm launch ur5e_taclink`, `tactile-arm topic echo /joint_states`.')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if driver.poll() is None:
            os.killpg(driver.pid, signal.SIGINT)
            try:
                driver.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(driver.pid, signal.SIGKILL)
                code = 1
    return code


def _row(latest, np, read_point_cloud) -> str:
    js = latest.get('joints')
    gauge = latest.get('gauge')
    nodes = latest.get('nodes')
    depth = math.nan
    if nodes is not None:
        _, cols = read_point_cloud(nodes)
        depth = float(np.linalg.norm(cols[:, 3:6], axis=1).max() * 1e3)
    force = math.nan
    if gauge is not None:
        f = gauge.wrench.force
        force = math.sqrt(f.x * f.x + f.y * f.y + f.z * f.z)
    rtf = 'n/a'
    diag = latest.get('diag')
    if diag is not None:
        for st in diag.status:
            for kv in st.values:
                if kv.key == 'real_time_factor':
                    rtf = f'{float(kv.value):.3f}'
    stop = latest.get('stop')
    t = js.header.stamp.sec + js.header.stamp.nanosec * 1e-9
    return (f'{t:9.3f} {js.position[0]:9.4f} {js.velocity[0]:11.4f} {force:9.3f} '
            f'{depth:13.2f} {rtf:>6}  {"LATCHED" if stop is not None and stop.data else "clear"}')
