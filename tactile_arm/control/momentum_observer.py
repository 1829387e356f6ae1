"""The tau-observer: a generalized-momentum observer of the external joint torque (Sec. IV-C).

The paper estimates the contact torque on the stiff link with "the tau-observer method [4],
which relies on simplified joint-space dynamics of the robot base, alongside the inherent joint
torque feedback" of the UR5. This is De Luca's residual: for
M(q) qdd + C(q, qd) qd + g(q) = tau_m + tau_ext and p = M(q) qd, so that
dp/dt = tau_m + C^T qd - g + tau_ext,

    r(t) = K_O (p(t) - int_0^t (tau_m + C^T qd - g + r) ds - p(0)),   dr/dt = K_O (tau_ext - r)

a first-order filter of tau_ext with time constant 1/K_O per joint, without joint accelerations.

Discrete time: with p_k = M(q_k) qd_k and w_k the integral of (tau_m + C^T qd - g) over the step
(trapezoid of the two samples, or the previous sample), the per-step estimate
tau_hat_k = (p_k - p_{k-1} - w_k) / dt and

    r_k = r_{k-1} + gamma (tau_hat_k - r_{k-1}),   gamma = 1 - exp(-K_O dt).

For a constant dt this is exactly the integral form above with K_O dt replaced by gamma (the two
agree to first order in K_O dt); with gamma the step response is 1 - exp(-K_O t) at the samples
and stays stable for any K_O dt.

The dynamics come as arrays or callables: ``mass_matrix`` M(q); then either ``coriolis`` C(q, qd)
and ``gravity`` g(q), or ``bias`` = C(q, qd) qd + g(q) (MuJoCo's ``qfrc_bias``), in which case
C^T qd - g = dM/dt qd - bias is integrated as (M_k - M_{k-1}) qd_mean - dt bias_mean. Any of them
may be overridden per step with precomputed arrays (e.g. from ``mj_fullM``).
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Tuple, Union

import numpy as np

from tactile_arm.control.common import ArrayLike, as_vector, ContactInput, first_non_finite

MatrixSource = Union[np.ndarray, Callable[..., np.ndarray]]
QUADRATURES = ('trapezoid', 'previous')


@dataclass(frozen=True)
class MomentumObserverConfig:
    """Per-joint observer gain K_O (1/s) and detection threshold on |r| (N m, inf = ignored)."""

    gain: Tuple[float, ...]
    threshold: Tuple[float, ...]
    quadrature: str = 'trapezoid'

    def __post_init__(self) -> None:
        gain = tuple(float(v) for v in np.asarray(self.gain, dtype=float).reshape(-1))
        threshold = np.asarray(self.threshold, dtype=float).reshape(-1)
        if threshold.size == 1 and len(gain) > 1:
            threshold = np.full(len(gain), float(threshold[0]))
        threshold = tuple(float(v) for v in threshold)
        if not gain:
            raise ValueError('gain must have one entry per joint')
        if len(threshold) != len(gain):
            raise ValueError(f'threshold must have {len(gain)} entries, got {len(threshold)}')
        if not all(math.isfinite(k) and k > 0.0 for k in gain):
            raise ValueError(f'gain K_O entries must be finite and > 0 (1/s), got {gain}')
        if not all(t > 0.0 and not math.isnan(t) for t in threshold):
            raise ValueError(f'threshold entries must be > 0 (inf allowed), got {threshold}')
        if self.quadrature not in QUADRATURES:
            raise ValueError(f'quadrature must be one of {QUADRATURES}, '
                             f'got {self.quadrature!r}')
        object.__setattr__(self, 'gain', gain)
        object.__setattr__(self, 'threshold', threshold)

    @property
    def n_joints(self) -> int:
        return len(self.gain)


@dataclass(frozen=True, eq=False)
class ObserverOutput:
    """Residual r (the estimate of tau_ext, n) and the contact flag max |r_i| / thr_i >= 1."""

    residual: np.ndarray
    detected: bool
    ok: bool = True
    reason: str = ''

    def as_contact_input(self, contact_force: float = 0.0) -> ContactInput:
        """For the strategies: tau_c = r, switching on the observer's own detection."""
        return ContactInput.from_torque(self.residual, contact_force, self.detected)


@dataclass
class _Sample:
    p: np.ndarray
    qd: np.ndarray
    mass: np.ndarray
    tau_m: np.ndarray
    drift: np.ndarray  # C^T qd - g (coriolis path) or -bias (bias path)


