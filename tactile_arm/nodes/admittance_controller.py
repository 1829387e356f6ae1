"""admittance_controller: collision reaction on the contact estimate (paper 001, Sec. III).

A thin adapter over :class:`tactile_arm.control.controller.CollisionController`: the operator's
command (``/teleop/joint_velocity``, qd_c) is passed through until a contact is detected, then
the strategy (``reactive``: the admittance of Eqs. 3-6; ``stop``: halt; ``none``) takes over.
The contact comes from ``/contact/wrench`` + ``/contact/point`` (world frame, force on the arm;
tau_c = J_c^T F_c with J_c from the MJCF, Eq. 4) or, with ``contact_source:=observer``, from the
tau-observer on the joint torques (the stiff link, Sec. IV-C).

Event-driven, as ros2_control's read-update-write loop: one command on
``/joint_velocity_controller/commands`` per ``joint_states_per_command`` joint states (each of
the driver's 500 Hz states by default), stamped by the state it answers; no timer and no
/clock (the stamps carry the time), the same in real time and in the driver's lockstep mode.
The 500 Hz streams are serialized in and out (``ros/raw_inputs.py``, ``ros/raw_outputs.py``).
A silent contact estimate while the arm moves trips the fail-safe: zero velocity and an ERROR
on ``/diagnostics`` until it resumes.

Sensing-to-command latency: at the first command after each new contact estimate, the node's
clock (the system clock; sim time with use_sim_time) minus the estimate's stamp (the camera
frame's or taxel frame's), reported on ``/diagnostics`` (p50, p99, max).

Outputs for the experiments: ``~/mode`` (std_msgs/String, latched, on change: pass_through,
reactive, stopped, refused, fail_safe, hold) and ``~/commanded_velocity`` (sensor_msgs/
JointState stamped with the joint state it answers: velocity = qd_d, effort = tau_c).
Service ``~/clear`` (std_srvs/Trigger) releases a latched reaction; it is refused (success
false, with the reason) while the contact is still there: f_c >= eps_c (or the tau-observer's
threshold).
"""

from collections import deque
import sys
import time
from typing import Any, Deque, Dict, Optional, Tuple

import numpy as np

from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy._rclpy_pybind11 import RCLError
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from tactile_arm.control.contact_model import ArmKinematics
from tactile_arm.control.controller import (
    CollisionController, ControllerStep, FAIL_SAFE, HOLD, WAITING)
from tactile_arm.control.node_config import (
    ADMITTANCE_CONTROLLER_PARAMS, check_controller_params, controller_config)
from tactile_arm.joints import JointIndex
from tactile_arm.ros import diagnostics as diag
from tactile_arm.ros import raw_inputs, raw_outputs
from tactile_arm.ros.conversions import to_time
from tactile_arm.ros.node_base import TactileNode
from tactile_arm.ros.node_main import run_node
from tactile_arm.ros.polled import PolledSubscription, take_waiting
from tactile_arm.ros.qos import COMMAND, for_rate, SENSOR, STATE_LOG, STREAM
from tactile_arm.sim.driver_config import CONTROL_RATE_HZ

COMMAND_TOPIC = '/joint_velocity_controller/commands'
HOLD_LOG_THROTTLE_S = 10.0
ENGAGED = ('reactive', 'stopped')
CONTACT_FRAMES = ('', 'world')
# refused contact estimates, counted (diagnostics key: without 'contact_')
ESTIMATE_REFUSALS = tuple(
    [f'contact_{r}' for r in ('non_finite', 'wrong_frame', 'stale', 'future', 'no_joint_state',
                              'implausible_force', 'pulls_on_skin', 'two_publishers')]
    + [f'contact_point_{r}' for r in ('non_finite', 'wrong_frame', 'stale', 'future',
                                      'no_joint_state', 'off_surface', 'two_publishers')])
LATENCY_SAMPLES = 100_000         # sensing-to-command latencies kept for the percentiles
STATES_WAITING_MAX = 100          # newer joint states looked at behind one (the SENSOR depth)
BEHIND_STATES = 5                 # more waiting than this (10 ms at 500 Hz): a stall, skip them
COMMAND_NOW = 1 << 30             # the next joint state gets a command
TWO_SOURCES_RESETS = 3            # state time jumping back this often in 1 s: two drivers
TORQUES_PER_STATE = 100           # /joint_torques taken at most at one joint state (its depth)


