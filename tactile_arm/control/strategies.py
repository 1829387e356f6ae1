"""Collision-handling strategies behind one interface (paper 001, Sec. III and IV-C).

- ``reactive``: the kinematic admittance of Eqs. 3-6 (:class:`AdmittanceRule`).
- ``stop``: control stop, "immediately halts the robot's motion upon contact detection"
  (Sec. IV-C, strategy 1): zero velocity from the first step with f_c >= eps_c, latched until
  ``clear()`` / ``reset()``.
- ``none``: pass-through of the operator's command qd_c, contact ignored (the baseline).

All three take the same :class:`AdmittanceConfig` (so a node declares one parameter set; ``stop``
and ``none`` read only ``n_joints``, ``eps_c`` and ``velocity_limit``), share
``update(q, qd, qd_c, contact, dt) -> ControlOutput`` and refuse non-finite inputs with a zero
command. :func:`make_strategy` builds one by name.
"""

from typing import Optional

import numpy as np

from tactile_arm.control.admittance import AdmittanceConfig, AdmittanceRule
from tactile_arm.control.common import (
    ArrayLike, as_vector, check_contact, CollisionStrategy, ContactInput, ControlOutput,
    first_non_finite, Mode, refused)

STRATEGY_NAMES = ('reactive', 'stop', 'none')


class _SimpleStrategy(CollisionStrategy):
    """Shared plumbing of ``stop`` and ``none``: config, limits, input checks."""

    def __init__(self, config: Optional[AdmittanceConfig] = None) -> None:
        self._config: Optional[AdmittanceConfig] = None
        self._mode = Mode.PASS_THROUGH
        if config is not None:
            self.configure(config)

    def configure(self, config: AdmittanceConfig) -> None:
        if not isinstance(config, AdmittanceConfig):
            raise ValueError(f'expected an AdmittanceConfig, got {type(config).__name__}')
        self._config = config
        self._limit = np.asarray(config.velocity_limit)
        self.reset()

    @property
    def config(self) -> AdmittanceConfig:
        if self._config is None:
            raise RuntimeError(f'{type(self).__name__} is not configured')
        return self._config

    @property
    def n_joints(self) -> int:
        return self.config.n_joints

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def engaged(self) -> bool:
        return self._mode is Mode.STOPPED

    def reset(self) -> None:
        self._mode = Mode.PASS_THROUGH

    def _checked(self, q: ArrayLike, qd: ArrayLike, qd_c: ArrayLike,
                 contact: Optional[ContactInput], dt: float):
        """(qd_c, tau_c, None) on good input, else (None, None, refused output)."""
        n = self.config.n_joints
        q = as_vector('q', q, n)
        qd = as_vector('qd', qd, n)
        qd_c = as_vector('qd_c', qd_c, n)
        contact = ContactInput.none(n) if contact is None else contact
        check_contact(contact, n)
        tau_c = np.asarray(contact.external_torque, dtype=float).reshape(-1)
        bad = first_non_finite(q=q, qd=qd, qd_c=qd_c, tau_c=tau_c,
                               f_c=contact.contact_force, dt=dt)
        if bad is not None:
            return None, None, refused(n, f'non-finite {bad}: holding zero velocity')
        if dt <= 0.0:
            return None, None, refused(n, f'dt must be > 0, got {dt}')
        return qd_c, tau_c, None


class PassThroughStrategy(_SimpleStrategy):
    """``none``: qd_d = qd_c always (clipped to the velocity limit)."""

    name = 'none'

    def update(self, q: ArrayLike, qd: ArrayLike, qd_c: ArrayLike,
               contact: Optional[ContactInput], dt: float) -> ControlOutput:
        qd_c, tau_c, bad = self._checked(q, qd, qd_c, contact, dt)
        if bad is not None:
            return bad
        f_c = float(contact.contact_force)
        reason = 'contact ignored' if contact.is_detected(self.config.eps_c) else ''
        return ControlOutput(np.clip(qd_c, -self._limit, self._limit), Mode.PASS_THROUGH, f_c,
                             tau_c.copy(), reason)


class ControlStopStrategy(_SimpleStrategy):
    """``stop``: halt (qd_d = 0) on f_c >= eps_c, latched until ``clear()`` / ``reset()``."""

    name = 'stop'

    def reset(self) -> None:
        super().reset()
        self._elapsed = float('nan')

    def update(self, q: ArrayLike, qd: ArrayLike, qd_c: ArrayLike,
               contact: Optional[ContactInput], dt: float) -> ControlOutput:
        qd_c, tau_c, bad = self._checked(q, qd, qd_c, contact, dt)
        if bad is not None:
            return bad
        f_c = float(contact.contact_force)
        reason = ''
        if self._mode is not Mode.STOPPED and contact.is_detected(self.config.eps_c):
            self._mode = Mode.STOPPED
            self._elapsed = 0.0
            reason = f'stopped: f_c = {f_c:.3g} N >= eps_c = {self.config.eps_c:.3g} N'
        if self._mode is Mode.STOPPED:
            self._elapsed += dt
            return ControlOutput(np.zeros(self.config.n_joints), Mode.STOPPED, f_c,
                                 tau_c.copy(), reason, self._elapsed)
        return ControlOutput(np.clip(qd_c, -self._limit, self._limit), Mode.PASS_THROUGH, f_c,
                             tau_c.copy())


_STRATEGIES = {
    'reactive': AdmittanceRule,
    'stop': ControlStopStrategy,
    'none': PassThroughStrategy,
}


def make_strategy(name: str, config: AdmittanceConfig) -> CollisionStrategy:
    """The strategy called ``name`` ('reactive', 'stop' or 'none'), configured."""
    try:
        cls = _STRATEGIES[name]
    except (KeyError, TypeError):
        raise ValueError(f'unknown strategy {name!r}; choose one of '
                         f'{", ".join(STRATEGY_NAMES)}') from None
    return cls(config)
