"""Kinematic admittance control for collision reaction (paper 001, Sec. III, Eqs. 3, 4, 6).

Eq. 3   qdd_d = M^-1 (tau_c - C qd - K q)
Eq. 4   tau_c = J_c^T F_c
Eq. 6   qd_d = int_{t0}^{t} qdd_d dt + qd_c(t0)   if f_c >= eps_c
        qd_d = qd_c                               otherwise

:class:`AdmittanceRule` is a plain class in the style of ros2_controllers' ``AdmittanceRule``:
``configure(AdmittanceConfig)``, ``reset()``, ``update(q, qd, qd_c, contact, dt)``. Each
``update`` advances the virtual system by ``dt`` with the inputs of this step held constant and
returns the velocity it reaches, so ``k`` reactive updates give qd_d(t0 + k dt).

Decisions, with the paper's lines that support them:

- **Virtual state** (``feedback='desired'``, default). The damping and stiffness of Eq. 3 act on
  the integrated command (qd_d, q_d) started at (qd_c(t0), q(t0)): the arm is treated as a
  virtual mass-spring-damper (Sec. III-A: "treats the robot system as a mass-spring-damper
  system ... with virtual inertia, damping, and stiffness"), and Fig. 7c's command is
  "integrated from the desired joint acceleration". The linear diagonal part is integrated
  exactly (zero-order hold, matrix exponential per joint), so any C/M ratio and any dt are
  stable. ``feedback='measured'`` uses the encoders' (q, qd) in Eq. 3 instead ("the controllers
  could have access to the position and velocity joint states", Sec. III-B), integrated with
  explicit Euler (the measured terms are inputs, not states).
- **Undriven joints** (M_ii = 0; the paper's M = diag(0.15, 0_5), C = diag(c, 0_5), K = 0).
  M^-1 does not exist for them: they get qdd_d,i = 0, so Eq. 6 leaves them at qd_c,i(t0)
  (``undriven='hold'``, default, the literal reading of Eq. 6). ``undriven='zero'`` stops them
  instead. In the paper's experiment only joint 1 moves, so qd_c,i(t0) = 0 for i > 1 and both
  give the same command. A joint with M_ii = 0 must have C_ii = K_ii = 0.
- **End of the reactive mode** (``release``). Default ``'latched'``: once engaged at t0 the
  admittance stays in charge until :meth:`clear` / :meth:`reset`. Sec. III-A: the law "is
  simplified so that the robot ultimately becomes stationary when no external torque is
  applied", which only matters if the law keeps running after the force is gone; the TacLink
  reads 0 below about 5 mm of depth (Sec. IV-A, hysteresis) while the gauge still feels force,
  and the recovery phase of Fig. 7 lasts up to about 900 ms (Table I) while the operator's
  constant-speed command would drive the arm straight back into the fixture. ``'immediate'``
  is Eq. 6 read literally sample by sample; ``'settled'`` releases when f_c < eps_c for
  ``release_hold`` s and every driven |qd_d| <= ``settle_velocity``; ``'command'`` releases when
  f_c < eps_c for ``release_hold`` s and the operator's command has changed from qd_c(t0) by more
  than ``command_tolerance`` (the operator takes over). A new contact after a release starts a
  new t0.
- **Limits and faults**. The virtual velocity and the output are clipped to
  ``velocity_limit`` (which also stops integrator wind-up). A non-finite input or dt <= 0 gives a
  zero command with ``Mode.REFUSED`` and leaves the state untouched.
"""

from dataclasses import dataclass, field
import math
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from tactile_arm.control.common import (
    ArrayLike, as_vector, check_contact, CollisionStrategy, ContactInput, ControlOutput,
    first_non_finite, Mode, refused)

FEEDBACK_MODES = ('desired', 'measured')
UNDRIVEN_POLICIES = ('hold', 'zero')
RELEASE_POLICIES = ('latched', 'settled', 'command', 'immediate')

