"""scene: the arm's scene for RViz and Foxglove (issue 12), a thin adapter over
``tactile_arm.viz.scene.SceneModel``.

- in (each read newest-only, at ``rate_hz``): ``/joint_states`` (the arm's pose),
  ``/sim/taclink/nodes`` (the driver's skin nodes, link frame), ``/contact/wrench`` +
  ``/contact/point`` (the estimate), ``/ground_truth/contact_wrench`` + ``contact_point`` and
  ``/ground_truth/gauge_wrench``;
- out: ``/scene/markers`` (visualization_msgs/MarkerArray, frame ``world``, at ``rate_hz``):
  namespace ``links`` (the MJCF's geoms), ``taclink_skin`` (the nodes, white at rest to red at 10 mm
  inward), ``contact_estimate`` (orange arrow ending at the estimated point), ``contact_truth``
  (green), ``gauge`` (blue, at the gauge); ``/robot_description`` (std_msgs/String, the MJCF
  text, kept for late joiners); ``/diagnostics``.
"""

import sys
from typing import Dict, Optional

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PointStamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from tactile_arm.resources import model_path
from tactile_arm.ros import diagnostics as diag
from tactile_arm.ros.conversions import JointIndex, read_point_cloud
from tactile_arm.ros.node_main import run_node
from tactile_arm.ros.parameters import declare
from tactile_arm.ros.polled import PolledSubscription
from tactile_arm.ros.qos import DIAGNOSTICS, LATCHED, PUBLISHED_STREAM, SENSOR
from tactile_arm.viz.node_config import scene_model_and_joints, SCENE_PARAMS
from tactile_arm.viz.scene import (ESTIMATE_RGBA, force_arrow, GAUGE_RGBA, MarkerSpec,
                                   SceneModel, TRUTH_RGBA)

INPUTS = {
    'joint_states': (JointState, '/joint_states'),
    'skin': (PointCloud2, '/sim/taclink/nodes'),
    'wrench': (WrenchStamped, '/contact/wrench'),
    'point': (PointStamped, '/contact/point'),
    'truth_wrench': (WrenchStamped, '/ground_truth/contact_wrench'),
    'truth_point': (PointStamped, '/ground_truth/contact_point'),
    'gauge': (WrenchStamped, '/ground_truth/gauge_wrench'),
}


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def to_marker(spec: MarkerSpec, stamp) -> Marker:
    m = Marker()
    m.header.frame_id = 'world'
    m.header.stamp = stamp
    m.ns, m.id, m.type = spec.ns, spec.id, spec.type
    if spec.delete:
        m.action = Marker.DELETE
        return m
    m.action = Marker.ADD
    p, q = m.pose.position, m.pose.orientation
    p.x, p.y, p.z = (float(v) for v in spec.position)
    q.w, q.x, q.y, q.z = (float(v) for v in spec.orientation)
    m.scale.x, m.scale.y, m.scale.z = (float(v) for v in spec.scale)
    m.color = ColorRGBA(r=float(spec.rgba[0]), g=float(spec.rgba[1]), b=float(spec.rgba[2]),
                        a=float(spec.rgba[3]))
    if spec.points is not None:
        m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in spec.points]
    if spec.colors is not None:
        m.colors = [ColorRGBA(r=float(c[0]), g=float(c[1]), b=float(c[2]), a=float(c[3]))
                    for c in spec.colors]
    return m


