"""Joint accelerations from joint velocities (the joint states carry none).

For the model torques ``M(q) qdd`` (``arm_model``): a finite difference of successive velocity
samples, low-pass filtered to first order with ``time_constant_s`` (0: the raw difference, right
for the simulator's exact velocities; a real encoder's differentiated velocity needs a few ms).
``enabled = False`` gives ``qdd = 0``: the quasi-static model of the paper's slow experiment.

Why it matters here: the probe's friction makes the arm ring on its joint servos (about 7 Hz
for J1, kp = 400 N m/rad on about 0.22 kg m^2); the inertial torque M qdd reached 0.1 N m on J1
in a fast trace, and it reads as a contact force (measured on the trace: model-torque error on
J1 42 mN m rms without qdd, 1.4 mN m with the raw difference).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class AccelerationConfig:
    """Joint acceleration from the velocities: finite difference, first-order low-pass."""

    enabled: bool = True             # False: qdd = 0 (quasi-static model torques)
    time_constant_s: float = 0.0     # low-pass of the difference; 0: the raw difference
    max_gap_s: float = 0.05          # a longer gap between samples restarts the filter

    def __post_init__(self) -> None:
        if not (self.time_constant_s >= 0.0 and self.max_gap_s > 0.0):
            raise ValueError('need time_constant_s >= 0 and max_gap_s > 0')


class AccelerationEstimator:
    """``qdd`` from successive joint velocities (the joint states carry no acceleration)."""

    def __init__(self, n: int, config: AccelerationConfig = AccelerationConfig()) -> None:
        self.config = config
        self.n = n
        self.reset()

    def reset(self) -> None:
        self._t: Optional[float] = None
        self._qd = np.zeros(self.n)
        self._fresh = True
        self.qdd = np.zeros(self.n)

    @property
    def enabled(self) -> bool:
        return self.config.enabled

    def update(self, t: float, qd: np.ndarray) -> np.ndarray:
        """Feed one velocity sample at time ``t`` (s); returns the filtered acceleration."""
        qd = np.asarray(qd, dtype=float)
        if not self.enabled:
            return self.qdd
        if self._t is None or not 0.0 < t - self._t <= self.config.max_gap_s:
            if self._t is not None and t <= self._t:
                return self.qdd          # old or repeated sample
            self._t, self._qd = t, qd.copy()
            self.qdd = np.zeros(self.n)
            self._fresh = True
            return self.qdd
        dt = t - self._t
        raw = (qd - self._qd) / dt
        if self._fresh:
            self.qdd, self._fresh = raw, False
        else:
            alpha = dt / (self.config.time_constant_s + dt)
            self.qdd = self.qdd + alpha * (raw - self.qdd)
        self._t, self._qd = t, qd.copy()
        return self.qdd