# Paper 001, Sec. IV-B: M = diag(0.15, 0_5), C = diag(c, 0_5) with c = 5, K = 0, l_f = 0.5 m.
PAPER_INERTIA = 0.15
PAPER_DAMPING = 5.0
# Sec. IV-A: the TacLink recognises forces from about 0.4 N (5 mm of depth, hysteresis).
PAPER_EPS_C = 0.4


def _float_tuple(name: str, value: Union[float, Sequence[float]], n: Optional[int] = None
                 ) -> Tuple[float, ...]:
    """A tuple of floats; a scalar is broadcast to n entries when n is given."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        if n is None:
            raise ValueError(f'{name} must be a list of numbers, got a scalar')
        arr = np.full(n, float(arr))
    arr = arr.reshape(-1)
    if n is not None and arr.size == 1 and n > 1:
        arr = np.full(n, float(arr[0]))
    if n is not None and arr.size != n:
        raise ValueError(f'{name} must have {n} entries (one per joint), got {arr.size}')
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class AdmittanceConfig:
    """Parameters of Eqs. 3-6, validated on construction (ValueError with a reason).

    ``inertia``, ``damping``, ``stiffness`` are the diagonals of M, C, K (one entry per joint;
    stiffness None or empty means K = 0). ``eps_c`` is the switching threshold on f_c in N.
    ``velocity_limit`` (rad/s, scalar or per joint, inf allowed) clips the command.
    ``stiffness_reference`` is the rest position of K (None: q(t0)).
    """

    inertia: Tuple[float, ...]
    damping: Tuple[float, ...]
    stiffness: Optional[Tuple[float, ...]] = None
    eps_c: float = PAPER_EPS_C
    velocity_limit: Union[float, Tuple[float, ...]] = math.inf
    feedback: str = 'desired'
    undriven: str = 'hold'
    release: str = 'latched'
    release_hold: float = 0.1
    settle_velocity: float = 1e-3
    command_tolerance: float = 1e-2
    stiffness_reference: Optional[Tuple[float, ...]] = None

    def __post_init__(self) -> None:
        inertia = _float_tuple('inertia', self.inertia)
        n = len(inertia)
        if n == 0:
            raise ValueError('inertia must have at least one entry')
        damping = _float_tuple('damping', self.damping, n)
        stiffness = (tuple([0.0] * n) if self.stiffness is None or np.size(self.stiffness) == 0
                     else _float_tuple('stiffness', self.stiffness, n))
        limit = _float_tuple('velocity_limit', self.velocity_limit, n)
        reference = (None if self.stiffness_reference is None
                     or np.size(self.stiffness_reference) == 0
                     else _float_tuple('stiffness_reference', self.stiffness_reference, n))
        for name, values in (('inertia', inertia), ('damping', damping),
                             ('stiffness', stiffness)):
            if not all(math.isfinite(v) and v >= 0.0 for v in values):
                raise ValueError(f'{name} entries must be finite and >= 0, got {values}')
        for i, (m, c, k) in enumerate(zip(inertia, damping, stiffness)):
            if m == 0.0 and (c != 0.0 or k != 0.0):
                raise ValueError(f'joint {i} has zero virtual inertia (not driven by the '
                                 f'admittance) but damping {c} / stiffness {k}: set both to 0')
        if not all(v > 0.0 and not math.isnan(v) for v in limit):
            raise ValueError(f'velocity_limit entries must be > 0 (inf allowed), got {limit}')
        if reference is not None and not all(math.isfinite(v) for v in reference):
            raise ValueError('stiffness_reference entries must be finite')
        if not (math.isfinite(self.eps_c) and self.eps_c > 0.0):
            raise ValueError(f'eps_c must be finite and > 0 N, got {self.eps_c}')
        if self.feedback not in FEEDBACK_MODES:
            raise ValueError(f'feedback must be one of {FEEDBACK_MODES}, got {self.feedback!r}')
        if self.undriven not in UNDRIVEN_POLICIES:
            raise ValueError(f'undriven must be one of {UNDRIVEN_POLICIES}, '
                             f'got {self.undriven!r}')
        if self.release not in RELEASE_POLICIES:
            raise ValueError(f'release must be one of {RELEASE_POLICIES}, got {self.release!r}')
        for name in ('release_hold', 'settle_velocity', 'command_tolerance'):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
            object.__setattr__(self, name, value)
        object.__setattr__(self, 'inertia', inertia)
        object.__setattr__(self, 'damping', damping)
        object.__setattr__(self, 'stiffness', stiffness)
        object.__setattr__(self, 'velocity_limit', limit)
        object.__setattr__(self, 'stiffness_reference', reference)
        object.__setattr__(self, 'eps_c', float(self.eps_c))

    @property
    def n_joints(self) -> int:
        return len(self.inertia)

    @property
    def driven(self) -> np.ndarray:
        """Joints driven by the admittance: M_ii > 0 (bool mask, n)."""
        return np.asarray(self.inertia) > 0.0

    @classmethod
    def paper(cls, n_joints: int = 6, damping: float = PAPER_DAMPING,
              inertia: float = PAPER_INERTIA, joint: int = 0, **kwargs: Any
              ) -> 'AdmittanceConfig':
        """Sec. IV-B: M = diag(0.15, 0_5), C = diag(c, 0_5), K = 0 on ``joint`` (the base)."""
        if not 0 <= joint < n_joints:
            raise ValueError(f'joint must be in [0, {n_joints}), got {joint}')
        m = [0.0] * n_joints
        c = [0.0] * n_joints
        m[joint] = inertia
        c[joint] = damping
        return cls(inertia=tuple(m), damping=tuple(c), **kwargs)

    @classmethod
    def from_dict(cls, params: Mapping[str, Any]) -> 'AdmittanceConfig':
        """From a flat mapping (e.g. the node's parameters); unknown keys are refused."""
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(params) - known)
        if unknown:
            raise ValueError(f'unknown admittance parameter(s) {unknown}; known: {sorted(known)}')
        missing = [k for k in ('inertia', 'damping') if k not in params]
        if missing:
            raise ValueError(f'missing admittance parameter(s) {missing}')
        return cls(**dict(params))

    def as_dict(self) -> Dict[str, Any]:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


