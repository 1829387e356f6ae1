"""Parameters of the ``arm_driver`` node (specs with ranges) and their mapping to the sim."""

import math
from typing import Any, List, Mapping, Optional

from tactile_arm.params import DIAGNOSTICS_PERIOD, ParamSpec
from tactile_arm.scheduling import thread_priority_spec
from tactile_arm.sim.world import GAUGE_SKIN_REGION, SCENARIOS, WorldConfig

CONTROL_RATE_HZ = 500.0   # the UR5e's RTDE interface: /joint_states and commands (the default)

ARM_DRIVER_PARAMS = (
    ParamSpec('scenario', 'ur5e_taclink', 'MJCF scenario to simulate',
              choices=tuple(sorted(SCENARIOS)), read_only=True),
    ParamSpec('link', 'soft', 'Extended link of ur5e_taclink: soft TacLink or the stiff pipe',
              choices=('soft', 'stiff'), read_only=True),
    ParamSpec('start_positions', '',
              "Start joint positions (rad, comma-separated, in /joint_states order), also "
              "after ~/reset_world; '': the model's start pose", read_only=True),
    ParamSpec('skin_region', 'gauge',
              "TacLink skin nodes simulated soft: 'gauge', the 130 nodes facing the gauge "
              "fixture (GAUGE_SKIN_REGION, as the batch; the other nodes are merged into the "
              "link, rigid, and a contact there is counted on /diagnostics), about half the "
              "physics' cost; 'full', all 384 nodes", choices=('gauge', 'full'),
              read_only=True),
    ParamSpec('physics_rate_hz', 1000.0, 'Physics steps per simulated second',
              min_value=100.0, max_value=5000.0, read_only=True),
    ParamSpec('mode', 'realtime', 'realtime: wall-clock paced; lockstep: a step per command',
              choices=('realtime', 'lockstep'), read_only=True),
    ParamSpec('publish_clock', False,
              'true: sim time (stamps from 0 s, /clock at control_rate_hz; the other nodes '
              'with use_sim_time), needed for real_time_factor != 1 and lockstep; false: '
              'stamps from the system clock, no /clock, like a real robot driver',
              read_only=True),
    ParamSpec('start_after_subscriber', '',
              'Hold the world at t = 0, publishing nothing, until the node of this name '
              'subscribes to every topic of the graph that has a publisher ("": start at '
              'once). `tactile-arm launch --record` sets bag_recorder, so that the bag has the '
              'run from its first message', read_only=True),
    ParamSpec('start_after_nodes', '',
              'With start_after_subscriber: also until these nodes (comma-separated names) '
              'are up, so that their topics are in the graph; launch --record names the '
              'launched nodes', read_only=True),
    ParamSpec('exclusive_check_s', 1.0,
              'Before its first step, watch this long (wall s) for another publisher of '
              '/joint_states (another arm_driver on the domain): if there is one, refuse to '
              'start (exit 2). Later, whenever another driver is discovered, the one that '
              'started later stops (exit 2: sim/driver_claim.py). 0: neither check (this '
              'driver still announces itself to the others)', min_value=0.0, max_value=60.0,
              read_only=True),
    ParamSpec('start_timeout_s', 30.0, 'Wall s to wait for start_after_subscriber; then start '
              'anyway, with a warning', min_value=0.1, max_value=600.0, read_only=True),
    ParamSpec('real_time_factor', 1.0, 'Target sim seconds per wall second (realtime mode; '
              'other than 1 needs publish_clock)', min_value=0.01, max_value=10.0),
    ParamSpec('control_rate_hz', CONTROL_RATE_HZ,
              "Rate of the driver's interface (the UR5e's RTDE: 500 Hz): /joint_states (and "
              '/clock) once per this many physics steps; a divisor of physics_rate_hz',
              min_value=1.0, max_value=5000.0, read_only=True),
    ParamSpec('lockstep_steps_per_command', 2, 'Lockstep: physics steps per command received',
              min_value=1, max_value=100),
    ParamSpec('lockstep_timeout_s', 1.0,
              'Lockstep: wall seconds to wait for a command before stepping anyway',
              min_value=0.001, max_value=60.0),
    ParamSpec('command_timeout_s', 0.05, 'Commands older than this are stale: hold zero velocity',
              min_value=0.001, max_value=1.0),
    ParamSpec('velocity_lag_s', 0.01, 'First-order tracking lag of the joint velocity loop',
              min_value=0.0, max_value=0.5),
    ParamSpec('command_delay_s', 0.002, 'Transport delay of a velocity command',
              min_value=0.0, max_value=0.1),
    ParamSpec('acceleration_scale', 1.0, 'Scale on the robot joint acceleration limits',
              min_value=0.01, max_value=10.0, read_only=True),
    ParamSpec('protective_stop', True,
              'Latch a protective stop on excessive force or torque. A safety function: set '
              'at start only (false warns at start and on /diagnostics)', read_only=True),
    ParamSpec('max_contact_force_N', 100.0, 'Protective stop: contact force limit on the arm',
              min_value=0.1, max_value=1000.0),
    ParamSpec('max_momentum_kg_m_s', 0.0,
              "Protective stop: the UR's momentum limit on the arm and its payload; 0: not "
              'checked (the Recovery mode\'s is 10)', min_value=0.0, max_value=1000.0),
    ParamSpec('max_power_W', 0.0,
              "Protective stop: the UR's power limit, the mechanical power the arm puts into "
              "what it touches; 0: not checked (the Recovery mode's is 80)",
              min_value=0.0, max_value=10000.0),
    ParamSpec('max_servo_torque_scale', 1.0,
              'Protective stop: servo torque limit as a fraction of each joint torque limit',
              min_value=0.01, max_value=1.0),
    ParamSpec('sensor_rate_hz', 500.0,
              'Rate of the raw skin contacts and of the force gauge (the metrics\' source); a '
              'divisor of physics_rate_hz', min_value=1.0, max_value=5000.0, read_only=True),
    ParamSpec('ground_truth_rate_hz', 100.0,
              'Rate of the true contact wrench and point (and probe position): the estimate\'s '
              'rate, what they are compared with; a divisor of physics_rate_hz',
              min_value=1.0, max_value=5000.0, read_only=True),
    ParamSpec('skin_nodes_rate_hz', 100.0, 'Rate of the TacLink skin node positions (the '
              "cameras' frame rate); a divisor of physics_rate_hz",
              min_value=1.0, max_value=1000.0, read_only=True),
    DIAGNOSTICS_PERIOD,
    thread_priority_spec(0),
)


