"""The collision controller of the ``admittance_controller`` node, as a plain class (no rclpy).

It joins the pieces of :mod:`tactile_arm.control` the way the node does, so the node stays a thin
adapter and a batch experiment can drive the same code in-process:

- inputs, each stamped with the controller's time t (the sim time of the latest
  ``/joint_states``): :meth:`joint_state` (q, qd, the drive torque ``effort``), the operator's
  command :meth:`operator_command` (qd_c, Eq. 6), the contact estimate :meth:`contact_estimate`
  (F_c on the arm and x_c, world frame) and optional :meth:`joint_torques` (``/joint_torques``);
- :meth:`command` at each control step: the contact input (``estimate``: tau_c = J_c^T F_c with
  J_c from the MJCF at x_c, Eq. 4; ``observer``: the tau-observer's residual and its own
  detection, Sec. IV-C), the strategy (``reactive`` Eqs. 3-6, ``stop``, ``none``), the fail-safe
  (:mod:`.fail_safe`) -> the joint velocity command qd_d.

Decisions:

- **Operator silence**: no qd_c for ``operator_timeout_s`` -> qd_c = 0 (a dead operator link
  never keeps the arm going). A non-finite qd_c also sets qd_c = 0 (refused, counted).
- **Contact estimate**: the latest good wrench with the latest good point; a non-finite one is
  refused and does not count as a sign of life (:mod:`.fail_safe`). While the fail-safe holds,
  the strategy is not updated (its state is frozen, e.g. a latched reaction stays latched) and
  the command is zero.
- **Observer torque**: ``/joint_torques`` when one arrived within ``torque_timeout_s``, else
  ``/joint_states.effort``; a change of source restarts the observer. The observer runs at
  every joint state; it detects on the admittance's driven joints (M_ii > 0) only (the paper's
  observer uses "simplified joint-space dynamics of the robot base").
- **Time**: dt of a control step is the time since the previous one (the last good interval,
  or ``default_period_s``, when there is none), at most ``max_step_s``. Time going backwards
  (the world was reset) restarts everything.
- A non-finite joint state gives a zero command for that step (refused, counted).
- **Trust nothing** (a plausible forgery must not press the arm into what it touches):
  a contact force that pulls on the skin (its component along the arm's outward normal at x_c
  above ``max_pull_ratio`` |F_c|) is refused, no sign of life; an input with two publishers
  (:meth:`CollisionController.input_publishers`, from the node's graph) holds zero velocity
  until one is gone; with ``max_observer_disagreement_Nm`` the tau-observer runs beside the
  estimate, and tau_c (Eq. 4) and its residual r further apart than that on a driven joint for
  ``observer_check_s`` hold zero velocity, with the reason.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from tactile_arm.control.admittance import AdmittanceConfig
from tactile_arm.control.common import ContactInput, ControlOutput, Mode
from tactile_arm.control.contact_model import ArmKinematics
from tactile_arm.control.fail_safe import ContactWatchdog, WatchdogConfig, WatchdogStatus
from tactile_arm.control.momentum_observer import MomentumObserver, MomentumObserverConfig
from tactile_arm.control.strategies import make_strategy, STRATEGY_NAMES

CONTACT_SOURCES = ('estimate', 'observer')
# inf: that check off (a batch's own model)
UNBOUNDED_OK = ('max_estimate_force_N', 'max_point_outside_m', 'max_point_inside_m',
                'safe_speed_m_s', 'max_observer_disagreement_Nm')
NO_PULL_CHECK = 1.0      # max_pull_ratio at which nothing is refused (F_c . n <= |F_c| always)
FAIL_SAFE = 'fail_safe'      # mode while the fail-safe holds the arm (silent estimate, moving)
HOLD = 'hold'                # mode while no fresh estimate and the arm at rest: zero velocity
WAITING = 'waiting'          # mode before the first joint state


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the controller needs besides the model; validated on construction."""

    admittance: AdmittanceConfig
    strategy: str = 'reactive'
    contact_source: str = 'estimate'
    observer_gain: float = 50.0          # K_O (1/s)
    observer_threshold: float = 2.0      # N m on each driven joint
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    operator_timeout_s: float = 0.03
    torque_timeout_s: float = 0.05
    default_period_s: float = 0.002
    max_step_s: float = 0.05
    # what a contact estimate may be (refused beyond, like NaN: no sign of life)
    max_estimate_age_s: float = 0.1      # |stamp - t|: stale, or from the future
    max_estimate_force_N: float = math.inf   # |F_c| beyond what the sensing can report
    max_point_outside_m: float = 0.01    # x_c beyond the arm's surface at rest
    max_point_inside_m: float = 0.03     # x_c deeper than the skin can be pressed in
    max_pull_ratio: float = 0.0          # F_c . n / |F_c| at x_c (n: the outward normal): a
    #                                      contact pushes; beyond this it pulls on the skin
    safe_speed_m_s: float = 0.25         # the reaction's speed at x_c (ISO 10218-1 reduced;
    #                                      the estimate's x_c: not for the tau-observer)
    # the estimate against the tau-observer on the joint torques (inf: not checked): tau_c
    # (Eq. 4) and the residual r further apart than this on a driven joint, for longer than
    # observer_check_s, hold the arm
    max_observer_disagreement_Nm: float = math.inf
    observer_check_s: float = 0.1

    def __post_init__(self) -> None:
        if not isinstance(self.admittance, AdmittanceConfig):
            raise ValueError('admittance must be an AdmittanceConfig')
        if self.strategy not in STRATEGY_NAMES:
            raise ValueError(f'strategy must be one of {STRATEGY_NAMES}, got {self.strategy!r}')
        if self.contact_source not in CONTACT_SOURCES:
            raise ValueError(f'contact_source must be one of {CONTACT_SOURCES}, '
                             f'got {self.contact_source!r}')
        for name in ('observer_gain', 'observer_threshold', 'operator_timeout_s',
                     'torque_timeout_s', 'default_period_s', 'max_step_s', 'max_estimate_age_s',
                     'max_estimate_force_N', 'max_point_outside_m', 'max_point_inside_m',
                     'safe_speed_m_s', 'max_observer_disagreement_Nm'):
            value = getattr(self, name)
            if not (value > 0.0 and (math.isfinite(value) or name in UNBOUNDED_OK)):
                raise ValueError(f'{name} must be finite and > 0, got {value}')
        if not (math.isfinite(self.observer_check_s) and self.observer_check_s >= 0.0):
            raise ValueError(f'observer_check_s must be finite and >= 0, got '
                             f'{self.observer_check_s}')
        if not -1.0 <= self.max_pull_ratio <= NO_PULL_CHECK:
            raise ValueError(f'max_pull_ratio must be in [-1, 1], got {self.max_pull_ratio}')
        if self.observing and not np.any(self.admittance.driven):
            raise ValueError('the tau-observer (contact_source observer, or the estimate\'s '
                             'check max_observer_disagreement_Nm) works on the driven joints '
                             '(inertia > 0), but no joint has a virtual inertia')

    @property
    def observing(self) -> bool:
        """Whether the tau-observer runs: the contact source, or the estimate's check."""
        return (self.contact_source == 'observer'
                or (self.contact_source == 'estimate'
                    and math.isfinite(self.max_observer_disagreement_Nm)))

    def observer_config(self) -> MomentumObserverConfig:
        """K_O on every joint; the threshold on the driven joints, the others ignored (inf)."""
        n = self.admittance.n_joints
        threshold = np.where(self.admittance.driven, self.observer_threshold, math.inf)
        return MomentumObserverConfig(gain=(self.observer_gain,) * n,
                                      threshold=tuple(threshold))


