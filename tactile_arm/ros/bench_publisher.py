"""Load generator of ``tactile-arm bench bag``: the recording load of the issue, as a process.

``python -m tactile_arm.ros.bench_publisher --duration S --json FILE`` publishes 1 kHz
sensor_msgs/JointState on /joint_states (position, velocity, effort) and /joint_torques (effort)
and two 100 Hz 320x240 mono8 sensor_msgs/Image streams (/taclink/cam0/image_raw,
/taclink/cam1/image_raw: bright markers on a dark barrel, moving a little, with sensor noise,
so that compression sees a realistic image) and, unless ``--no-graph-topics``, every other topic
of the ur5e_taclink graph at its rate and with its message size (GRAPH_TOPICS: /clock, the
ground truth, the operator's and the controller's commands, camera_info, the skin node cloud,
the estimates, /diagnostics) with the publisher QoS of the graph: STREAM with
one second of history at each stream's rate (``qos.for_rate``: 1000 for the joint streams, 100
for the images; ``--depth`` sets one depth for all instead). It waits until
every topic has a subscriber, prints ``START``, publishes on a 1 ms schedule (late ticks are
published at once, up to MAX_CATCH_UP_TICKS of them; beyond that they are dropped as the arm
driver drops steps), prints ``END`` and writes the counts of what it published per topic.
"""

import argparse
import json
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, JointState

from tactile_arm.ros.conversions import to_time
from tactile_arm.ros.qos import for_rate, STREAM

JOINTS = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
          'wrist_2_joint', 'wrist_3_joint')
WIDTH, HEIGHT = 320, 240
JOINT_PERIOD_TICKS = 1        # 1 kHz on a 1 ms tick
IMAGE_PERIOD_TICKS = 10       # 100 Hz
FRAMES = 25                   # distinct camera frames, cycled
# Like the arm driver's MAX_CATCH_UP_STEPS: after a stall at most this many late ticks are
# published at once (a longer burst overruns a publisher's keep-last queue of 100 and loses
# messages before any subscriber sees them); the rest are dropped and counted.
MAX_CATCH_UP_TICKS = 50
N_SKIN_NODES = 384            # /sim/taclink/nodes: x, y, z, dx, dy, dz float32 per node