def start_positions(values: Mapping[str, Any]) -> Optional[List[float]]:
    """The ``start_positions`` parameter as joint positions (None: the model's start pose);
    ValueError with the reason for a wrong count or a non-number."""
    text = str(values.get('start_positions', '')).strip()
    if not text:
        return None
    joints = SCENARIOS[values['scenario']].joints
    try:
        q = [float(v) for v in text.split(',')]
    except ValueError:
        raise ValueError(f'start_positions {text!r}: comma-separated numbers') from None
    if len(q) != len(joints) or not all(math.isfinite(v) for v in q):
        raise ValueError(f'start_positions {text!r}: {len(joints)} finite numbers, one per '
                         f'joint of {values["scenario"]} ({", ".join(joints)})')
    return q


RATE_PARAMS = ('control_rate_hz', 'sensor_rate_hz', 'ground_truth_rate_hz',
               'skin_nodes_rate_hz')


def steps_per(values: Mapping[str, Any], rate_param: str) -> int:
    """Physics steps per period of ``rate_param`` (ValueError unless it divides the physics
    rate: a stream at a rate the physics cannot give evenly would jitter)."""
    physics, rate = float(values['physics_rate_hz']), float(values[rate_param])
    steps = physics / rate
    if rate > physics or abs(steps - round(steps)) > 1e-6 * steps:
        raise ValueError(f'{rate_param}={rate:g} must divide physics_rate_hz={physics:g} '
                         f'(e.g. {physics / max(1, round(steps)):g})')
    return int(round(steps))


def check_driver_params(values: Mapping[str, Any]) -> Optional[str]:
    try:
        start_positions(values)
        for name in RATE_PARAMS:
            steps_per(values, name)
    except ValueError as exc:
        return str(exc)
    control_every = steps_per(values, 'control_rate_hz')
    if values['mode'] == 'lockstep' and values['lockstep_steps_per_command'] % control_every:
        return (f'lockstep_steps_per_command={values["lockstep_steps_per_command"]} must be a '
                f'multiple of the {control_every} physics steps per joint state '
                '(physics_rate_hz / control_rate_hz): every command is answered by one')
    if not values['publish_clock']:
        if values['mode'] == 'lockstep':
            return ('mode lockstep needs publish_clock:=true (sim time; the other nodes with '
                    'use_sim_time, the launch files\' use_sim_time:=true)')
        if values['real_time_factor'] != 1.0:
            return (f'real_time_factor={values["real_time_factor"]:g} needs publish_clock:=true '
                    '(stamps from the system clock run at 1.0; for a slowed-down run use sim '
                    'time: the launch files\' use_sim_time:=true)')
    return None


def world_config(values: Mapping[str, Any]) -> WorldConfig:
    return WorldConfig(
        scenario=values['scenario'],
        link=values['link'],
        timestep=1.0 / values['physics_rate_hz'],
        velocity_lag_s=values['velocity_lag_s'],
        command_delay_s=values['command_delay_s'],
        command_timeout_s=values['command_timeout_s'],
        acceleration_scale=values['acceleration_scale'],
        protective_stop=values['protective_stop'],
        max_contact_force_N=values['max_contact_force_N'],
        max_servo_torque_scale=values['max_servo_torque_scale'],
        max_momentum_kg_m_s=values['max_momentum_kg_m_s'],
        max_power_W=values['max_power_W'],
        skin_active_region=(GAUGE_SKIN_REGION if values['skin_region'] == 'gauge'
                            and values['link'] == 'soft'
                            and SCENARIOS[values['scenario']].skin_node_prefix else None),
        skin_merge_inactive=values['skin_region'] == 'gauge',
    )