@dataclass(frozen=True)
class ControllerStep:
    """One control step's command and why."""

    joint_velocity: np.ndarray      # qd_d (n,), always finite
    mode: str                       # a Mode value, 'fail_safe', 'hold' or 'waiting'
    external_torque: np.ndarray     # tau_c used (n,)
    contact_force: float            # f_c (N; 0 for the observer)
    engaged: bool                   # reacting to a contact (reactive or stopped)
    fail_safe: Optional[WatchdogStatus] = None
    reason: str = ''


def _finite(*arrays) -> bool:
    for a in arrays:
        if not np.isfinite(a).all():
            return False
    return True


class CollisionController:
    """Operator command + contact estimate + strategy + fail-safe -> joint velocity command."""

    def __init__(self, config: ControllerConfig, kinematics: ArmKinematics) -> None:
        if config.admittance.n_joints != kinematics.n:
            raise ValueError(f'the admittance has {config.admittance.n_joints} joints, the '
                             f'model {kinematics.n} ({", ".join(kinematics.joints)})')
        self.kinematics = kinematics
        self.n = kinematics.n
        self.observer = None
        self._crowded: Dict[str, Tuple[int, Tuple[str, ...]]] = {}   # topic -> (count, who)
        self.configure(config)

    # -- configuration -----------------------------------------------------------------------

    def configure(self, config: ControllerConfig) -> None:
        """Take a new config; the strategy and observer restart (the inputs are kept)."""
        if config.admittance.n_joints != self.n:
            raise ValueError(f'the admittance must have {self.n} joints')
        self.config = config
        self.strategy = make_strategy(config.strategy, config.admittance)
        self.observer = MomentumObserver(config.observer_config())
        if not hasattr(self, 'watchdog'):
            self.watchdog = ContactWatchdog(config.watchdog)
            self._reset_inputs()
        else:
            self.watchdog.config = config.watchdog
        self._torque_source = 'joint_states'
        self._observed = None
        self._t_observed: Optional[float] = None
        self._last_output: Optional[ControlOutput] = None
        self._disagreeing_since: Optional[float] = None    # t the estimate left the observer
        self.disagreement_Nm = 0.0      # max |tau_c - r| on the driven joints, last step

    def _reset_inputs(self) -> None:
        n = self.n
        self._t: Optional[float] = None          # time of the latest joint state
        self._q = np.zeros(n)
        self._qd = np.zeros(n)
        self._state_ok = False
        self._qd_c = np.zeros(n)
        self._t_operator: Optional[float] = None
        self._operator_silent = False
        self.operator_silences = 0      # times a live operator went silent past the timeout
        self._force = np.zeros(3)
        self._point = np.zeros(3)
        self._point_ok = False
        self._off_surface_m = 0.0       # the distance of the last point refused off the surface
        self._pull_ratio = 0.0          # F_c . n / |F_c| of the last force refused as a pull
        self._tau_sensor = np.zeros(n)
        self._t_torque: Optional[float] = None
        self._t_command: Optional[float] = None
        self._period = self.config.default_period_s

    def reset(self) -> None:
        """Forget everything: inputs, strategy, observer, fail-safe."""
        self.configure(self.config)
        self.watchdog.reset()
        self._reset_inputs()

    def clear(self) -> Optional[str]:
        """Release a latched reaction (the operator acknowledges), or the reason it is
        refused: the contact is still there (f_c >= eps_c, or the tau-observer's threshold),
        so the reaction would only engage again, or the operator would push back in."""
        if self._t is not None:
            contact = self._contact_input()
            eps_c = self.config.admittance.eps_c
            if contact.is_detected(eps_c):
                if contact.detected is not None:
                    return 'the contact is still there (the tau-observer detects it)'
                return (f'the contact is still there: f_c = {contact.contact_force:.3g} N >= '
                        f'eps_c = {eps_c:.3g} N')
        self.strategy.clear()
        return None

    # -- inputs ------------------------------------------------------------------------------

    @property
    def time(self) -> Optional[float]:
        return self._t

    @property
    def last_off_surface_m(self) -> float:
        """The surface distance (m) of the last contact point refused as off the surface."""
        return self._off_surface_m

    @property
    def last_pull_ratio(self) -> float:
        """F_c . n / |F_c| of the last contact force refused as pulling on the skin."""
        return self._pull_ratio

    @property
    def torque_source(self) -> str:
        return self._torque_source

    @property
    def residual(self) -> np.ndarray:
        return self.observer.residual

    def _now(self) -> float:
        return self._t if self._t is not None else 0.0

    def input_publishers(self, topic: str, count: int, who: Sequence[str] = ()) -> bool:
        """How many publishers an input the controller acts on has now (``who``: their names,
        as far as the graph knows them); True when more than one. One stream from two sources
        cannot be told apart message by message (a second driver, a second operator, a forger
        beside the estimator): the node refuses that topic's messages and every command is
        zero, the strategy frozen, until one of them is gone."""
        if count > 1:
            self._crowded[topic] = (int(count), tuple(who))
            return True
        self._crowded.pop(topic, None)
        return False

    def publishers_of(self, topic: str) -> Tuple[str, ...]:
        """The names given for a crowded input's publishers (() if it is not crowded)."""
        return self._crowded.get(topic, (0, ()))[1]

    def crowded_inputs(self) -> str:
        """The inputs with more than one publisher, in words ('' when none)."""
        return '; '.join(
            f'{topic} has {count} publishers'
            + (f' ({", ".join(who)})' if who else '')
            for topic, (count, who) in sorted(self._crowded.items()))

    def operator_command(self, qd_c: Sequence[float]) -> Optional[str]:
        """The operator's qd_c, received now; None, or 'wrong_length' / 'non_finite'."""
        qd_c = np.asarray(qd_c, dtype=float).reshape(-1)
        if qd_c.size != self.n:
            return 'wrong_length'
        self._t_operator = self._now()
        if not _finite(qd_c):
            self._qd_c = np.zeros(self.n)   # refused: the operator's input is lost -> stop
            return 'non_finite'
        self._qd_c = qd_c
        return None

    def estimate_refusal(self, stamp: Optional[float]) -> Optional[str]:
        """Why an estimate stamped ``stamp`` (s, the joint states' clock) is refused: 'stale'
        or 'future' (more than ``max_estimate_age_s`` from the controller's time t), or
        'no_joint_state' (no time to judge it by yet); None if it is current."""
        if stamp is None:
            return None
        if self._t is None:
            return 'no_joint_state'
        if not math.isfinite(stamp):
            return 'non_finite'
        age = self._t - stamp
        if age > self.config.max_estimate_age_s:
            return 'stale'
        if -age > self.config.max_estimate_age_s:
            return 'future'
        return None

    def contact_estimate(self, force: Sequence[float], wall: Optional[float] = None,
                         stamp: Optional[float] = None) -> Optional[str]:
        """F_c on the arm (world), received now (``wall``: the wall-clock time, see
        :mod:`.fail_safe`), measured at ``stamp`` (s; None: not checked); None, or why it is
        refused: 'non_finite', 'stale', 'future', 'no_joint_state', 'implausible_force'
        (|F_c| above ``max_estimate_force_N``), 'pulls_on_skin' (F_c points out of the arm's
        surface at the latest good x_c: its component along the outward normal is more than
        ``max_pull_ratio`` |F_c|; a contact can only push). A refused estimate is no sign of
        life."""
        force = np.asarray(force, dtype=float).reshape(3)
        if not _finite(force):
            return 'non_finite'
        reason = self.estimate_refusal(stamp)
        if reason is not None:
            return reason
        magnitude = float(np.linalg.norm(force))
        if magnitude > self.config.max_estimate_force_N:
            return 'implausible_force'
        if magnitude > 0.0 and self.config.max_pull_ratio < NO_PULL_CHECK and self._point_ok:
            # a contact pushes on the arm: F_c into the surface at x_c, never out of it
            ratio = float(force @ self.kinematics.surface_normal(self._q, self._point))
            ratio /= magnitude
            if ratio > self.config.max_pull_ratio:
                self._pull_ratio = ratio
                return 'pulls_on_skin'
        self._force = force
        self.watchdog.heard(self._now(), wall)
        return None

    def contact_point(self, point: Sequence[float], stamp: Optional[float] = None
                      ) -> Optional[str]:
        """x_c (world), received now, measured at ``stamp``; None, or why it is refused (the
        previous good point is kept): 'non_finite', 'stale', 'future', 'no_joint_state',
        'off_surface' (farther than ``max_point_outside_m`` outside the arm's surface at rest,
        or deeper than ``max_point_inside_m`` inside it, at the latest joint positions)."""
        point = np.asarray(point, dtype=float).reshape(3)
        if not _finite(point):
            return 'non_finite'
        reason = self.estimate_refusal(stamp)
        if reason is not None:
            return reason
        cfg = self.config
        if math.isfinite(cfg.max_point_outside_m) or math.isfinite(cfg.max_point_inside_m):
            if not self._state_ok:
                return 'no_joint_state'
            d = self.kinematics.surface_distance(self._q, point)
            if d > cfg.max_point_outside_m or d < -cfg.max_point_inside_m:
                self._off_surface_m = d
                return 'off_surface'
        self._point = point
        self._point_ok = True
        return None

    def joint_torques(self, tau: Sequence[float]) -> Optional[str]:
        """Measured joint torques (``/joint_torques``), received now; None or a refusal."""
        tau = np.asarray(tau, dtype=float).reshape(-1)
        if tau.size != self.n:
            return 'wrong_length'
        if not _finite(tau):
            return 'non_finite'
        self._tau_sensor = tau
        self._t_torque = self._now()
        return None

    def joint_state(self, t: float, q: Sequence[float], qd: Sequence[float],
                    effort: Optional[Sequence[float]] = None) -> Optional[str]:
        """The arm's state at time t; None, or 'non_finite' / 'time_reset' (all restarted)."""
        reason = None
        if self._t is not None and t < self._t - 1e-9:
            self.reset()
            reason = 'time_reset'
        q = np.asarray(q, dtype=float).reshape(self.n)
        qd = np.asarray(qd, dtype=float).reshape(self.n)
        self._t = float(t)
        if not (math.isfinite(self._t) and _finite(q, qd)):
            self._state_ok = False
            return 'non_finite'
        self._q, self._qd, self._state_ok = q, qd, True
        if self.config.observing and (
                self._t_observed is None or self._t > self._t_observed):   # not on a repeat
            reason = self._observe(q, qd, effort) or reason
        return reason

    def _observe(self, q: np.ndarray, qd: np.ndarray, effort: Optional[Sequence[float]]
                 ) -> Optional[str]:
        fresh = (self._t_torque is not None
                 and self._t - self._t_torque <= self.config.torque_timeout_s)
        source = 'joint_torques' if fresh else 'joint_states'
        if source != self._torque_source:
            self.observer.reset()
            self._t_observed = None
            self._torque_source = source
        if source == 'joint_torques':
            tau_m = self._tau_sensor
        else:
            if effort is None or len(effort) != self.n:
                self._observed = None
                return 'no_effort'
            tau_m = np.asarray(effort, dtype=float)
        mass, bias = self.kinematics.dynamics(q, qd)
        dt = self._t - self._t_observed if self._t_observed is not None else 0.0
        out = self.observer.update(q, qd, tau_m, dt, mass_matrix=mass, bias=bias)
        self._t_observed = self._t
        self._observed = out if out.ok else None
        return None if out.ok or out.reason == 'initialised' else 'non_finite'

    # -- the control step --------------------------------------------------------------------

    def operator_velocity(self) -> np.ndarray:
        """qd_c now: the latest command, or zero if the operator is silent."""
        silent = (self._t_operator is None
                  or self._now() - self._t_operator > self.config.operator_timeout_s)
        if silent and not self._operator_silent and self._t_operator is not None:
            self.operator_silences += 1
        self._operator_silent = silent
        return np.zeros(self.n) if silent else self._qd_c

    def operator_age(self) -> float:
        """s since the operator's last command (inf if none yet)."""
        return math.inf if self._t_operator is None else self._now() - self._t_operator

    def _contact_input(self) -> ContactInput:
        if self.config.contact_source == 'observer':
            if self._observed is None:
                return ContactInput.none(self.n)
            return self._observed.as_contact_input(0.0)
        tau_c = self.kinematics.external_torque(self._q, self._force, self._point)  # Eq. 4
        return ContactInput(tau_c, float(np.linalg.norm(self._force)))

    def command(self, wall: Optional[float] = None) -> ControllerStep:
        """The joint velocity command for the latest joint state (``wall``: the wall-clock
        time, for the fail-safe; None in a batch run)."""
        n = self.n
        zero = np.zeros(n)
        if self._t is None:
            return ControllerStep(zero, WAITING, zero, 0.0, False, None, 'no joint state yet')
        t = self._t
        if self._t_command is not None and t > self._t_command:
            dt = min(t - self._t_command, self.config.max_step_s)
            self._period = dt
        else:
            dt = self._period
        self._t_command = t
        if not self._state_ok:
            return ControllerStep(zero, Mode.REFUSED.value, zero, 0.0, self.strategy.engaged,
                                  None, 'non-finite joint state: holding zero velocity')
        if self._crowded:
            return ControllerStep(zero, Mode.REFUSED.value, zero, 0.0, self.strategy.engaged,
                                  None, f'{self.crowded_inputs()}: holding zero velocity until '
                                  'one is gone')
        qd_c = self.operator_velocity()
        if self.config.contact_source == 'estimate':
            last = self._last_output
            demand = last.joint_velocity if (last is not None and last.engaged) else qd_c
            status = self.watchdog.check(t, self._qd, demand, wall)
            if status.hold:
                mode = FAIL_SAFE if status.tripped else HOLD
                if mode == HOLD and self.strategy.mode is Mode.STOPPED:
                    # the control stop is latched and commands zero as the hold does: a
                    # silent estimate while stopped (the arm at rest) stays 'stopped', so the
                    # mode does not alternate stopped/hold as estimates come and go
                    mode = Mode.STOPPED.value
                return ControllerStep(zero, mode, zero, 0.0, self.strategy.engaged, status,
                                      status.message)
        contact = self._contact_input()
        disagreement = self._observer_disagreement(t, contact)
        if disagreement:
            return ControllerStep(zero, Mode.REFUSED.value, zero, 0.0, self.strategy.engaged,
                                  None, disagreement)
        out = self.strategy.update(self._q, self._qd, qd_c, contact, dt)
        self._last_output = out
        reason = out.reason
        qd_d = out.joint_velocity
        if (out.engaged and math.isfinite(self.config.safe_speed_m_s) and self._point_ok
                and self.config.contact_source == 'estimate'):
            qd_d, limited = self._safe_speed(qd_d)
            if limited and not reason:
                reason = limited
        if reason and contact.detected is not None and out.engaged:
            r = np.abs(contact.external_torque)
            j = int(np.argmax(np.where(self.config.admittance.driven, r, -1.0)))
            reason = (f'{out.mode.value}: tau-observer |r_{j + 1}| = {r[j]:.3g} N m >= '
                      f'{self.config.observer_threshold:.3g} N m')
        return ControllerStep(qd_d, out.mode.value, out.external_torque,
                              out.contact_force, out.engaged, None, reason)

    def _observer_disagreement(self, t: float, contact: ContactInput) -> str:
        """Why the estimate is not trusted now, or '': its tau_c (Eq. 4) and the tau-observer's
        residual r, an independent estimate of tau_ext from the joint torques, further apart
        than ``max_observer_disagreement_Nm`` on a driven joint for ``observer_check_s``."""
        cfg = self.config
        if not (cfg.contact_source == 'estimate' and cfg.observing):
            return ''
        if self._observed is None:          # no residual yet (the observer's first sample)
            self._disagreeing_since = None
            return ''
        r = self.observer.residual
        gap = np.where(cfg.admittance.driven, np.abs(contact.external_torque - r), 0.0)
        j = int(np.argmax(gap))
        self.disagreement_Nm = float(gap[j])
        if self.disagreement_Nm <= cfg.max_observer_disagreement_Nm:
            self._disagreeing_since = None
            return ''
        if self._disagreeing_since is None:
            self._disagreeing_since = t
        if t - self._disagreeing_since < cfg.observer_check_s - 1e-9:
            return ''
        return (f'the contact estimate disagrees with the tau-observer on joint {j + 1}: tau_c '
                f'= {contact.external_torque[j]:.3g} N m, r = {r[j]:.3g} N m (more than '
                f'{cfg.max_observer_disagreement_Nm:g} N m apart for '
                f'{t - self._disagreeing_since:.3f} s): holding zero velocity')

    def _safe_speed(self, qd_d: np.ndarray) -> tuple:
        """qd_d scaled so that x_c (the latest good contact point) moves at most
        ``safe_speed_m_s`` (ISO 10218-1's reduced speed), and why, or '' when it was within.
        The tau-observer knows no contact point: its reaction is bounded by the joints'
        ``velocity_limit`` only."""
        point = self._point
        speed = float(np.linalg.norm(self.kinematics.contact_jacobian(self._q, point) @ qd_d))
        if speed <= self.config.safe_speed_m_s:
            return qd_d, ''
        scale = self.config.safe_speed_m_s / speed
        return qd_d * scale, (f'reaction limited to the safe speed {self.config.safe_speed_m_s:g} '
                              f'm/s at the contact ({speed:.3g} m/s asked)')
