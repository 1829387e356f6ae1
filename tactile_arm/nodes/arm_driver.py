"""arm_driver: the MuJoCo world as a ROS 2 node (a thin adapter over tactile_arm.sim.world).

Publishes /joint_states at the UR5e interface's ``control_rate_hz`` (500 Hz; physics runs at
``physics_rate_hz``, 1 kHz, in between), the raw physical quantities the sensor nodes transduce
and the ground truth; runs the UR-like joint velocity loop on
/joint_velocity_controller/commands; a protective stop latches on excessive force or torque
(reset: ~/reset_protective_stop).

Time: with ``publish_clock`` false (the default, like a real robot driver) every stamp is the
system clock's time of the step and there is no /clock: the other nodes run without
use_sim_time and react to their inputs. With ``publish_clock`` true the stamps are sim time from
0 s and /clock is published with every joint state, for slowed-down (``real_time_factor``) and
lockstep runs, the other nodes with use_sim_time.

Modes: ``realtime`` paces physics by the wall clock (a timer at ``control_rate_hz`` steps what
is due); ``lockstep`` advances ``lockstep_steps_per_command`` steps per command received (or
after ``lockstep_timeout_s`` wall seconds without one), so two runs with the same inputs are
bit-identical. The hot path publishes serialized messages (``ros/raw_outputs.py``).
"""

from dataclasses import replace
import functools
import math
import os
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np
from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy._rclpy_pybind11 import RCLError
from rclpy.clock import Clock as RosClock, ClockType
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, PointCloud2  # noqa: F401
from std_msgs.msg import Bool, Float64MultiArray, String
from std_srvs.srv import Trigger

from tactile_arm.ros import diagnostics as diag
from tactile_arm.ros import raw_inputs, raw_outputs
from tactile_arm.ros.conversions import point_cloud
from tactile_arm.ros.node_base import TactileNode
from tactile_arm.ros.node_main import run_node
from tactile_arm.ros.polled import PolledSubscription
from tactile_arm.ros.qos import COMMAND, for_rate, LATCHED, PUBLISHED_STREAM, SENSOR, STREAM
from tactile_arm.sim.driver_claim import CLAIM_TOPIC, DriverClaim
from tactile_arm.sim.driver_config import (
    ARM_DRIVER_PARAMS, check_driver_params, start_positions, steps_per, world_config)
from tactile_arm.sim.world import ArmWorld

COMMAND_TOPIC = '/joint_velocity_controller/commands'
MAX_CATCH_UP_STEPS = 50       # realtime: more steps due than this in one tick is an overrun
# realtime: commands read at one tick, at most (more than the subscription's history of 10)
MAX_COMMANDS_PER_TICK = 100
NS = raw_outputs.NS
GATE_SETTLE_S = 0.3     # wall s the start gate's condition holds before the world runs


def _while_running(callback):
    """Skip a callback once the context is shut down (Ctrl-C / SIGTERM arrive mid-spin), and
    drop the publish error that a shutdown racing the callback raises."""
    @functools.wraps(callback)
    def wrapper(self, *args, **kwargs):
        if not self.context.ok():
            return None
        try:
            return callback(self, *args, **kwargs)
        except KeyboardInterrupt:       # Ctrl-C inside a callback: shut down, no traceback
            self.context.try_shutdown()
            return None
        except RCLError:
            if self.context.ok():
                raise
            return None
    return wrapper


