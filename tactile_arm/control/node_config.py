"""Parameters of the ``admittance_controller`` and ``teleop`` nodes (specs with ranges) and their
mapping to the control layer's configs. Pure: no rclpy.

Per-parameter ranges are in the specs; the cross-parameter rules (one M, C, K entry per joint of
the scenario, a joint with M_ii = 0 has C_ii = K_ii = 0, ...) are checked by building the
configs: :func:`check_controller_params` gives the reason a set of values is refused, so the
node refuses it at start and at run time alike.
"""

import math
from pathlib import Path
from typing import Any, List, Mapping, Optional, Union

from tactile_arm.control.admittance import (
    AdmittanceConfig, FEEDBACK_MODES, PAPER_DAMPING, PAPER_EPS_C, PAPER_INERTIA,
    RELEASE_POLICIES, UNDRIVEN_POLICIES)
from tactile_arm.control.controller import CONTACT_SOURCES, ControllerConfig
from tactile_arm.control.fail_safe import WatchdogConfig
from tactile_arm.control.strategies import STRATEGY_NAMES
from tactile_arm.control.teleop_profiles import constant_speed, load_profile, VelocityProfile
from tactile_arm.params import DIAGNOSTICS_PERIOD, ParamSpec
from tactile_arm.scheduling import thread_priority_spec
from tactile_arm.resources import share_dir
from tactile_arm.sim.world import SCENARIOS

UR_MAX_VELOCITY = 3.14159   # rad/s, the UR5e's joint speed limit (180 deg/s)