def _graph_messages():
    """(topic, message, period in ticks) of the rest of the ur5e_taclink graph."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PointStamped, WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CameraInfo, PointCloud2, PointField
    from std_msgs.msg import Float64, Float64MultiArray

    def cloud(columns: int, rows: int, frame: str) -> PointCloud2:
        names = ('x', 'y', 'z', 'dx', 'dy', 'dz', 'depth')[:columns]
        msg = PointCloud2(height=1, width=rows, is_bigendian=False, point_step=4 * columns,
                          row_step=4 * columns * rows, is_dense=True)
        msg.fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                      for i, n in enumerate(names)]
        msg.header.frame_id = frame
        msg.data = np.random.default_rng(1).normal(0.0, 0.05, columns * rows) \
            .astype(np.float32).tobytes()
        return msg

    six = Float64MultiArray(data=[0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
    commanded = JointState(name=list(JOINTS), velocity=[0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
                           effort=[0.0] * 6)
    info = CameraInfo(height=HEIGHT, width=WIDTH, distortion_model='equidistant',
                      d=[0.01, -0.002, 0.0, 0.0], k=[100.0, 0, 160, 0, 100.0, 120, 0, 0, 1])
    diag = DiagnosticArray(status=[DiagnosticStatus(
        name=f'node {i}', message='ok', values=[KeyValue(key=f'k{j}', value='1.0')
                                                for j in range(8)]) for i in range(5)])
    wrench = WrenchStamped()
    wrench.header.frame_id = 'world'
    return [('/clock', Clock(), 1),
            ('/ground_truth/gauge_wrench', wrench, 2),
            ('/ground_truth/contact_wrench', WrenchStamped(), 2),
            ('/ground_truth/contact_point', PointStamped(), 2),
            ('/teleop/joint_velocity', six, 2),
            ('/joint_velocity_controller/commands', six, 2),
            ('/admittance_controller/commanded_velocity', commanded, 2),
            ('/taclink/cam0/camera_info', info, IMAGE_PERIOD_TICKS),
            ('/taclink/cam1/camera_info', info, IMAGE_PERIOD_TICKS),
            ('/sim/taclink/nodes', cloud(6, N_SKIN_NODES, 'taclink'), IMAGE_PERIOD_TICKS),
            ('/contact/wrench', WrenchStamped(), IMAGE_PERIOD_TICKS),
            ('/contact/point', PointStamped(), IMAGE_PERIOD_TICKS),
            ('/contact/taclink/contacts', cloud(7, 2, 'world'), IMAGE_PERIOD_TICKS),
            ('/contact/taclink/depth', Float64(data=0.004), IMAGE_PERIOD_TICKS),
            ('/diagnostics', diag, 1000)]


GRAPH_TOPICS = ('/clock', '/ground_truth/gauge_wrench', '/ground_truth/contact_wrench',
                '/ground_truth/contact_point', '/teleop/joint_velocity',
                '/joint_velocity_controller/commands',
                '/admittance_controller/commanded_velocity', '/taclink/cam0/camera_info',
                '/taclink/cam1/camera_info', '/sim/taclink/nodes', '/contact/wrench',
                '/contact/point', '/contact/taclink/contacts', '/contact/taclink/depth',
                '/diagnostics')


def marker_frames(count: int, seed: int) -> List[bytes]:
    """Mono8 frames: a grid of bright blurred dots on a dark background, drifting, noisy."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float32)
    centres = np.stack(np.meshgrid(np.linspace(20, WIDTH - 20, 12),
                                   np.linspace(20, HEIGHT - 20, 9)), -1).reshape(-1, 2)
    frames = []
    for k in range(count):
        image = np.full((HEIGHT, WIDTH), 30.0, np.float32)
        shift = 3.0 * np.sin(2 * np.pi * k / count)
        for cx, cy in centres:
            image += 180.0 * np.exp(-((xx - cx - shift) ** 2 + (yy - cy) ** 2) / 18.0)
        image += rng.normal(0.0, 2.0, image.shape)
        frames.append(np.clip(image, 0, 255).astype(np.uint8).tobytes())
    return frames


