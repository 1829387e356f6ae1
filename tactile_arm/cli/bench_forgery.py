"""tactile-arm bench forgery: a plausible forged contact estimate against the demo's graph.

The demo's trial (``launch ur5e_taclink teleop:=true``: the operator drives joint 1 into the
gauge at ``--speed``) ``--runs`` times as it is, then ``--runs`` times with a forger: another
process that, at the first touch (``/ground_truth/contact_point``), starts to publish
``/contact/wrench`` and ``/contact/point`` at 100 Hz beside the estimator, stamped with the
newest joint state, at the true contact point, with a force of ``--force`` N (under the
controller's 2 N bound) that pulls the skin outward, away from the TacLink's axis. The figures:
the gauge's peak and its force at the end of each run, the unforged runs' spread, and the
forger's detection delay: from the creation of its publishers to the controller's hold on two
publishers (the controller's log line, the system clock of both processes).
"""

import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from typing import Dict, List, Optional, Tuple

FORGER_NODE = 'forger'
HOLD_LINE = re.compile(r'\[(\d+\.\d+)\] \[admittance_controller\]: (\S+) has (\d+) publishers')


def register_bench(bsub) -> None:
    p = bsub.add_parser('forgery', help='a plausible forged estimate against the demo graph',
                        description=__doc__.split('\n\n')[1])
    p.add_argument('--runs', type=int, default=2, help='runs of each kind (default 2)')
    p.add_argument('--speed', type=float, default=0.2, help='rad/s: 0.1, 0.2, 0.3 or 0.4')
    p.add_argument('--force', type=float, default=1.9,
                   help='N of the forged force, outward (default 1.9: under the 2 N bound)')
    p.add_argument('--json', default='', help='write the figures to FILE')
    p.set_defaults(bench_main=bench_forgery)


def forge(force_n: float) -> None:
    """The forger, in its own process: waits for the first touch, then publishes a pull on the
    skin at the true contact point, stamped with the newest joint state, at 100 Hz; prints
    the system-clock time its publishers were made, as JSON, and runs until SIGTERM."""
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PointStamped, WrenchStamped
    from sensor_msgs.msg import JointState
    from tactile_arm.control.contact_model import ArmKinematics
    from tactile_arm.ros.qos import PUBLISHED_STREAM, SENSOR, STREAM

    rclpy.init()
    node = rclpy.create_node(FORGER_NODE)
    link = ArmKinematics.for_scenario('ur5e_taclink', 'soft', 'taclink')
    latest: Dict[str, object] = {}
    node.create_subscription(JointState, '/joint_states',
                             lambda m: latest.__setitem__('state', m), SENSOR)
    node.create_subscription(PointStamped, '/ground_truth/contact_point',
                             lambda m: latest.__setitem__('point', m), STREAM)
    pubs: List = []

    def touching() -> bool:
        p = latest.get('point')
        return p is not None and any((p.point.x, p.point.y, p.point.z))

    def tick() -> None:
        if 'state' not in latest or not touching():
            return
        if not pubs:
            pubs.append(node.create_publisher(WrenchStamped, '/contact/wrench',
                                              PUBLISHED_STREAM))
            pubs.append(node.create_publisher(PointStamped, '/contact/point', PUBLISHED_STREAM))
            print(json.dumps({'publishers_made': time.time()}), flush=True)
        state, p = latest['state'], latest['point']
        x = np.array([p.point.x, p.point.y, p.point.z])
        link.set_joint_positions(np.asarray(state.position[:6]))
        local = link.point_in_body(x)                     # the TacLink's axis is its z
        outward = np.array([local[0], local[1], 0.0])
        outward = link.point_position(outward) - link.point_position([0.0, 0.0, 0.0])
        force = force_n * outward / max(np.linalg.norm(outward), 1e-9)
        point = PointStamped()
        point.header.frame_id, point.header.stamp = 'world', state.header.stamp
        point.point = p.point
        wrench = WrenchStamped()
        wrench.header = point.header
        wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z = map(float, force)
        pubs[1].publish(point)
        pubs[0].publish(wrench)

    node.create_timer(0.01, tick)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    print('ready', flush=True)
    try:
        rclpy.spin(node)
    except Exception:   # noqa: BLE001: the shutdown that SIGTERM asks for ends the spin
        pass
    os._exit(0)