ADMITTANCE_CONTROLLER_PARAMS = (
    ParamSpec('scenario', 'ur5e_taclink', 'MJCF scenario whose model gives J_c (as the driver)',
              choices=tuple(sorted(SCENARIOS)), read_only=True),
    ParamSpec('link', 'soft', 'Extended link of ur5e_taclink: soft TacLink or the stiff pipe',
              choices=('soft', 'stiff'), read_only=True),
    ParamSpec('contact_body', 'taclink',
              'Body of the MJCF the contact point is fixed to (J_c); auto: the arm body nearest '
              'to the contact point (a skin on several links, whole_arm_4dof)', read_only=True),
    ParamSpec('strategy', 'reactive',
              'reactive: admittance (Eqs. 3-6); stop: halt on contact; none: pass-through',
              choices=STRATEGY_NAMES),
    ParamSpec('inertia', [PAPER_INERTIA, 0.0, 0.0, 0.0, 0.0, 0.0],
              'Diagonal of the virtual inertia M (Eq. 3), one per joint; 0: joint not driven',
              min_value=0.0, max_value=1000.0),
    ParamSpec('damping', [PAPER_DAMPING, 0.0, 0.0, 0.0, 0.0, 0.0],
              'Diagonal of the virtual damping C (Eq. 3), one per joint (the paper: c = 5)',
              min_value=0.0, max_value=1000.0),
    ParamSpec('stiffness', [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
              'Diagonal of the virtual stiffness K (Eq. 3), one per joint (the paper: 0)',
              min_value=0.0, max_value=10000.0),
    ParamSpec('eps_c', PAPER_EPS_C,
              'Contact threshold eps_c on f_c in N (Eq. 6; the paper\'s TacLink senses from '
              '~0.4 N; config/ sets the sim skin\'s recognised force)',
              min_value=0.001, max_value=100.0),
    ParamSpec('velocity_limit', UR_MAX_VELOCITY, 'Limit on every commanded joint velocity, rad/s',
              min_value=0.001, max_value=10.0),
    ParamSpec('feedback', 'desired',
              'Velocity and position in Eq. 3: desired (virtual state) or measured (encoders)',
              choices=FEEDBACK_MODES),
    ParamSpec('undriven', 'hold',
              'Joints with M_ii = 0 during a reaction: hold qd_c(t0) (Eq. 6) or zero',
              choices=UNDRIVEN_POLICIES),
    ParamSpec('release', 'latched',
              'End of the reactive mode: latched (until ~/clear), settled, command, immediate',
              choices=RELEASE_POLICIES),
    ParamSpec('release_hold', 0.1, 'settled/command release: s below eps_c first',
              min_value=0.0, max_value=10.0),
    ParamSpec('settle_velocity', 0.001, 'settled release: |qd_d| at most this (rad/s)',
              min_value=0.0, max_value=1.0),
    ParamSpec('command_tolerance', 0.01,
              'command release: operator command changed from qd_c(t0) by more (rad/s)',
              min_value=0.0, max_value=10.0),
    ParamSpec('contact_source', 'estimate',
              'estimate: /contact/wrench + /contact/point; observer: tau-observer on the joint '
              'torques (the stiff link, Sec. IV-C)', choices=CONTACT_SOURCES),
    ParamSpec('contact_rate_hz', 100.0, 'Expected rate of the contact estimate (fail-safe)',
              min_value=1.0, max_value=10000.0),
    ParamSpec('contact_timeout_periods', 3.0,
              'Fail-safe: estimate silent for more periods than this while moving -> stop',
              min_value=1.0, max_value=100.0),
    ParamSpec('moving_velocity', 0.01, 'Fail-safe: the arm moves above this joint speed (rad/s)',
              min_value=0.0, max_value=1.0),
    ParamSpec('observer_gain', 50.0, 'tau-observer gain K_O (1/s): residual time constant 1/K_O',
              min_value=0.1, max_value=10000.0),
    ParamSpec('observer_threshold_Nm', 2.0,
              'tau-observer contact threshold on |r_i| of the driven joints (N m)',
              min_value=0.001, max_value=1000.0),
    ParamSpec('max_estimate_age_s', 0.1,
              'A contact estimate (wrench or point) stamped more than this from the latest '
              'joint state (older: stale; newer: from the future) is refused, no sign of life '
              '(the estimator\'s max_input_age_s)', min_value=0.001, max_value=10.0),
    ParamSpec('max_estimate_force_N', 150.0,
              'A contact force above what the sensing can report is refused (the TacLink: '
              'alpha_f at the bone, 1.3 N; the taxel skin: above the protective stop)',
              min_value=0.01, max_value=100000.0),
    ParamSpec('max_point_outside_m', 0.01,
              'A contact point farther than this outside the arm\'s surface (its collision '
              'geoms at rest, at the latest joint positions) is refused',
              min_value=0.0005, max_value=10.0),
    ParamSpec('max_point_inside_m', 0.03,
              'A contact point deeper than this inside the arm\'s surface (the skin pressed in) '
              'is refused', min_value=0.0005, max_value=10.0),
    ParamSpec('max_pull_ratio', 0.0,
              'A contact force pulls on the skin, which no contact can do, when its component '
              'along the arm\'s outward surface normal at the contact point is more than this '
              'fraction of |F|: refused and counted (0: any outward component; 1: not checked). '
              'The estimates of the shipped skins lie at -0.71 or below (docs/control.md)',
              min_value=-1.0, max_value=1.0),
    ParamSpec('max_observer_disagreement_Nm', 0.0,
              'The contact estimate against the tau-observer on the joint torques (an '
              'independent estimate of tau_ext): tau_c = J_c^T F_c (Eq. 4) and the residual r '
              'further apart than this on a driven joint, for observer_check_s, hold the arm at '
              'zero velocity with the reason (0: not checked, no observer run)',
              min_value=0.0, max_value=1000.0),
    ParamSpec('observer_check_s', 0.1,
              'How long the estimate and the tau-observer may disagree before the arm is held '
              '(the estimate\'s latency and the observer\'s 1/K_O lag apart)',
              min_value=0.0, max_value=10.0),
    ParamSpec('safe_speed_m_s', 0.25,
              'The reaction moves the contact point at most this fast (ISO 10218-1\'s reduced '
              'speed, 250 mm/s); the joints\' velocity_limit stays the bound of every command',
              min_value=0.001, max_value=10.0),
    ParamSpec('joint_states_per_command', 1,
              'One command per this many /joint_states (1: every one of the driver\'s 500 Hz)',
              min_value=1, max_value=100),
    ParamSpec('operator_timeout_s', 0.03,
              'No /teleop/joint_velocity for this long (sim s) -> operator command zero: 3 '
              "periods of the teleop's 100 Hz (a lost operator link stops the arm within 3 "
              'command periods)',
              min_value=0.001, max_value=10.0),
    DIAGNOSTICS_PERIOD,
    thread_priority_spec(),
)


def _n_joints(values: Mapping[str, Any]) -> int:
    return len(SCENARIOS[values['scenario']].joints)


def admittance_config(values: Mapping[str, Any]) -> AdmittanceConfig:
    """The AdmittanceConfig of the node's parameter values (ValueError with the reason)."""
    n = _n_joints(values)
    for name in ('inertia', 'damping', 'stiffness'):
        if len(values[name]) != n:
            raise ValueError(f'{name} needs {n} values, one per joint of {values["scenario"]} '
                             f'({", ".join(SCENARIOS[values["scenario"]].joints)}), '
                             f'got {len(values[name])}')
    return AdmittanceConfig(
        inertia=tuple(values['inertia']), damping=tuple(values['damping']),
        stiffness=tuple(values['stiffness']), eps_c=values['eps_c'],
        velocity_limit=values['velocity_limit'], feedback=values['feedback'],
        undriven=values['undriven'], release=values['release'],
        release_hold=values['release_hold'], settle_velocity=values['settle_velocity'],
        command_tolerance=values['command_tolerance'])


def controller_config(values: Mapping[str, Any]) -> ControllerConfig:
    """The ControllerConfig of the node's parameter values (ValueError with the reason)."""
    return ControllerConfig(
        admittance=admittance_config(values), strategy=values['strategy'],
        contact_source=values['contact_source'], observer_gain=values['observer_gain'],
        observer_threshold=values['observer_threshold_Nm'],
        watchdog=WatchdogConfig(expected_rate_hz=values['contact_rate_hz'],
                                timeout_periods=values['contact_timeout_periods'],
                                moving_velocity=values['moving_velocity']),
        operator_timeout_s=values['operator_timeout_s'],
        max_estimate_age_s=values['max_estimate_age_s'],
        max_estimate_force_N=values['max_estimate_force_N'],
        max_point_outside_m=values['max_point_outside_m'],
        max_point_inside_m=values['max_point_inside_m'],
        max_pull_ratio=values['max_pull_ratio'],
        max_observer_disagreement_Nm=(values['max_observer_disagreement_Nm']
                                      if values['max_observer_disagreement_Nm'] > 0.0
                                      else math.inf),
        observer_check_s=values['observer_check_s'],
        safe_speed_m_s=values['safe_speed_m_s'])


def check_controller_params(values: Mapping[str, Any]) -> Optional[str]:
    """None if the values make a valid controller, else the reason they are refused."""
    try:
        controller_config(values)
    except (ValueError, KeyError) as exc:
        return str(exc)
    return None


# --- teleop ------------------------------------------------------------------------------------

TELEOP_MODES = ('scripted', 'interactive', 'master', 'joy')
UR5E_ARM_JOINTS = ('shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,'
                   'wrist_2_joint,wrist_3_joint')
EXPERIMENT_PROFILE = 'toward_fixture_0p2.yaml'
PROFILE_DIR = 'teleop_profiles'

TELEOP_PARAMS = (
    ParamSpec('mode', 'scripted',
              'scripted: a joint-velocity profile from profile_file; interactive: keys in the '
              'terminal (needs a tty on stdin); master: follow /master/joint_states (a leader '
              'arm); joy: a gamepad\'s /joy (sensor_msgs/Joy) through joy_config',
              choices=TELEOP_MODES, read_only=True),
    ParamSpec('profile_file', '',
              'Scripted profile YAML: a path, or a name in config/teleop_profiles/ (e.g. '
              f'{EXPERIMENT_PROFILE}); empty: hold still; a change restarts the profile'),
    ParamSpec('rate_hz', 100.0, 'Rate of /teleop/joint_velocity, on the node clock (the '
              'system clock; sim time with use_sim_time); an operator\'s input needs at most '
              '100 Hz', min_value=1.0, max_value=5000.0, read_only=True),
    ParamSpec('n_joints', 6, 'Joints of the command (a profile must have as many)',
              min_value=1, max_value=12, read_only=True),
    ParamSpec('jog_joint', 0, 'Interactive: the joint jogged at start (0-based; 0 = joint 1)',
              min_value=0, max_value=11),
    ParamSpec('jog_speed', 0.2, 'Interactive: jog speed (rad/s)',
              min_value=0.0, max_value=UR_MAX_VELOCITY),
    ParamSpec('jog_speed_step', 0.05, 'Interactive: speed change per [ or ] key (rad/s)',
              min_value=0.001, max_value=1.0),
    ParamSpec('max_jog_speed', 1.0, 'The highest operator speed: the interactive jog, and '
              'each joint of the master and joy commands (rad/s)',
              min_value=0.01, max_value=UR_MAX_VELOCITY),
    ParamSpec('joints', UR5E_ARM_JOINTS,
              'Master: the arm\'s joints in /joint_states, in command order (n_joints of them)',
              read_only=True),
    ParamSpec('master_joints', '',
              'Master: the leader\'s joints in /master/joint_states, in command order; empty: '
              'the same names as joints', read_only=True),
    ParamSpec('master_scale', [1.0] * 6,
              'Master: q_t = master_scale q_m + master_offset, joint by joint (n_joints values)',
              min_value=-10.0, max_value=10.0, read_only=True),
    ParamSpec('master_offset', [0.0] * 6, 'Master: offset of the mapping (rad, n_joints values)',
              min_value=-6.3, max_value=6.3, read_only=True),
    ParamSpec('master_gain', 10.0,
              'Master: proportional gain on the tracking error q_t - q (1/s), with the '
              'master\'s velocity as feed-forward', min_value=0.1, max_value=100.0),
    ParamSpec('input_timeout_s', 0.1,
              'Master, joy: an input silent for longer than this commands zero velocity (s)',
              min_value=0.01, max_value=1.0, read_only=True),
    ParamSpec('joy_config', 'teleop_joy.yaml',
              'Joy: axes -> joint velocities, the deadman and resume buttons (a path, or a name '
              'in the package config/)', read_only=True),
    ParamSpec('status_rate_hz', 5.0,
              'Rate of the operator status line (contact force) in the terminal; 0: off',
              min_value=0.0, max_value=50.0),
    DIAGNOSTICS_PERIOD,
)


def profile_search_dirs() -> List[Path]:
    """Where a bare profile name is looked for: the working directory, then the package's
    config/teleop_profiles (installed share directory, then the source tree)."""
    dirs = [Path.cwd()]
    try:
        dirs.append(share_dir() / 'config' / PROFILE_DIR)
    except FileNotFoundError:
        pass
    source = Path(__file__).resolve().parents[2] / 'config' / PROFILE_DIR
    if source not in dirs:
        dirs.append(source)
    return dirs


def resolve_profile(name: Union[str, Path]) -> Path:
    """The profile file for a path or a bare name (FileNotFoundError naming where it looked)."""
    if not str(name).strip():
        raise FileNotFoundError('profile_file is empty: give a profile YAML (e.g. '
                                f'{EXPERIMENT_PROFILE})')
    path = Path(name).expanduser()
    if path.is_absolute():
        if path.is_file():
            return path
        raise FileNotFoundError(f'no profile file {path}')
    dirs = profile_search_dirs()
    for d in dirs:
        if (d / path).is_file():
            return d / path
    shipped = sorted({p.name for d in dirs[1:] if d.is_dir() for p in d.glob('*.yaml')})
    raise FileNotFoundError(f'no profile {str(name)!r} in {", ".join(map(str, dirs))}; '
                            f'shipped: {", ".join(shipped) or "none"}')


def teleop_profile(values: Mapping[str, Any]) -> VelocityProfile:
    """Load and check the scripted profile of the teleop parameters (ValueError/FileNotFound);
    an empty ``profile_file`` holds still (zero velocity for ever)."""
    if not values['profile_file'].strip():
        return constant_speed(0.0, values['n_joints'], name='hold_still')
    profile = load_profile(resolve_profile(values['profile_file']))
    if profile.n_joints != values['n_joints']:
        raise ValueError(f'profile {values["profile_file"]} has {profile.n_joints} joints, '
                         f'n_joints is {values["n_joints"]}')
    return profile


def check_teleop_params(values: Mapping[str, Any]) -> Optional[str]:
    """None if the teleop values are usable, else the reason they are refused."""
    if values['jog_joint'] >= values['n_joints']:
        return f'jog_joint={values["jog_joint"]} must be below n_joints={values["n_joints"]}'
    if values['jog_speed'] > values['max_jog_speed']:
        return f'jog_speed={values["jog_speed"]} is above max_jog_speed={values["max_jog_speed"]}'
    if values['mode'] == 'scripted':
        try:
            teleop_profile(values)
        except (ValueError, FileNotFoundError, OSError) as exc:
            return f'profile_file: {exc}'
    n = values['n_joints']
    if values['mode'] == 'master':
        for key in ('master_scale', 'master_offset'):
            if len(values[key]) != n:
                return f'{key} needs n_joints={n} values, got {len(values[key])}'
        for key in ('joints', 'master_joints'):
            names = [j for j in str(values[key]).split(',') if j.strip()]
            if names and len(names) != n:
                return f'{key} needs n_joints={n} names, got {len(names)}'
        if not str(values['joints']).strip():
            return 'joints: the arm\'s joints are needed to follow a master'
    if values['mode'] == 'joy':
        try:
            joy_mapping(values)
        except (ValueError, FileNotFoundError) as exc:
            return f'joy_config: {exc}'
    return None


def joy_mapping(values: Mapping[str, Any]):
    """The gamepad mapping of ``joy_config`` (a path, or a name in the package config/),
    checked against ``n_joints``; ValueError / FileNotFoundError with the reason."""
    from tactile_arm.control.teleop_inputs import JoyMapping
    name = str(values['joy_config'])
    path = Path(name).expanduser()
    if not path.is_absolute() and not path.is_file():
        path = share_dir() / 'config' / name
    if not path.is_file():
        raise FileNotFoundError(f'no joy config {name!r} (looked at {path})')
    mapping = JoyMapping.load(path)
    mapping.check(values['n_joints'])
    return mapping


def status_period(rate_hz: float) -> float:
    """The status line's period (s), inf when off."""
    return 1.0 / rate_hz if rate_hz > 0.0 else math.inf