class BenchPublisher:
    """The publishers and the messages; ``tick(k)`` publishes what is due at tick k."""

    def __init__(self, node, depth: Optional[int] = None, graph_topics: bool = True) -> None:
        self.node = node
        if depth is None:                                       # the graph's publishers
            joint_qos = for_rate(STREAM, 1000.0 / JOINT_PERIOD_TICKS)
            image_qos = for_rate(STREAM, 1000.0 / IMAGE_PERIOD_TICKS)
        else:
            joint_qos = image_qos = QoSProfile(history=STREAM.history, depth=depth,
                                               reliability=STREAM.reliability,
                                               durability=STREAM.durability)
        self.joint_pub = node.create_publisher(JointState, '/joint_states', joint_qos)
        self.torque_pub = node.create_publisher(JointState, '/joint_torques', joint_qos)
        self.image_pubs = [node.create_publisher(Image, f'/taclink/cam{i}/image_raw', image_qos)
                           for i in range(2)]
        self.extra = []               # (publisher, message, period ticks)
        for topic, message, period in (_graph_messages() if graph_topics else []):
            qos = for_rate(STREAM, 1000.0 / period) if depth is None else image_qos
            self.extra.append((node.create_publisher(type(message), topic, qos), message,
                               period))
        self.frames = [marker_frames(FRAMES, seed) for seed in range(2)]
        self.counts: Dict[str, int] = {p.topic_name: 0 for p in self.publishers}
        self.bytes: Dict[str, int] = dict.fromkeys(self.counts, 0)
        self.sizes: Dict[str, int] = {}
        self.joint = JointState(name=list(JOINTS))
        self.torque = JointState(name=list(JOINTS))
        self.images = [Image(height=HEIGHT, width=WIDTH, encoding='mono8', is_bigendian=0,
                             step=WIDTH) for _ in range(2)]
        for i, image in enumerate(self.images):
            image.header.frame_id = f'taclink_cam{i}_optical'

    @property
    def publishers(self) -> Sequence:
        return [self.joint_pub, self.torque_pub] + self.image_pubs + [e[0] for e in self.extra]

    def all_matched(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self.publishers)

    def _publish(self, publisher, message) -> None:
        publisher.publish(message)
        topic = publisher.topic_name
        self.counts[topic] += 1
        if topic not in self.sizes:   # CDR size, the same for every message of a topic
            self.sizes[topic] = len(serialize_message(message))
        self.bytes[topic] += self.sizes[topic]

    def tick(self, k: int) -> None:
        stamp = to_time(k * 1e-3)
        t = k * 1e-3
        q = [0.2 * np.sin(0.5 * t + j) for j in range(len(JOINTS))]
        if k % JOINT_PERIOD_TICKS == 0:
            self.joint.header.stamp = stamp
            self.joint.position = q
            self.joint.velocity = [0.1 * np.cos(0.5 * t + j) for j in range(len(JOINTS))]
            self.joint.effort = [1.0 + 0.1 * v for v in q]
            self._publish(self.joint_pub, self.joint)
            self.torque.header.stamp = stamp
            self.torque.effort = [2.0 * v for v in q]
            self._publish(self.torque_pub, self.torque)
        if k % IMAGE_PERIOD_TICKS == 0:
            frame = (k // IMAGE_PERIOD_TICKS) % FRAMES
            for i, (publisher, image) in enumerate(zip(self.image_pubs, self.images)):
                image.header.stamp = stamp
                image.data = self.frames[i][frame]
                self._publish(publisher, image)
        for publisher, message, period in self.extra:
            if k % period == 0:
                if hasattr(message, 'header'):
                    message.header.stamp = stamp
                elif hasattr(message, 'clock'):
                    message.clock = stamp
                self._publish(publisher, message)


def run(duration: float, wait: float, json_path: str, depth: Optional[int] = None,
        graph_topics: bool = True) -> int:
    rclpy.init()
    node = rclpy.create_node('bench_publisher', start_parameter_services=False)
    bench = BenchPublisher(node, depth, graph_topics)
    try:
        end = time.monotonic() + wait
        while not bench.all_matched():
            if time.monotonic() > end:
                print('NOMATCH: no subscriber on every topic', flush=True)
                return 1
            time.sleep(0.05)
        time.sleep(0.5)   # the subscriber side of the match settles
        ticks = int(round(duration * 1000))
        print(f'START {ticks} ticks', flush=True)
        start = time.monotonic()
        max_lateness = 0.0
        skipped = 0
        k = 0
        while k < ticks:
            due = start + k * 1e-3
            now = time.monotonic()
            if due > now:
                time.sleep(due - now)
            else:
                max_lateness = max(max_lateness, now - due)
                behind = int((now - due) * 1000)
                if behind > MAX_CATCH_UP_TICKS:   # a stall: drop ticks, as the driver does
                    jump = min(behind - MAX_CATCH_UP_TICKS, ticks - k)
                    skipped += jump
                    k += jump
                    continue
            bench.tick(k)
            k += 1
        print(f'END {time.monotonic() - start:.3f} s', flush=True)
        for publisher in bench.publishers:
            publisher.wait_for_all_acked(Duration(seconds=10))
        with open(json_path, 'w') as stream:
            json.dump({'counts': bench.counts, 'bytes': bench.bytes,
                       'max_lateness_ms': max_lateness * 1e3, 'skipped_ticks': skipped},
                      stream, indent=2)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=60.0, help='publishing time (s)')
    parser.add_argument('--wait', type=float, default=60.0,
                        help='at most this long to wait for subscribers (s)')
    parser.add_argument('--json', required=True, help='where to write the counts')
    parser.add_argument('--no-graph-topics', action='store_true',
                        help='only the joint and camera streams')
    parser.add_argument('--depth', type=int, default=None,
                        help='one publisher queue depth for all (default: the graph\'s, one '
                        'second of each stream)')
    args = parser.parse_args(argv)
    return run(args.duration, args.wait, args.json, args.depth, not args.no_graph_topics)


if __name__ == '__main__':
    sys.exit(main())