class AdmittanceController(TactileNode):
    """Operator command + contact estimate -> strategy -> joint velocity command."""

    def __init__(self, **node_options) -> None:
        super().__init__('admittance_controller', ADMITTANCE_CONTROLLER_PARAMS,
                         check=check_controller_params, **node_options)
        p = self.params
        self.kinematics = ArmKinematics.for_scenario(p['scenario'], p['link'], p['contact_body'])
        self.controller = CollisionController(controller_config(p), self.kinematics)
        self.joint_names = list(self.kinematics.joints)
        self._time_resets: Deque[float] = deque()     # wall times the state time jumped back
        self._two_sources_until = -1.0
        self._indices = JointIndex(self.joint_names)   # our joints in a message's names
        self._last_stamp = None
        self._since_command = COMMAND_NOW     # joint states since the last command
        self._last_command: Optional[bytes] = None
        self.command_msg = raw_outputs.Float64ArrayTemplate(len(self.joint_names))
        self.commanded_msg = raw_outputs.JointStateTemplate(self.joint_names,
                                                            arrays=('velocity', 'effort'))
        self._estimate_ns: Optional[int] = None     # stamp of an estimate not yet acted on
        self._joint_state_reader = raw_inputs.JointStateReader()
        self._joint_torque_reader = raw_inputs.JointStateReader()
        self.latencies_ms: Deque[float] = deque(maxlen=LATENCY_SAMPLES)
        self._last_step: Optional[ControllerStep] = None
        self._mode = ''
        self._engaged_since = float('nan')

        # one second of history at the nominal command rate, for a recorder (qos.for_rate)
        command_rate = CONTROL_RATE_HZ / p['joint_states_per_command']   # the driver's default
        self.command_pub = self.create_publisher(Float64MultiArray, COMMAND_TOPIC,
                                                 for_rate(COMMAND, command_rate))
        self.mode_pub = self.create_publisher(String, '~/mode', STATE_LOG)
        self.commanded_pub = self.create_publisher(JointState, '~/commanded_velocity',
                                                   for_rate(STREAM, command_rate))
        self.joint_state_sub = self.create_subscription(
            JointState, '/joint_states', self.joint_states_callback, SENSOR, raw=True)
        self.teleop_sub = self.create_subscription(
            Float64MultiArray, '/teleop/joint_velocity', self.teleop_callback, COMMAND)
        self.wrench_sub = self.create_subscription(
            WrenchStamped, '/contact/wrench', self.contact_wrench_callback, STREAM)
        self.point_sub = self.create_subscription(
            PointStamped, '/contact/point', self.contact_point_callback, STREAM)
        # read at each joint state, only for the tau-observer: no callback for each of the
        # 500 a second torque_sensors publishes (ros/polled.py)
        self.torque_poll = PolledSubscription(self, JointState, '/joint_torques', SENSOR,
                                              'joint_torques')
        self.clear_srv = self.create_service(Trigger, '~/clear', self.clear_callback)
        # the inputs the controller acts on, by their resolved topic (remaps applied): each
        # must have one publisher (input_publishers)
        self._topics = {sub: sub.topic_name for sub in (
            self.joint_state_sub, self.teleop_sub, self.wrench_sub, self.point_sub,
            self.torque_poll.subscription)}
        self._inputs = {topic: sub for sub, topic in self._topics.items()}
        self._input_counts: Dict[str, int] = {}
        self.start_diagnostics(self.publish_diagnostics)
        self.publish_mode(WAITING)
        self.get_logger().info(
            f'{p["strategy"]} strategy on {p["scenario"]} ({self.kinematics.model.nv} DoF '
            f'model, link {p["link"]}, J_c on body {p["contact_body"]}), contact from '
            f'{p["contact_source"]}, M={list(p["inertia"])}, C={list(p["damping"])}, '
            f'eps_c={p["eps_c"]:g} N')

    def destroy_node(self) -> None:
        self.torque_poll.destroy()
        super().destroy_node()

    # --- parameters --------------------------------------------------------------------------
    def parameters_changed(self, changed: Dict[str, Any]) -> None:
        if 'contact_source' in changed:
            self.torque_poll.take()     # what waited meanwhile is not a fresh reading
        if changed.keys() - {'joint_states_per_command'}:
            self.controller.configure(controller_config(self.params))
            self.get_logger().warn(f'parameters changed ({", ".join(sorted(changed))}): the '
                                   f'{self.params["strategy"]} strategy restarts')

    # --- inputs ------------------------------------------------------------------------------
    def joint_states_callback(self, buffer: bytes) -> None:
        # Behind by more than BEHIND_STATES (a stall of the machine): step on the newest state
        # waiting and pass over the older ones, counted (ros2_control's read takes the latest
        # state). A few waiting (a burst) are stepped in order, as the batch steps each.
        newer = take_waiting(self.joint_state_sub, STATES_WAITING_MAX)
        if len(newer) > BEHIND_STATES:
            self.counts['joint_states_passed_over'] += len(newer)
            self.joint_state(newer[-1], len(newer))
            return
        self.joint_state(buffer, 0)
        for waiting in newer:
            self.joint_state(waiting, 0)

    def joint_state(self, buffer: bytes, skipped: int) -> None:
        """One joint state (``skipped``: how many older ones were passed over before it)."""
        msg = self.read_or_reject(self._joint_state_reader.read, buffer,
                                  'joint_states_malformed', '/joint_states')
        if msg is None:
            return
        idx = self._indices(msg.name)
        n = len(msg.name)
        if idx is None or len(msg.position) != n or len(msg.velocity) != n:
            self.reject('joint_states_wrong_joints',
                        f'/joint_states refused: needs position and velocity of '
                        f'{", ".join(self.joint_names)}')
            return
        if not self.one_publisher(self.joint_state_sub, 'joint_states'):
            self.control_step((msg.sec, msg.nanosec))    # a zero command: nothing moves
            return
        stamp = (msg.sec, msg.nanosec)
        repeated = stamp == self._last_stamp
        self._last_stamp = stamp
        self.counts['joint_states'] += 1
        effort = msg.effort[idx] if len(msg.effort) == n else None
        if self.controller.config.observing:
            for torques in self.torque_poll.take(TORQUES_PER_STATE):
                self.joint_torques_callback(torques)
        reason = self.controller.joint_state(raw_inputs.seconds(msg.sec, msg.nanosec),
                                             msg.position[idx], msg.velocity[idx], effort)
        if reason == 'time_reset':
            self._since_command = COMMAND_NOW
            self.counts['joint_states_time_resets'] += 1
            if self._two_sources(time.monotonic()):
                self.reject('joint_states_two_sources', self.two_sources_message())
            else:
                self.get_logger().warn('joint state time went backwards (world reset?): the '
                                       'controller restarts')
        elif reason is not None:
            self.reject(f'joint_states_{reason}', f'/joint_states: {reason} refused')
        if repeated:
            # the lockstep driver announcing its state again: our command did not arrive
            if self._last_command is not None:
                self.command_pub.publish(self._last_command)
                return
        else:
            # the states passed over count toward joint_states_per_command
            self._since_command += 1 + skipped
            if self._since_command < self.params['joint_states_per_command']:
                return
            self._since_command = 0
        try:
            self.control_step(stamp)
        except RCLError:
            if self.context.ok():
                raise   # a shutdown (Ctrl-C) mid-callback invalidates the publishers: quiet

    def teleop_callback(self, msg: Float64MultiArray) -> None:
        if not self.one_publisher(self.teleop_sub, 'operator'):
            return
        reason = self.controller.operator_command(msg.data)
        if reason is not None:
            then = ('operator command set to zero' if reason == 'non_finite'
                    else 'no sign of life: the previous command lapses after '
                    'operator_timeout_s')
            self.reject(f'operator_{reason}', f'/teleop/joint_velocity: {reason} command '
                        f'refused (needs {len(self.joint_names)} finite values); {then}')

    def contact_wrench_callback(self, msg: WrenchStamped) -> None:
        if not self.one_publisher(self.wrench_sub, 'contact'):
            return
        if msg.header.frame_id not in CONTACT_FRAMES:
            self.reject('contact_wrong_frame', f'/contact/wrench in frame '
                        f'{msg.header.frame_id!r} refused: the controller needs "world"')
            return
        f = msg.wrench.force
        stamp = raw_inputs.seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        reason = self.controller.contact_estimate((f.x, f.y, f.z), time.monotonic(), stamp)
        if reason == 'no_joint_state':
            self.counts['contact_no_joint_state'] += 1    # at start-up: counted, not news
        elif reason is not None:
            self.reject(f'contact_{reason}', f'/contact/wrench refused: '
                        f'{self._refusal(reason, stamp, (f.x, f.y, f.z))} (not a sign of life '
                        'for the fail-safe)')
        else:
            self.counts['contact_estimates'] += 1
            self._estimate_ns = raw_inputs.nanoseconds(msg.header.stamp.sec,
                                                       msg.header.stamp.nanosec)

    def contact_point_callback(self, msg: PointStamped) -> None:
        if not self.one_publisher(self.point_sub, 'contact_point'):
            return
        if msg.header.frame_id not in CONTACT_FRAMES:
            self.reject('contact_point_wrong_frame', f'/contact/point in frame '
                        f'{msg.header.frame_id!r} refused: the controller needs "world"')
            return
        p = msg.point
        if p.x == 0.0 and p.y == 0.0 and p.z == 0.0:
            # the driver's ground truth without a contact (zeros, with a zero force): no point
            self.counts['contact_point_none'] += 1
            return
        stamp = raw_inputs.seconds(msg.header.stamp.sec, msg.header.stamp.nanosec)
        reason = self.controller.contact_point((p.x, p.y, p.z), stamp)
        if reason == 'no_joint_state':
            self.counts['contact_point_no_joint_state'] += 1
        elif reason is not None:
            self.reject(f'contact_point_{reason}', f'/contact/point refused: '
                        f'{self._refusal(reason, stamp, None)}; the last good point is kept')

    def _refusal(self, reason: str, stamp: float, force) -> str:
        """What a refused estimate was, in words."""
        p, t = self.params, self.controller.time
        if reason in ('stale', 'future'):
            return (f'stamp {stamp:.3f} s is {abs((t or 0.0) - stamp):.3f} s '
                    f'{"before" if reason == "stale" else "after"} the latest joint state '
                    f'(max_estimate_age_s {p["max_estimate_age_s"]:g})')
        if reason == 'pulls_on_skin':
            return (f'it pulls on the skin: {self.controller.last_pull_ratio:.2f} of |F| = '
                    f'{float(np.linalg.norm(force)):.3g} N points out of the arm\'s surface at '
                    f'the contact point (a contact pushes; max_pull_ratio '
                    f'{p["max_pull_ratio"]:g})')
        if reason == 'implausible_force':
            return (f'|F| = {float(np.linalg.norm(force)):.4g} N is beyond what the sensing can '
                    f'report (max_estimate_force_N {p["max_estimate_force_N"]:g})')
        if reason == 'off_surface':
            d = self.controller.last_off_surface_m
            return (f'the point is {abs(d) * 1e3:.0f} mm {"outside" if d > 0 else "inside"} '
                    'the arm\'s surface (max_point_outside_m '
                    f'{p["max_point_outside_m"]:g}, max_point_inside_m '
                    f'{p["max_point_inside_m"]:g})')
        if reason == 'no_joint_state':
            return 'no joint state yet to judge it by'
        return 'NaN or Inf'

    def joint_torques_callback(self, buffer: bytes) -> None:
        """A /joint_torques reading, taken at a joint state (while the tau-observer runs)."""
        if not self.one_publisher(self.torque_poll.subscription, 'joint_torques'):
            return
        msg = self.read_or_reject(self._joint_torque_reader.read, buffer,
                                  'joint_torques_malformed', '/joint_torques')
        if msg is None:
            return
        idx = self._indices(msg.name)
        if idx is None or len(msg.effort) != len(msg.name):
            self.reject('joint_torques_wrong_joints', '/joint_torques refused: needs the '
                        f'effort of {", ".join(self.joint_names)}')
            return
        reason = self.controller.joint_torques(msg.effort[idx])
        if reason is not None:
            self.reject(f'joint_torques_{reason}', f'/joint_torques: {reason} refused')

    def clear_callback(self, request, response):
        was = self.controller.strategy.engaged
        refused = self.controller.clear()
        if refused is not None:
            response.success = False
            response.message = f'resume refused: {refused}'
            self.get_logger().warn(response.message)
            return response
        response.success = True
        response.message = ('reaction released: the operator command passes again' if was
                            else 'no reaction to release')
        self.get_logger().info(response.message)
        return response

    # --- one publisher per input -------------------------------------------------------------
    def one_publisher(self, subscription, key: str) -> bool:
        """Whether an input has one publisher now (DDS's matched count, which includes a
        writer before its first message arrives); if not, its message is refused under
        ``<key>_two_publishers`` and the controller holds zero velocity."""
        topic = self._topics[subscription]
        count = subscription.get_publisher_count()
        if count != self._input_counts.get(topic):
            self.publishers_changed(topic, count)
        if count <= 1:
            return True
        self.reject(f'{key}_two_publishers', f'{topic} refused: '
                    f'{self.controller.crowded_inputs()}; holding zero velocity until one is '
                    'gone')
        return False

    def publishers_changed(self, topic: str, count: int) -> None:
        """A new publisher count of an input: tell the controller, with the publishers'
        names as far as the graph knows them (a node's name and its endpoint's GID)."""
        was = self._input_counts.get(topic, 0)
        self._input_counts[topic] = count
        who = self.publisher_names(topic) if count > 1 else ()
        self.controller.input_publishers(topic, count, who)
        if count > 1:
            self.counts['inputs_crowded'] += 1
            self.get_logger().error(f'{topic} has {count} publishers ({", ".join(who)}): '
                                    'holding zero velocity until one is gone')
            self.publish_diagnostics()
        elif was > 1:
            self.get_logger().warn(f'{topic} has {count} publisher again: the hold is over')
            self.publish_diagnostics()

    def publisher_names(self, topic: str) -> Tuple[str, ...]:
        names = []
        for info in self.get_publishers_info_by_topic(topic):
            node = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
            gid = ''.join(f'{b:02x}' for b in bytes(info.endpoint_gid)[:16])
            names.append(f'{node} [gid {gid}]')
        return tuple(sorted(names))

    def name_crowded_publishers(self) -> None:
        """The crowded inputs' publishers named again where the graph did not know a node
        yet (its endpoint discovered before its node's name): at each diagnostics period."""
        for topic, count in self._input_counts.items():
            if count > 1:
                who = self.controller.publishers_of(topic)
                if not who or any('_UNKNOWN_' in name for name in who):
                    names = self.publisher_names(topic)
                    self.controller.input_publishers(topic, count, names)
                    if names and not any('_UNKNOWN_' in name for name in names):
                        self.get_logger().error(
                            f'{topic} has {count} publishers ({", ".join(names)}): holding '
                            'zero velocity until one is gone')

    def recheck_crowded(self) -> None:
        """The crowded inputs asked again (one may have gone while its topic is silent)."""
        for topic in [t for t, n in self._input_counts.items() if n > 1]:
            count = self._inputs[topic].get_publisher_count()
            if count != self._input_counts[topic]:
                self.publishers_changed(topic, count)

    # --- the control step --------------------------------------------------------------------
    def _two_sources(self, now: float) -> bool:
        """A time reset now; True when they come TWO_SOURCES_RESETS or more within 1 s: two
        streams of /joint_states interleaved (two drivers on one domain), not a world reset.
        The arm is then held (zero velocity) until a second passes without one."""
        resets = self._time_resets
        resets.append(now)
        while resets and now - resets[0] > 1.0:
            resets.popleft()
        if len(resets) >= TWO_SOURCES_RESETS:
            self._two_sources_until = now + 1.0
            return True
        return False

    def two_sources_message(self) -> str:
        who = sorted({f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in
                      self.get_publishers_info_by_topic('/joint_states')
                      if 'UNKNOWN' not in i.node_name})
        return (f'/joint_states from {len(who)} publishers ({", ".join(who)}): their times '
                f'interleave ({len(self._time_resets)} jumps back in 1 s); two drivers on one '
                'domain? holding zero velocity')

    def control_step(self, stamp: Tuple[int, int]) -> None:
        self.recheck_crowded()
        step = self.controller.command(time.monotonic())
        if time.monotonic() < self._two_sources_until:     # two arms' states: no motion
            zero = np.zeros(len(self.joint_names))
            step = ControllerStep(zero, 'refused', zero, 0.0, step.engaged, None,
                                  'two sources of /joint_states: holding zero velocity')
        command = self.command_msg.serialize(step.joint_velocity)
        self.command_pub.publish(command)
        if self._estimate_ns is not None:        # the first command after a new estimate
            latency_ns = self.get_clock().now().nanoseconds - self._estimate_ns
            self.latencies_ms.append(1e-6 * latency_ns)
            self._estimate_ns = None
        self._last_command = command
        self._last_step = step
        self.counts['commands'] += 1
        self.commanded_pub.publish(self.commanded_msg.serialize(
            raw_inputs.nanoseconds(*stamp), velocity=step.joint_velocity,
            effort=step.external_torque))
        if step.mode != self._mode:
            self.mode_changed(step)

    def mode_changed(self, step: ControllerStep) -> None:
        old = self._mode
        t = self.controller.time or 0.0
        self.publish_mode(step.mode)
        log = self.get_logger()
        if step.mode in ENGAGED and old not in ENGAGED:
            self.counts['engagements'] += 1
            self._engaged_since = t
        if step.mode == FAIL_SAFE:
            self.counts['fail_safe_trips'] += 1
            log.error(f't={t:.3f} s: {step.reason}')
        elif old == FAIL_SAFE:
            log.info(f't={t:.3f} s: contact estimate back: fail-safe cleared ({step.mode})')
        elif step.mode == 'refused':
            log.warn(f't={t:.3f} s: {step.reason}', throttle_duration_sec=diag.WARN_PERIOD_S)
        elif step.mode == HOLD:
            log.info(f't={t:.3f} s: {step.reason}', throttle_duration_sec=HOLD_LOG_THROTTLE_S)
        elif old == HOLD and step.mode == 'pass_through':
            pass   # the estimate is there again; nothing to say
        else:
            log.info(f't={t:.3f} s: {old or "start"} -> {step.mode}'
                     + (f' ({step.reason})' if step.reason else ''))
        if step.mode == FAIL_SAFE or old == FAIL_SAFE:
            self.publish_diagnostics()   # say so now, not at the next period

    def publish_mode(self, mode: str) -> None:
        self._mode = mode
        self.mode_pub.publish(String(data=mode))

    # --- diagnostics -------------------------------------------------------------------------
    def publish_diagnostics(self) -> None:
        self.name_crowded_publishers()
        counts, controller = self.counts, self.controller
        t = controller.time or 0.0
        step = self._last_step
        status = step.fail_safe if step is not None else None
        watchdog = controller.watchdog
        if self.params['contact_source'] != 'estimate':
            contact_level, contact_msg = diag.OK, 'not used (contact_source: observer)'
        elif watchdog.tripped:
            contact_level, contact_msg = diag.ERROR, status.message if status else 'fail-safe'
        elif status is not None and status.hold:
            contact_level, contact_msg = diag.WARN, status.message
        elif any(counts[k] for k in ESTIMATE_REFUSALS if not k.endswith('no_joint_state')):
            # bad estimates; the ones that came before the first joint state are only counted
            contact_level, contact_msg = diag.WARN, (
                f'{sum(counts[k] for k in ESTIMATE_REFUSALS)} refused estimates (see counts)')
        else:
            contact_level, contact_msg = diag.OK, 'ok'
        refused = sum(v for k, v in counts.items()
                      if k.startswith(('joint_states_', 'operator_', 'joint_torques_'))
                      and k not in ('joint_states', 'joint_states_passed_over',
                                    'joint_states_time_resets'))
        tau_c = step.external_torque if step is not None else [0.0]
        qd_d = step.joint_velocity if step is not None else [0.0]
        two_sources = time.monotonic() < self._two_sources_until
        crowded = controller.crowded_inputs()
        age = watchdog.age(t)
        statuses = [
            diag.status('admittance_controller: control',
                        diag.WARN if self._mode == 'refused' else diag.OK,
                        f'{self.params["strategy"]}: {self._mode}',
                        {'strategy': self.params['strategy'], 'mode': self._mode,
                         'contact_source': self.params['contact_source'], 'sim_time_s': t,
                         'commands': counts['commands'], 'engagements': counts['engagements'],
                         'engaged_since_s': self._engaged_since,
                         'qd_d_1': float(qd_d[0]), 'tau_c_1': float(tau_c[0]),
                         'f_c_N': step.contact_force if step is not None else 0.0,
                         'observer_residual_1': float(controller.residual[0]),
                         'observer_torque_source': controller.torque_source}),
            diag.status('admittance_controller: contact estimate', contact_level, contact_msg,
                        {'age_ms': 1e3 * age if age != float('inf') else -1.0,
                         'timeout_ms': 1e3 * controller.config.watchdog.timeout_s,
                         'fail_safe': watchdog.tripped, 'fail_safe_trips': watchdog.trips,
                         'received': counts['contact_estimates'],
                         **{k[len('contact_'):]: counts[k] for k in ESTIMATE_REFUSALS}}),
            diag.status('admittance_controller: inputs',
                        diag.ERROR if two_sources or crowded else (
                            diag.WARN if refused else diag.OK),
                        (f'{crowded}: holding zero velocity' if crowded else
                         self.two_sources_message() if two_sources else
                         f'{refused} refused inputs' if refused else 'ok'),
                        {'joint_states': counts['joint_states'],
                         # newer states were waiting: stepped on the newest (behind)
                         'joint_states_passed_over': counts['joint_states_passed_over'],
                         'joint_states_time_resets': counts['joint_states_time_resets'],
                         'joint_states_two_sources': counts['joint_states_two_sources'],
                         'joint_states_two_publishers': counts['joint_states_two_publishers'],
                         'operator_two_publishers': counts['operator_two_publishers'],
                         'joint_torques_two_publishers': counts['joint_torques_two_publishers'],
                         'inputs_crowded': counts['inputs_crowded'],
                         'joint_states_refused': counts['joint_states_wrong_joints']
                         + counts['joint_states_non_finite'] + counts['joint_states_malformed'],
                         'operator_age_ms': (
                             1e3 * controller.operator_age()
                             if controller.operator_age() != float('inf') else -1.0),
                         'operator_silences': controller.operator_silences,
                         'operator_non_finite': counts['operator_non_finite'],
                         'operator_wrong_length': counts['operator_wrong_length'],
                         'joint_torques_refused': counts['joint_torques_wrong_joints']
                         + counts['joint_torques_non_finite'] + counts['joint_torques_wrong_length']
                         + counts['joint_torques_malformed']}),
            self.latency_status(),
        ]
        self.publish_statuses(statuses, stamp=to_time(t))

    def latency_status(self):
        """Sensing-to-command latency since the start: the estimate's stamp to the command."""
        values: Dict[str, Any] = {'sensing_to_command_count': len(self.latencies_ms)}
        if self.latencies_ms:
            ms = np.fromiter(self.latencies_ms, dtype=float)
            p50, p99 = np.percentile(ms, [50, 99])
            values.update({'sensing_to_command_ms_p50': float(p50),
                           'sensing_to_command_ms_p99': float(p99),
                           'sensing_to_command_ms_max': float(ms.max())})
            message = f'p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {ms.max():.2f} ms'
        else:
            message = 'no contact estimate acted on yet'
        return diag.status('admittance_controller: latency', diag.OK, message, values)


def main(args=None) -> None:
    sys.exit(run_node(AdmittanceController, 'admittance_controller', args,
                      events_executor=True))


if __name__ == '__main__':
    main()