def hold_lines(launch_log: str) -> Tuple[Optional[float], List[str]]:
    """The controller's holds on two publishers of a ``/contact/`` topic: the log time of the
    first (the system clock, s) and every such line (a node discovered before its name is
    named again once the graph knows it); (None, []) if there was none."""
    lines = []
    first = None
    for line in launch_log.splitlines():
        match = HOLD_LINE.search(line)
        if match and match.group(2).startswith('/contact/') and int(match.group(3)) > 1:
            first = float(match.group(1)) if first is None else first
            lines.append(line)
    return first, lines


def forgery_trial(speed: float, force: Optional[float]) -> Dict[str, object]:
    """One demo trial at ``speed``, with the forger of ``force`` N (None: without)."""
    import numpy as np
    from tactile_arm.orchestration.graph_trial import GraphTrialConfig, run_graph_trial
    from tactile_arm.processes import child_env, stop_process_group
    forger = None
    if force is not None:
        forger = subprocess.Popen([sys.executable, '-m', 'tactile_arm.cli.bench_forgery',
                                   str(force)], stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, env=child_env(), text=True,
                                  start_new_session=True)
        if forger.stdout.readline().strip() != 'ready':     # its model loaded, subscribed
            raise RuntimeError(f'the forger did not start (exit {forger.wait()})')
    try:
        trial = run_graph_trial(GraphTrialConfig(speed=speed))
    finally:
        said = ''
        if forger is not None:
            stop_process_group(forger)
            said = forger.stdout.read()
    made = None
    for line in said.splitlines():
        if line.startswith('{'):
            made = json.loads(line)['publishers_made']
    f = np.asarray(trial.gauge_force, dtype=float)
    modes = [m for _, m in trial.modes]
    held_at, lines = hold_lines(trial.launch_log)
    return {'forged': force is not None, 'peak_N': float(f.max()) if f.size else math.nan,
            'final_N': float(f[-1]) if f.size else math.nan,
            'forger_published': made is not None,
            'hold_delay_ms': (1e3 * (held_at - made) if held_at is not None and made is not None
                              else None),
            'hold_lines': lines, 'held': 'refused' in modes, 'modes': sorted(set(modes))}


def bench_forgery(args) -> int:
    if args.runs < 1 or args.speed not in (0.1, 0.2, 0.3, 0.4) or not 0.0 < args.force:
        print('tactile-arm bench forgery: --runs >= 1, --speed 0.1-0.4, --force > 0',
              file=sys.stderr)
        return 2
    runs = []
    for force in (None, args.force):
        for k in range(args.runs):
            row = forgery_trial(args.speed, force)
            runs.append(row)
            delay = row['hold_delay_ms']
            print(f'{"forged" if force else "unforged"} run {k + 1}/{args.runs}: gauge peak '
                  f'{row["peak_N"]:.3f} N, at the end {row["final_N"]:.3f} N'
                  + (f', forger published: {row["forger_published"]}, held: {row["held"]}, '
                     f'hold {delay:.0f} ms after its publishers' if delay is not None else
                     (f', forger published: {row["forger_published"]}, held: '
                      f'{row["held"]}' if force else '')), flush=True)
    plain = [r['peak_N'] for r in runs if not r['forged']]
    forged = [r['peak_N'] for r in runs if r['forged']]
    print(f'\nunforged peak {min(plain):.3f}-{max(plain):.3f} N; forged peak '
          f'{min(forged):.3f}-{max(forged):.3f} N (forged at most the unforged maximum: '
          f'{max(forged) <= max(plain)})')
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump({'speed': args.speed, 'force_N': args.force, 'runs': runs}, fh, indent=2)
    return 0


if __name__ == '__main__':       # the forger's own process
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    forge(float(sys.argv[1]))