@dataclass
class AdmittanceState:
    """The rule's memory between updates."""

    mode: Mode = Mode.PASS_THROUGH
    qd_d: np.ndarray = field(default_factory=lambda: np.zeros(0))   # virtual velocity
    q_d: np.ndarray = field(default_factory=lambda: np.zeros(0))    # virtual position
    qd_c_t0: np.ndarray = field(default_factory=lambda: np.zeros(0))  # qd_c(t0), Eq. 6
    q_ref: np.ndarray = field(default_factory=lambda: np.zeros(0))  # rest position of K
    elapsed: float = math.nan        # t - t0 (s) while reactive
    below_elapsed: float = 0.0       # time since f_c fell below eps_c (s) while reactive
    engagements: int = 0             # how many times the reactive mode was entered


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential of a square matrix or a stack of them (scaling and squaring, Taylor)."""
    a = np.asarray(a, dtype=float)
    eye = np.broadcast_to(np.eye(a.shape[-1]), a.shape)
    norm = float(np.max(np.sum(np.abs(a), axis=-2))) if a.size else 0.0
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.0 else 0
    x = a / (2.0 ** squarings)
    result = eye.copy()
    term = eye.copy()
    for k in range(1, 20):
        term = term @ x / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


class AdmittanceRule(CollisionStrategy):
    """The ``reactive`` strategy: Eqs. 3, 4 and 6 with a switch at f_c >= eps_c."""

    name = 'reactive'

    def __init__(self, config: Optional[AdmittanceConfig] = None) -> None:
        self._config: Optional[AdmittanceConfig] = None
        self._state = AdmittanceState()
        self._cache_dt = math.nan
        self._ad = np.zeros((0, 2, 2))
        self._bd = np.zeros((0, 2))
        if config is not None:
            self.configure(config)

    # -- configuration -----------------------------------------------------------------------

    def configure(self, config: AdmittanceConfig) -> None:
        """Take a validated config (parameters may change at run time; the state is reset)."""
        if not isinstance(config, AdmittanceConfig):
            raise ValueError(f'expected an AdmittanceConfig, got {type(config).__name__}')
        self._config = config
        self._m = np.asarray(config.inertia)
        self._c = np.asarray(config.damping)
        self._k = np.asarray(config.stiffness)
        self._driven = config.driven
        self._limit = np.asarray(config.velocity_limit)
        self._cache_dt = math.nan
        self.reset()

    @property
    def config(self) -> AdmittanceConfig:
        if self._config is None:
            raise RuntimeError('AdmittanceRule is not configured')
        return self._config

    @property
    def n_joints(self) -> int:
        return self.config.n_joints

    @property
    def state(self) -> AdmittanceState:
        return self._state

    @property
    def mode(self) -> Mode:
        return self._state.mode

    @property
    def engaged(self) -> bool:
        return self._state.mode is Mode.REACTIVE

    def reset(self) -> None:
        n = self.config.n_joints
        self._state = AdmittanceState(mode=Mode.PASS_THROUGH, qd_d=np.zeros(n), q_d=np.zeros(n),
                                      qd_c_t0=np.zeros(n), q_ref=np.zeros(n))

    def clear(self) -> None:
        """Release the reactive mode now (the count of engagements is kept)."""
        engagements = self._state.engagements
        self.reset()
        self._state.engagements = engagements

    # -- the law -----------------------------------------------------------------------------

    def discretization(self, dt: float) -> Tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold matrices of the driven joints for Eq. 3 with feedback on the
        virtual state: [e, v]+ = A_d [e, v] + B_d tau_c, e = q_d - q_ref (cached per dt to the
        microsecond: differences of system-clock stamps, ~1.8e9 s, carry up to 2.4e-7 s of
        floating-point rounding, and a new matrix exponential each step costs ~90 us)."""
        dt = round(dt, 6)
        if dt != self._cache_dt:
            m = self._m[self._driven]
            c = self._c[self._driven]
            k = self._k[self._driven]
            a = np.zeros((m.size, 3, 3))
            a[:, 0, 1] = 1.0
            a[:, 1, 0] = -k / m
            a[:, 1, 1] = -c / m   # Eq. 3: -M^-1 C
            a[:, 1, 2] = 1.0 / m  # Eq. 3: M^-1 tau_c
            phi = expm(a * dt)
            self._ad = phi[:, :2, :2]
            self._bd = phi[:, :2, 2]
            self._cache_dt = dt
        return self._ad, self._bd

    def update(self, q: ArrayLike, qd: ArrayLike, qd_c: ArrayLike,
               contact: Optional[ContactInput], dt: float) -> ControlOutput:
        """One control step: the command qd_d (Eq. 6) for the velocity loop."""
        cfg = self.config
        n = cfg.n_joints
        q = as_vector('q', q, n)
        qd = as_vector('qd', qd, n)
        qd_c = as_vector('qd_c', qd_c, n)
        contact = ContactInput.none(n) if contact is None else contact
        check_contact(contact, n)
        tau_c = np.asarray(contact.external_torque, dtype=float).reshape(-1)
        bad = first_non_finite(q=q, qd=qd, qd_c=qd_c, tau_c=tau_c,
                               f_c=contact.contact_force, dt=dt)
        if bad is not None:
            return refused(n, f'non-finite {bad}: holding zero velocity')
        if dt <= 0.0:
            return refused(n, f'dt must be > 0, got {dt}')
        f_c = float(contact.contact_force)
        detected = contact.is_detected(cfg.eps_c)  # Eq. 6: f_c >= eps_c
        st = self._state

        reason = ''
        if st.mode is Mode.REACTIVE:
            st.below_elapsed = 0.0 if detected else st.below_elapsed + dt
            if self._release_due(detected, qd_c):
                self.clear()
                return self._pass_through(qd_c, f_c, tau_c, f'released ({cfg.release})')
        elif detected:
            self._engage(q, qd_c)
            reason = f'engaged: f_c = {f_c:.3g} N >= eps_c = {cfg.eps_c:.3g} N'
        else:
            return self._pass_through(qd_c, f_c, tau_c, '')

        self._integrate(q, qd, tau_c, dt)
        st.elapsed += dt
        return ControlOutput(np.clip(st.qd_d, -self._limit, self._limit), Mode.REACTIVE, f_c,
                             tau_c.copy(), reason, st.elapsed)

    # -- helpers -----------------------------------------------------------------------------

    def _pass_through(self, qd_c: np.ndarray, f_c: float, tau_c: np.ndarray,
                      reason: str) -> ControlOutput:
        # Eq. 6, otherwise: qd_d = qd_c
        return ControlOutput(np.clip(qd_c, -self._limit, self._limit), Mode.PASS_THROUGH, f_c,
                             tau_c.copy(), reason)

    def _engage(self, q: np.ndarray, qd_c: np.ndarray) -> None:
        cfg = self.config
        st = self._state
        st.mode = Mode.REACTIVE
        st.qd_c_t0 = qd_c.copy()
        st.qd_d = np.clip(qd_c, -self._limit, self._limit)  # Eq. 6: starts at qd_c(t0)
        if cfg.undriven == 'zero':
            st.qd_d[~self._driven] = 0.0
        st.q_d = q.copy()
        st.q_ref = (q.copy() if cfg.stiffness_reference is None
                    else np.asarray(cfg.stiffness_reference, dtype=float))
        st.elapsed = 0.0
        st.below_elapsed = 0.0
        st.engagements += 1

    def _integrate(self, q: np.ndarray, qd: np.ndarray, tau_c: np.ndarray, dt: float) -> None:
        cfg = self.config
        st = self._state
        d = self._driven
        if cfg.feedback == 'desired':
            ad, bd = self.discretization(dt)
            e = st.q_d[d] - st.q_ref[d]
            v = st.qd_d[d]
            tau = tau_c[d]
            st.q_d[d] = ad[:, 0, 0] * e + ad[:, 0, 1] * v + bd[:, 0] * tau + st.q_ref[d]
            st.qd_d[d] = ad[:, 1, 0] * e + ad[:, 1, 1] * v + bd[:, 1] * tau
        else:
            # Eq. 3 with the encoders' q, qd as inputs, explicit Euler
            qdd = (tau_c[d] - self._c[d] * qd[d] - self._k[d] * (q[d] - st.q_ref[d])) / self._m[d]
            st.qd_d[d] = st.qd_d[d] + qdd * dt
            st.q_d[d] = st.q_d[d] + st.qd_d[d] * dt
        # undriven joints: qdd_d = 0, qd_d stays at its t0 value (hold) or 0 (zero)
        st.q_d[~d] = st.q_d[~d] + st.qd_d[~d] * dt
        np.clip(st.qd_d, -self._limit, self._limit, out=st.qd_d)  # limit, no wind-up

    def _release_due(self, detected: bool, qd_c: np.ndarray) -> bool:
        cfg = self.config
        st = self._state
        if cfg.release == 'latched' or detected:
            return False
        if cfg.release == 'immediate':
            return True
        if st.below_elapsed < cfg.release_hold:
            return False
        if cfg.release == 'settled':
            driven = st.qd_d[self._driven]
            return bool(driven.size == 0 or np.max(np.abs(driven)) <= cfg.settle_velocity)
        # 'command': the operator has moved away from the command held at t0
        return bool(np.max(np.abs(qd_c - st.qd_c_t0)) > cfg.command_tolerance)