class ArmDriver(TactileNode):
    """MuJoCo arm, skins, fixture and probe behind the topic contract."""

    def __init__(self, **node_options) -> None:
        started_ns = time.time_ns()
        super().__init__('arm_driver', ARM_DRIVER_PARAMS, check=check_driver_params,
                         **node_options)
        # One driver per domain (sim/driver_claim.py): announce this one at once, before the
        # world is built, and listen for the others for as long as this one runs
        self.exit_code = 0          # read by run_nodes: 2 when this driver refuses to run
        self.claim = DriverClaim.mine(self.get_fully_qualified_name(), started_ns)
        self._second_drivers: Dict[DriverClaim, float] = {}    # claim -> wall s first seen
        self.claim_pub = self.create_publisher(String, CLAIM_TOPIC, LATCHED)
        self.claim_pub.publish(String(data=self.claim.encode()))
        self.claim_sub = (self.create_subscription(String, CLAIM_TOPIC, self.claim_callback,
                                                   LATCHED)
                          if self.params['exclusive_check_s'] > 0 else None)
        self.world = ArmWorld(world_config(self.params))
        self.start_q = start_positions(self.params)     # None: the model's start pose
        if self.start_q is not None:
            self.world.set_joint_positions(self.start_q)
        spec = self.world.spec
        self.joint_names = list(spec.joints)
        rate = self.params['physics_rate_hz']
        self.dt = 1.0 / rate
        self.control_every = steps_per(self.params, 'control_rate_hz')
        self.sensor_every = steps_per(self.params, 'sensor_rate_hz')
        self.truth_every = steps_per(self.params, 'ground_truth_rate_hz')
        self.nodes_every = steps_per(self.params, 'skin_nodes_rate_hz')
        self.control_period = self.control_every * self.dt        # sim s
        self.steps = 0
        self.sim_clock = self.params['publish_clock']

        control_qos = for_rate(STREAM, rate / self.control_every)
        sensor_qos = for_rate(STREAM, rate / self.sensor_every)
        truth_qos = for_rate(STREAM, rate / self.truth_every)
        self.clock_pub = (self.create_publisher(Clock, '/clock', control_qos)
                          if self.sim_clock else None)
        self.joint_state_pub = self.create_publisher(JointState, '/joint_states', control_qos)
        self.joint_state_msg = raw_outputs.JointStateTemplate(self.joint_names)
        self.wrench_msg = raw_outputs.StampedDoublesTemplate('world', 6)
        self.point_msg = raw_outputs.StampedDoublesTemplate('world', 3)
        self._wrench_values = np.zeros(6)
        self.gauge_pub = self.create_publisher(WrenchStamped, '/ground_truth/gauge_wrench',
                                               sensor_qos)
        self.contact_wrench_pub = self.create_publisher(
            WrenchStamped, '/ground_truth/contact_wrench', truth_qos)
        self.contact_point_pub = self.create_publisher(
            PointStamped, '/ground_truth/contact_point', truth_qos)
        self.patch_pubs = {p: self.create_publisher(PointCloud2, f'/sim/skin/{p}/contacts',
                                                    sensor_qos) for p in spec.patches}
        self.nodes_pub = (self.create_publisher(PointCloud2, '/sim/taclink/nodes', PUBLISHED_STREAM)
                          if len(self.world.skin_body_ids) else None)
        self.probe_pub = (self.create_publisher(PointStamped, '/ground_truth/probe_position',
                                                truth_qos) if spec.probe_joints else None)
        self.stop_pub = self.create_publisher(Bool, '~/protective_stop', LATCHED)

        self.lockstep = self.params['mode'] == 'lockstep'
        if self.lockstep:       # a command advances the world: a callback for each
            self.command_sub = self.create_subscription(
                Float64MultiArray, COMMAND_TOPIC, self.command_callback, COMMAND, raw=True)
            self.command_poll = None
        else:                   # read at each tick of the loop (read, update, write)
            self.command_sub = None
            self.command_poll = PolledSubscription(self, Float64MultiArray, COMMAND_TOPIC,
                                                   COMMAND, 'commands')
        if spec.probe_joints:
            self.probe_sub = self.create_subscription(
                PointStamped, '/probe/target', self.probe_target_callback, COMMAND)
        self.reset_stop_srv = self.create_service(
            Trigger, '~/reset_protective_stop', self.reset_protective_stop_callback)
        self.reset_world_srv = self.create_service(
            Trigger, '~/reset_world', self.reset_world_callback)

        self._stop_reported: Optional[bool] = None
        self._epoch_ns = 0
        self._reanchor()
        self._diag_wall = time.monotonic()
        self._diag_sim = self.world.time
        self._diag_cpu = _cpu_seconds()
        self.overruns = 0
        self._lateness: List[float] = []        # wall s each step was ready after it was due
        self._last_command_wall = time.monotonic()
        self.timer = None
        self.waiting_for = self.params['start_after_subscriber']
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        # The start gate: the world holds at t = 0, publishing nothing, while it checks that
        # no other driver publishes the arm's joint states (exclusive_check_s), and until the
        # node named in start_after_subscriber listens (launch --record's recorder).
        self._gate_nodes = [n.strip() for n in self.params['start_after_nodes'].split(',')
                            if n.strip()]
        self._gate_missing: List[str] = []
        self._gate_ready_since: Optional[float] = None
        now = self._gate_start = time.monotonic()
        self._exclusive_end = now + self.params['exclusive_check_s']
        self._gate_end = now + self.params['start_timeout_s']
        self.other_driver_poll = (PolledSubscription(self, JointState, '/joint_states', SENSOR,
                                                     'other_drivers')
                                  if self.params['exclusive_check_s'] > 0 else None)
        self.gate_timer = self.create_timer(0.02, self.start_gate_callback, clock=steady)
        if self.waiting_for:
            self.get_logger().info(f'holding the world at t = 0 until {self.waiting_for} '
                                   'subscribes to every topic of the graph'
                                   + (f' ({", ".join(self._gate_nodes)} up)'
                                      if self._gate_nodes else ''))
        self.start_diagnostics(self.diagnostics_callback)
        self.get_logger().info(
            f'scenario {spec.name} ({self.world.model_name}), {rate:g} Hz physics, '
            f'{rate / self.control_every:g} Hz joint states, {self.params["mode"]} mode, '
            f'{"sim time (/clock)" if self.sim_clock else "system-clock stamps"}, '
            f'joints: {", ".join(self.joint_names)}')
        if not self.params['protective_stop']:
            self.get_logger().warn('protective_stop is false: the arm does NOT stop on excessive '
                                   'contact force or servo torque (a safety function off)')

    def start(self) -> None:
        """The world runs from now: the first state, the stop state, the loop's timer."""
        self._reanchor()
        self._diag_wall, self._diag_sim = time.monotonic(), self.world.time
        self.publish_state()
        self.publish_stop_state()
        if self.lockstep:
            self.timer = self.create_timer(0.05, self.lockstep_timeout_callback)
        else:
            self.timer = self.create_timer(self.control_period / self.params['real_time_factor'],
                                           self.realtime_callback)

    def holding_reason(self) -> str:
        if self.other_driver_poll is not None:
            return 'holding at t = 0: checking that no other driver publishes /joint_states'
        return (f'holding at t = 0 until {self.waiting_for} subscribes to every topic ('
                + '; '.join(self._gate_missing[:3]) + ')')

    def _listens(self, topic: str) -> bool:
        """Whether the node start_after_subscriber names, or a hidden helper of it
        (`_<node>_<what>`, where polled subscriptions and the recorder's live), subscribes to
        ``topic``."""
        helper = f'_{self.waiting_for}_'
        return any(i.node_name == self.waiting_for or i.node_name.startswith(helper)
                   for i in self.get_subscriptions_info_by_topic(topic))

    def not_yet_recorded(self) -> List[str]:
        """What start_after_subscriber's node does not listen to yet: the nodes of
        start_after_nodes that are not up, and every visible topic with a publisher that it
        does not subscribe to; empty when the world may run."""
        up = set(self.get_node_names())
        missing = [f'node {n} not up' for n in self._gate_nodes if n not in up]
        if missing:
            return missing
        for topic, _types in self.get_topic_names_and_types():
            if any(part.startswith('_') for part in topic.split('/')):
                continue            # hidden topics: not recorded
            if self.count_publishers(topic) and not self._listens(topic):
                missing.append(f'not on {topic}')
        return missing

    def other_joint_state_publishers(self) -> List[str]:
        """Other publishers of /joint_states: any message while this driver has published
        none, or a second publisher on the graph (this driver has one)."""
        others = [f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                  for i in self.get_publishers_info_by_topic('/joint_states')]
        heard = bool(self.other_driver_poll.take(1)) if self.other_driver_poll else False
        if len(others) > 1 or heard:
            return sorted(set(others)) or ['(unnamed)']
        return []

    def refuse_to_run(self, message: str) -> None:
        """Stop this driver for good (exit 2): nothing more is stepped or published."""
        if self.exit_code:
            return
        self.get_logger().fatal(message)
        self.exit_code = 2
        for timer in (self.gate_timer, self.timer):
            if timer is not None:
                self.destroy_timer(timer)
        self.timer = None
        self.context.try_shutdown()

    @_while_running
    def claim_callback(self, msg: String) -> None:
        """Another driver's claim (or this one's own): the later of two drivers stops."""
        try:
            other = DriverClaim.decode(msg.data)
        except ValueError as err:
            self.reject('claim_malformed', f'{CLAIM_TOPIC}: malformed claim ignored ({err})')
            return
        if self.claim.is_me(other):
            return
        domain = os.environ.get('ROS_DOMAIN_ID', '0')
        if self.claim.yields_to(other):
            self.refuse_to_run(
                f'cannot {"run on" if self.timer is not None else "start"}: another arm '
                f'driver, {other.describe()}, runs on ROS_DOMAIN_ID={domain} and started '
                f'first; two drivers would interleave two arms in one /joint_states stream. '
                f'This one, {self.claim.describe()}, stops (exit 2). Stop the other driver, '
                'or run this one on another domain')
            return
        if other not in self._second_drivers:
            self._second_drivers[other] = time.monotonic()
            self.get_logger().error(
                f'a second arm driver, {other.describe()}, appeared on ROS_DOMAIN_ID={domain}'
                ' after this one started: it stops (exit 2) and this one runs on')

    @_while_running
    def start_gate_callback(self) -> None:
        now = time.monotonic()
        if self.other_driver_poll is not None:
            others = self.other_joint_state_publishers()
            if others:
                self.refuse_to_run(
                    'cannot start: /joint_states already has a publisher on ROS_DOMAIN_ID='
                    f'{os.environ.get("ROS_DOMAIN_ID", "0")} ({", ".join(others)}): a second '
                    'arm driver would interleave two arms in one stream. Stop the other '
                    'driver, or run this one on another domain')
                return
            if now < self._exclusive_end:
                return
            self.other_driver_poll.destroy()
            self.other_driver_poll = None
        if self.waiting_for:
            missing = self.not_yet_recorded()
            if missing:
                self._gate_ready_since = None
                if now < self._gate_end:
                    self._gate_missing = missing
                    return
                self.get_logger().warn(
                    f'{self.waiting_for} does not yet subscribe to everything after '
                    f'{self.params["start_timeout_s"]:g} s ({"; ".join(missing[:5])}): '
                    'starting anyway')
            else:
                if self._gate_ready_since is None:
                    self._gate_ready_since = now
                if now - self._gate_ready_since < GATE_SETTLE_S:
                    return      # publishers created just after their node: a moment more
                self.get_logger().info(f'{self.waiting_for} subscribes to every topic of the '
                                       'graph: starting')
            self.waiting_for = ''
        self.destroy_timer(self.gate_timer)
        self.get_logger().info(f'no other publisher of /joint_states: the world runs (held '
                               f'{now - self._gate_start:.2f} s at t = 0)')
        self.start()

    # --- parameters --------------------------------------------------------------------------
    def parameters_changed(self, changed: Dict[str, Any]) -> None:
        keys = {'max_contact_force_N', 'max_servo_torque_scale', 'max_momentum_kg_m_s',
                'max_power_W'}                               # protective_stop: read-only
        if keys & changed.keys():
            p = self.params
            self.world.set_safety_limits(p['max_contact_force_N'], p['max_servo_torque_scale'],
                                         p['max_momentum_kg_m_s'], p['max_power_W'])
        loop = {'velocity_lag_s': 'lag_s', 'command_delay_s': 'delay_s',
                'command_timeout_s': 'command_timeout_s'}     # the UR's velocity loop
        if loop.keys() & changed.keys():
            vl = self.world.velocity_loop
            vl.configure(replace(vl.config, **{field: float(self.params[name])
                                               for name, field in loop.items()}))
        if 'real_time_factor' in changed:
            self._reanchor()
            if not self.lockstep and self.timer is not None:
                self.destroy_timer(self.timer)
                self.timer = self.create_timer(
                    self.control_period / self.params['real_time_factor'],
                    self.realtime_callback)

    # --- inputs ------------------------------------------------------------------------------
    @_while_running
    def command_callback(self, buffer: bytes) -> None:
        try:
            values = raw_inputs.float64_array_data(buffer)
        except raw_inputs.CdrError as exc:
            values = None
            self.reject('command_malformed', f'malformed command refused: {exc}')
        if values is None:
            pass
        elif len(values) != self.world.n:
            self.reject('command_wrong_length',
                        f'command of length {len(values)} refused: {COMMAND_TOPIC} needs '
                        f'{self.world.n} joint velocities ({", ".join(self.joint_names)})')
        elif not np.isfinite(values).all():
            self.reject('command_non_finite', 'command with NaN or Inf refused')
        else:
            self.counts['commands_accepted'] += 1
            if self.world.protective_stop.latched:
                self.counts['commands_during_protective_stop'] += 1
            self.world.command_velocity(values)
        if self.lockstep and self.timer is not None:    # not while the start gate holds
            self.counts['lockstep_commands'] += 1
            self._last_command_wall = time.monotonic()
            self.advance(self.params['lockstep_steps_per_command'])

    @_while_running
    def probe_target_callback(self, msg: PointStamped) -> None:
        p = (msg.point.x, msg.point.y, msg.point.z)
        if not all(math.isfinite(v) for v in p):
            self.reject('probe_target_non_finite', 'probe target with NaN or Inf refused')
            return
        if msg.header.frame_id not in ('', 'world'):
            self.reject('probe_target_wrong_frame',
                        f'probe target in frame {msg.header.frame_id!r} refused: use "world"')
            return
        self.world.set_probe_target(p)

    def reset_protective_stop_callback(self, request, response):
        was = self.world.protective_stop.latched
        reason = self.world.reset_protective_stop()
        response.success = True
        response.message = f'protective stop cleared ({reason})' if was else 'no protective stop'
        self.get_logger().info(response.message)
        self.publish_stop_state()
        return response

    def reset_world_callback(self, request, response):
        self.world.reset()
        if self.start_q is not None:
            self.world.set_joint_positions(self.start_q)
        self._reanchor()
        response.success = True
        response.message = f'world reset to the start pose at t={self.world.time:.3f} s'
        self.publish_stop_state()
        return response

    # --- stepping ----------------------------------------------------------------------------
    def _reanchor(self) -> None:
        """Pace from now on from the current sim time; with system-clock stamps the stamps
        follow the system clock again (after dropped steps the sim time lags it)."""
        self._wall_anchor = time.monotonic()
        self._sim_anchor = self.world.time
        if not self.sim_clock:
            self._epoch_ns = time.time_ns() - self._sim_ns()

    def _sim_ns(self) -> int:
        return int(round(self.world.time * NS))

    def stamp_ns(self) -> int:
        """The stamp of the current state: sim time, or the system clock's time of the step."""
        return self._epoch_ns + self._sim_ns()

    @_while_running
    def realtime_callback(self) -> None:
        for buffer in self.command_poll.take(MAX_COMMANDS_PER_TICK):
            self.command_callback(buffer)           # in order: the newest is applied last
        rtf = self.params['real_time_factor']
        due_time = self._sim_anchor + (time.monotonic() - self._wall_anchor) * rtf
        due = int((due_time - self.world.time) / self.dt + 1e-9)
        if due > MAX_CATCH_UP_STEPS:
            self.overruns += 1
            self.counts['overrun_steps_dropped'] += due - MAX_CATCH_UP_STEPS
            due = MAX_CATCH_UP_STEPS
            self.advance(due)
            self._reanchor()
            return
        self.advance(due)

    @_while_running
    def lockstep_timeout_callback(self) -> None:
        if not self.counts['lockstep_commands']:
            # Until the loop first closes, announce the current state again (same stamp) for
            # commanders that join late; time does not advance without them.
            self.publish_state()
            return
        if time.monotonic() - self._last_command_wall >= self.params['lockstep_timeout_s']:
            self.counts['lockstep_timeouts'] += 1
            self._last_command_wall = time.monotonic()
            self.advance(self.params['lockstep_steps_per_command'])

    def advance(self, steps: int) -> None:
        paced = not self.lockstep
        rtf = self.params['real_time_factor']
        if not self.context.ok():       # shutting down (Ctrl-C / SIGTERM) mid-callback
            return
        for _ in range(steps):
            self.world.step()
            self.steps += 1
            self.publish_state()
            if paced:
                # a state ready more than one control period after it was due is late
                lateness = (time.monotonic() - self._wall_anchor
                            - (self.world.time - self._sim_anchor) / rtf)
                self._lateness.append(lateness)
                if lateness > self.control_period / rtf:
                    self.counts['late_steps'] += 1
        if self.world.protective_stop.latched != self._stop_reported:
            self.publish_stop_state()

    # --- outputs -----------------------------------------------------------------------------
    def publish_state(self) -> None:
        """What is due at this step: /joint_states (and /clock) every control period, the
        sensors and the skin nodes at theirs (all with the same stamp)."""
        w = self.world
        steps = self.steps
        control = steps % self.control_every == 0
        sensors = steps % self.sensor_every == 0
        truth = steps % self.truth_every == 0
        nodes = self.nodes_pub is not None and steps % self.nodes_every == 0
        if not (control or sensors or truth or nodes):
            return
        stamp_ns = self.stamp_ns()
        if control:
            if self.clock_pub is not None:
                self.clock_pub.publish(raw_outputs.clock(stamp_ns))
            # effort = the torque each joint's drive transmits (the joint load the optical
            # torque sensors transduce)
            self.joint_state_pub.publish(self.joint_state_msg.serialize(
                stamp_ns, w.joint_positions(), w.joint_velocities(), w.joint_loads()))
        if sensors:
            self.publish_sensors(stamp_ns)
        if truth:
            self.publish_ground_truth(stamp_ns)
        if nodes:
            positions = w.skin_node_positions()
            self.nodes_pub.publish(point_cloud(
                _time(stamp_ns), 'taclink', ('x', 'y', 'z', 'dx', 'dy', 'dz'),
                np.hstack([positions, positions - w.skin_rest])))

    def publish_sensors(self, stamp_ns: int) -> None:
        """The force gauge and the skin patches' raw contacts (``sensor_rate_hz``)."""
        w = self.world
        wrench = self._wrench_values             # force, then a zero torque
        if w.spec.gauge_geoms:
            wrench[:3] = w.gauge_force()
            self.gauge_pub.publish(self.wrench_msg.serialize(stamp_ns, wrench))
        outside = w.contacts_outside_soft_skin()
        if outside:
            self.counts['contacts_outside_soft_skin'] += outside
            self.get_logger().warn(
                'contact on the TacLink outside its simulated soft region (skin_region: '
                f'{self.params["skin_region"]}): the skin is rigid there and the camera sees '
                'no deformation; start the driver with skin_region:=full for contacts there '
                f'(x{self.counts["contacts_outside_soft_skin"]})',
                throttle_duration_sec=diag.WARN_PERIOD_S)
        if self.patch_pubs:
            stamp = _time(stamp_ns)
            for patch, pub in self.patch_pubs.items():
                pts, forces = w.patch_contacts(patch)
                pub.publish(point_cloud(stamp, f'patch_{patch}',
                                        ('x', 'y', 'z', 'fx', 'fy', 'fz'),
                                        np.hstack([pts, forces])))

    def publish_ground_truth(self, stamp_ns: int) -> None:
        """The true contact wrench and point on the arm, the probe (``ground_truth_rate_hz``)."""
        w = self.world
        force, point = w.contact_summary()
        wrench = self._wrench_values
        wrench[:3] = force
        self.contact_wrench_pub.publish(self.wrench_msg.serialize(stamp_ns, wrench))
        self.contact_point_pub.publish(self.point_msg.serialize(stamp_ns, point))
        if self.probe_pub is not None:
            self.probe_pub.publish(self.point_msg.serialize(stamp_ns, w.probe_position()))

    def publish_stop_state(self) -> None:
        latched = self.world.protective_stop.latched
        if latched and not self._stop_reported:
            self.get_logger().error(f'protective stop: {self.world.protective_stop.reason}')
        self._stop_reported = latched
        self.stop_pub.publish(Bool(data=latched))

    @_while_running
    def diagnostics_callback(self) -> None:
        now_wall = time.monotonic()
        cpu = _cpu_seconds()
        wall = now_wall - self._diag_wall
        rtf = (self.world.time - self._diag_sim) / wall if wall > 0 else 0.0
        cpu_pct = 100.0 * (cpu - self._diag_cpu) / wall if wall > 0 else 0.0
        self._diag_wall, self._diag_sim, self._diag_cpu = now_wall, self.world.time, cpu
        stamp = _time(self.stamp_ns())
        rejected = sum(v for k, v in self.counts.items() if k.startswith(('command_', 'probe_'))
                       and k != 'commands_accepted' and k != 'commands_during_protective_stop')
        loop_level = diag.OK
        if self.timer is None:      # holding at t = 0 on purpose: no lag to warn about
            rtf = 0.0
        elif not self.lockstep and rtf < 0.9 * self.params['real_time_factor']:
            loop_level = diag.WARN
        stop = self.world.protective_stop
        stale = bool(self.world.velocity_loop.stale)
        timeout = self.world.velocity_loop.config.command_timeout_s
        statuses = [
            diag.status('arm_driver: loop', loop_level,
                        (self.holding_reason() if self.timer is None else
                         f'{self.params["mode"]}, real-time factor {rtf:.3f}'
                         + (f', {self.overruns} overruns' if self.overruns else '')),
                        {'real_time_factor': rtf, 'cpu_percent': cpu_pct,
                         'sim_time_s': self.world.time, 'steps': self.steps,
                         'overruns': self.overruns,
                         'late_steps': self.counts['late_steps'],
                         **self._lateness_figures(),
                         'overrun_steps_dropped': self.counts['overrun_steps_dropped'],
                         'lockstep_timeouts': self.counts['lockstep_timeouts']}),
            diag.status('arm_driver: commands', diag.WARN if rejected or stale else diag.OK,
                        '; '.join(filter(None, (
                            f'{rejected} rejected inputs' if rejected else '',
                            (f'stale: no command for more than {1e3 * timeout:.0f} ms, holding '
                             'zero velocity' if self.counts['commands_accepted'] else
                             'waiting for a first command, holding zero velocity')
                            if stale else '')))
                        or 'ok',
                        {'accepted': self.counts['commands_accepted'],
                         'wrong_length': self.counts['command_wrong_length'],
                         'malformed': self.counts['command_malformed'],
                         'non_finite': self.counts['command_non_finite'],
                         'during_protective_stop':
                             self.counts['commands_during_protective_stop'],
                         'probe_rejected': self.counts['probe_target_non_finite']
                         + self.counts['probe_target_wrong_frame'],
                         'stale': int(stale)}),
            diag.status('arm_driver: protective stop',
                        diag.ERROR if stop.latched else (
                            diag.OK if self.params['protective_stop'] else diag.WARN),
                        stop.reason if stop.latched else (
                            'clear' if self.params['protective_stop'] else
                            'DISABLED (protective_stop: false): no stop on force or torque'),
                        {'latched': stop.latched, 'count': stop.count,
                         'enabled': self.params['protective_stop']}),
        ]
        # another driver that discovery showed only after the start check (a loaded machine):
        # both now run; the controller holds zero velocity on the interleaved streams
        publishers = self.count_publishers('/joint_states')
        statuses.append(diag.status(
            'arm_driver: joint states', diag.ERROR if publishers > 1 else diag.OK,
            (f'{publishers} publishers of /joint_states: another driver on this domain'
             if publishers > 1 else 'the only publisher of /joint_states'),
            {'publishers': publishers, 'second_drivers_seen': len(self._second_drivers),
             'malformed_claims': self.counts['claim_malformed']}))
        if self.nodes_pub is not None:
            outside = self.counts['contacts_outside_soft_skin']
            statuses.append(diag.status(
                'arm_driver: skin region', diag.WARN if outside else diag.OK,
                f'{self.params["skin_region"]}: {len(self.world.skin_body_ids)} soft nodes, '
                f'{outside} contacts outside them',
                {'skin_region': self.params['skin_region'],
                 'soft_nodes': len(self.world.skin_body_ids), 'contacts_outside': outside}))
        self.publish_statuses(statuses, stamp=stamp)

    def _lateness_figures(self) -> Dict[str, float]:
        """Percentiles of how late the steps of the last period were ready (ms)."""
        if not self._lateness:
            return {}
        ms = 1e3 * np.asarray(self._lateness)
        self._lateness = []
        p50, p99 = np.percentile(ms, [50, 99])
        return {'lateness_ms_p50': float(p50), 'lateness_ms_p99': float(p99),
                'lateness_ms_max': float(ms.max())}

    def destroy_node(self) -> None:
        if self.command_poll is not None:
            self.command_poll.destroy()
        super().destroy_node()


def _time(stamp_ns: int):
    from builtin_interfaces.msg import Time
    sec, nanosec = raw_outputs.split_ns(stamp_ns)
    return Time(sec=sec, nanosec=nanosec)


def _cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system


def main(args=None) -> None:
    sys.exit(run_node(ArmDriver, 'arm_driver', args, events_executor=True))


if __name__ == '__main__':
    main()