class MomentumObserver:
    """Discrete generalized-momentum observer; ``update`` once per sample of (q, qd, tau_m)."""

    def __init__(self, config: MomentumObserverConfig, mass_matrix: Optional[MatrixSource] = None,
                 coriolis: Optional[MatrixSource] = None, gravity: Optional[MatrixSource] = None,
                 bias: Optional[MatrixSource] = None) -> None:
        if coriolis is not None and bias is not None:
            raise ValueError('give either coriolis (with gravity) or bias, not both')
        self.configure(config)
        self._mass_matrix = mass_matrix
        self._coriolis = coriolis
        self._gravity = gravity
        self._bias = bias

    def configure(self, config: MomentumObserverConfig) -> None:
        if not isinstance(config, MomentumObserverConfig):
            raise ValueError(f'expected a MomentumObserverConfig, got {type(config).__name__}')
        self._config = config
        self._gain = np.asarray(config.gain)
        self._threshold = np.asarray(config.threshold)
        self.reset()

    @property
    def config(self) -> MomentumObserverConfig:
        return self._config

    @property
    def residual(self) -> np.ndarray:
        return self._r.copy()

    def reset(self) -> None:
        """Forget the past: the next ``update`` sets p(0) and returns r = 0."""
        self._r = np.zeros(self._config.n_joints)
        self._prev: Optional[_Sample] = None

    def update(self, q: ArrayLike, qd: ArrayLike, tau_m: ArrayLike, dt: float, *,
               mass_matrix: Optional[np.ndarray] = None, coriolis: Optional[np.ndarray] = None,
               gravity: Optional[np.ndarray] = None, bias: Optional[np.ndarray] = None
               ) -> ObserverOutput:
        """One sample: measured q, qd, motor torque tau_m (n), period dt since the last one."""
        n = self._config.n_joints
        q = as_vector('q', q, n)
        qd = as_vector('qd', qd, n)
        tau_m = as_vector('tau_m', tau_m, n)
        mass = self._matrix('mass_matrix', mass_matrix, self._mass_matrix, (q,), (n, n))
        use_bias = bias is not None or (coriolis is None and self._coriolis is None
                                        and self._bias is not None)
        if use_bias:
            bias_v = self._matrix('bias', bias, self._bias, (q, qd), (n,))
            drift = -bias_v
        else:
            cor = self._matrix('coriolis', coriolis, self._coriolis, (q, qd), (n, n),
                               default=np.zeros((n, n)))
            grav = self._matrix('gravity', gravity, self._gravity, (q,), (n,),
                                default=np.zeros(n))
            drift = cor.T @ qd - grav
        bad = first_non_finite(q=q, qd=qd, tau_m=tau_m, mass_matrix=mass, dynamics=drift, dt=dt)
        if bad is not None:
            return ObserverOutput(self._r.copy(), False, False, f'non-finite {bad}: not updated')
        sample = _Sample(mass @ qd, qd, mass, tau_m, drift)
        if self._prev is None:
            self._prev = sample  # p(0)
            return ObserverOutput(self._r.copy(), False, True, 'initialised')
        if dt <= 0.0:
            return ObserverOutput(self._r.copy(), False, False, f'dt must be > 0, got {dt}')
        prev = self._prev
        if self._config.quadrature == 'trapezoid':
            tau_mean = 0.5 * (sample.tau_m + prev.tau_m)
            drift_mean = 0.5 * (sample.drift + prev.drift)
            qd_mean = 0.5 * (sample.qd + prev.qd)
        else:
            tau_mean, drift_mean, qd_mean = prev.tau_m, prev.drift, prev.qd
        w = dt * (tau_mean + drift_mean)  # int (tau_m + C^T qd - g) over the step
        if use_bias:
            w = w + (sample.mass - prev.mass) @ qd_mean  # int dM/dt qd
        tau_hat = (sample.p - prev.p - w) / dt
        gamma = -np.expm1(-self._gain * dt)  # 1 - exp(-K_O dt)
        self._r = self._r + gamma * (tau_hat - self._r)
        self._prev = sample
        return ObserverOutput(self._r.copy(), self.detect(self._r))

    def detect(self, residual: np.ndarray) -> bool:
        """Contact when |r_i| >= threshold_i for some joint."""
        return bool(np.any(np.abs(residual) >= self._threshold))

    @staticmethod
    def _matrix(name: str, given: Optional[np.ndarray], source: Optional[MatrixSource],
                args: tuple, shape: tuple, default: Optional[np.ndarray] = None) -> np.ndarray:
        if given is None:
            if source is None:
                if default is None:
                    raise ValueError(f'{name} is needed: pass it to the constructor '
                                     '(array or callable) or to update()')
                return default
            given = source(*args) if callable(source) else source
        arr = np.asarray(given, dtype=float)
        if arr.size == int(np.prod(shape)):
            arr = arr.reshape(shape)
        if arr.shape != shape:
            raise ValueError(f'{name} must have shape {shape}, got {arr.shape}')
        return arr