class Scene(Node):
    """Joint states, skin nodes and forces -> /scene/markers; the MJCF on /robot_description."""

    def __init__(self, **node_options) -> None:
        super().__init__('scene', **node_options)
        self.params = declare(self, SCENE_PARAMS)
        p = self.params
        model, joints = scene_model_and_joints(p)            # ValueError: refused
        self.model_name = model
        self.scene = SceneModel(model_path(model), joints)
        self._index = JointIndex(self.scene.joints)
        self.counts = diag.Counts()
        self.reject = diag.Refusals(self.get_logger(), self.counts, diag.WARN_PERIOD_S)
        # the newest message of each input is all a view needs: a depth of 1 lets DDS drop
        # the rest (the 500 Hz streams would be taken 50 at a time at 10 Hz)
        newest = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                            reliability=SENSOR.reliability)
        self.inputs = {key: PolledSubscription(self, t, topic, newest, key)
                       for key, (t, topic) in INPUTS.items()}
        self.latest: Dict[str, object] = {}
        self.markers_pub = self.create_publisher(MarkerArray, '/scene/markers', PUBLISHED_STREAM)
        self.description_pub = self.create_publisher(String, '/robot_description', LATCHED)
        self.description_pub.publish(String(data=self.scene.mjcf_text))
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.published = 0
        self._static_sent = False
        self.timer = self.create_timer(1.0 / p['rate_hz'], self.publish_scene, clock=steady)
        self.diag_timer = self.create_timer(p['diagnostics_period_s'], self.publish_diagnostics,
                                            clock=steady)
        self.get_logger().info(f'scene of {model}: {len(self.scene.geom_markers())} geoms, '
                               f'/scene/markers at {p["rate_hz"]:g} Hz, /robot_description')

    def _take(self, key: str) -> Optional[object]:
        """The newest message of an input (decoded), or the one kept from before."""
        waiting = self.inputs[key].take()
        if waiting:
            try:
                self.latest[key] = deserialize_message(waiting[-1], INPUTS[key][0])
            except Exception:         # noqa: BLE001 (a malformed message is refused)
                self.reject(f'{key}_malformed', f'{INPUTS[key][1]} refused: malformed')
        return self.latest.get(key)

    def publish_scene(self) -> None:
        state = self._take('joint_states')
        if state is None:
            return
        index = self._index(state.name)
        if index is None or len(state.position) != len(state.name):
            self.reject('joint_states_refused', '/joint_states refused: it lacks some of '
                        f'{", ".join(self.scene.joints)} or a position')
            return
        q = np.asarray(state.position, dtype=float)[index]
        if not np.all(np.isfinite(q)):
            self.reject('joint_states_non_finite', '/joint_states with NaN refused')
            return
        self.scene.set_positions(q)
        specs = self.scene.geom_markers()
        skin = self._take('skin')
        if skin is not None:
            try:
                names, data = read_point_cloud(skin)
                columns = {n: i for i, n in enumerate(names)}
                nodes = data[:, [columns['x'], columns['y'], columns['z']]]
                shift = data[:, [columns['dx'], columns['dy'], columns['dz']]]
                radial = -nodes[:, :2] / np.maximum(
                    np.linalg.norm(nodes[:, :2], axis=1, keepdims=True), 1e-9)
                depth = np.einsum('ij,ij->i', shift[:, :2], radial)       # inward positive
                marker = self.scene.skin_marker(nodes, depth)
                if marker is not None:
                    specs.append(marker)
            except (KeyError, ValueError) as exc:
                self.reject('skin_refused', f'/sim/taclink/nodes refused: {exc}')
        scale = self.params['force_scale_m_per_N']
        for ns, wrench_key, point_key, rgba in (
                ('contact_estimate', 'wrench', 'point', ESTIMATE_RGBA),
                ('contact_truth', 'truth_wrench', 'truth_point', TRUTH_RGBA)):
            wrench, point = self._take(wrench_key), self._take(point_key)
            specs.append(force_arrow(ns, None if wrench is None else _vec(wrench.wrench.force),
                                     None if point is None else _vec(point.point), rgba, scale))
        gauge = self._take('gauge')
        where = self.scene.gauge_position()
        if where is not None:
            # the force on the gauge, drawn ending at its pad: what the arm pushes it with
            specs.append(force_arrow('gauge', None if gauge is None else
                                     _vec(gauge.wrench.force), where, GAUGE_RGBA, scale))
        self.markers_pub.publish(MarkerArray(markers=[to_marker(s, state.header.stamp)
                                                      for s in specs]))
        self.published += 1

    def publish_diagnostics(self) -> None:
        level = diag.OK if self.published else diag.WARN
        message = 'ok' if self.published else 'no /joint_states yet: nothing drawn'
        values = {'markers_published': self.published, 'model': self.model_name}
        values.update(self.counts)
        now = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag.array(now, [diag.status('scene: markers', level, message,
                                                           values)]))

    def destroy_node(self) -> None:
        for sub in self.inputs.values():
            sub.destroy()
        super().destroy_node()


def main(args=None) -> None:
    sys.exit(run_node(Scene, 'scene', args, events_executor=True))


if __name__ == '__main__':
    main()
