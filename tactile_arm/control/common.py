"""Types shared by the collision strategies (paper 001, Sec. III): inputs, outputs, interface.

Every strategy (``reactive``, ``stop``, ``none``) is a plain class in the style of
ros2_controllers' ``AdmittanceRule``: ``configure(config)``, ``reset()``, and
``update(q, qd, qd_c, contact, dt) -> ControlOutput``. None of them imports rclpy.

Conventions
-----------
- ``q``, ``qd``: measured joint positions and velocities (n,), rad and rad/s.
- ``qd_c``: the operator's joint-velocity command (n,) (the paper's qd_c, Eq. 6).
- ``contact``: a :class:`ContactInput`, the controller's knowledge of the contact at this step:
  the external joint torque tau_c (Eq. 4) and the scalar contact force f_c compared with eps_c.
- The force in ``ContactInput.from_wrench`` is the force the obstacle applies *on the robot* at
  the contact point, in the frame of the Jacobian's rows (world frame for MuJoCo's ``mj_jac``),
  so that tau_c = J_c^T F_c pushes the arm away from the obstacle.
- Non-finite inputs are never propagated: the strategy returns a zero-velocity command with
  ``mode == Mode.REFUSED`` and a reason, and keeps its internal state for the next good sample.
"""

from dataclasses import dataclass
import enum
import math
from typing import Optional, Sequence, Union

import numpy as np

ArrayLike = Union[Sequence[float], np.ndarray]


class Mode(str, enum.Enum):
    """What the strategy commanded at this step."""

    PASS_THROUGH = 'pass_through'  # Eq. 6, 'otherwise' branch: qd_d = qd_c
    REACTIVE = 'reactive'          # Eq. 6, contact branch: qd_d = int qdd_d dt + qd_c(t0)
    STOPPED = 'stopped'            # control stop: halted on contact detection (Sec. IV-C)
    REFUSED = 'refused'            # a non-finite input: zero command, state untouched


ENGAGED_MODES = (Mode.REACTIVE, Mode.STOPPED)


@dataclass(frozen=True, eq=False)
class ContactInput:
    """The contact estimate handed to a strategy at one control step.

    ``external_torque`` is tau_c (Eq. 4), ``contact_force`` is the scalar f_c compared with eps_c
    (Eq. 6). ``detected`` overrides the comparison f_c >= eps_c when a detector of its own
    decides (e.g. the tau-observer's threshold on the stiff link, Sec. IV-C).
    """

    external_torque: np.ndarray
    contact_force: float = 0.0
    detected: Optional[bool] = None

    @classmethod
    def from_wrench(cls, force: ArrayLike, jacobian: ArrayLike,
                    contact_force: Optional[float] = None,
                    detected: Optional[bool] = None) -> 'ContactInput':
        """Eq. 4: tau_c = J_c^T F_c.

        ``force`` is a 3-vector force (with a 3 x n translational Jacobian, or a 6 x n one whose
        first three rows are used) or a 6-vector wrench [f; m] with a 6 x n Jacobian [J_v; J_w].
        ``contact_force`` defaults to |F_c[:3]| (the paper's f_c for F_c = [0, 0, f_c, 0, 0, 0]).
        """
        f = np.asarray(force, dtype=float).reshape(-1)
        jac = np.asarray(jacobian, dtype=float)
        if jac.ndim != 2 or jac.shape[0] not in (3, 6):
            raise ValueError(f'contact Jacobian must be 3 x n or 6 x n, got shape {jac.shape}')
        if f.size == 3 and jac.shape[0] == 6:
            jac = jac[:3]
        if f.size != jac.shape[0]:
            raise ValueError(f'contact force of size {f.size} does not match a Jacobian with '
                             f'{jac.shape[0]} rows (3-vector force with 3 x n or 6 x n, '
                             '6-vector wrench with 6 x n)')
        tau_c = jac.T @ f  # Eq. 4
        if contact_force is None:
            contact_force = float(np.linalg.norm(f[:3]))
        return cls(tau_c, float(contact_force), detected)

    @classmethod
    def from_torque(cls, external_torque: ArrayLike, contact_force: float,
                    detected: Optional[bool] = None) -> 'ContactInput':
        """An estimate that already is a joint torque (e.g. the tau-observer's residual r)."""
        return cls(np.asarray(external_torque, dtype=float).reshape(-1), float(contact_force),
                   detected)

    @classmethod
    def none(cls, n_joints: int) -> 'ContactInput':
        """No contact: tau_c = 0, f_c = 0."""
        return cls(np.zeros(n_joints), 0.0, None)

    def is_detected(self, eps_c: float) -> bool:
        """Eq. 6's switching condition f_c >= eps_c, unless ``detected`` overrides it."""
        if self.detected is not None:
            return bool(self.detected)
        return self.contact_force >= eps_c


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """The command of one step and why.

    ``joint_velocity`` is the commanded qd_d (n,) for the low-level velocity loop; it is always
    finite. ``reactive_elapsed`` is t - t0 while engaged (s), else NaN.
    """

    joint_velocity: np.ndarray
    mode: Mode
    contact_force: float
    external_torque: np.ndarray
    reason: str = ''
    reactive_elapsed: float = math.nan

    @property
    def ok(self) -> bool:
        return self.mode is not Mode.REFUSED

    @property
    def engaged(self) -> bool:
        """True while the controller reacts to a contact (reactive or stopped)."""
        return self.mode in ENGAGED_MODES


class CollisionStrategy:
    """Common interface of the strategies ``reactive``, ``stop`` and ``none``."""

    name = 'base'

    @property
    def n_joints(self) -> int:
        raise NotImplementedError

    @property
    def engaged(self) -> bool:
        """True while latched on a contact (reactive mode or stopped)."""
        raise NotImplementedError

    def configure(self, config) -> None:
        raise NotImplementedError

    def reset(self) -> None:
        """Back to pass-through, forgetting any contact."""
        raise NotImplementedError

    def clear(self) -> None:
        """Release a latched reaction (operator acknowledges); same as ``reset`` by default."""
        self.reset()

    def update(self, q: ArrayLike, qd: ArrayLike, qd_c: ArrayLike,
               contact: Optional[ContactInput], dt: float) -> ControlOutput:
        """One control step; ``contact`` None means no contact (tau_c = 0, f_c = 0)."""
        raise NotImplementedError


def as_vector(name: str, value: ArrayLike, n: int) -> np.ndarray:
    """``value`` as a float vector of length n, or ValueError naming ``name``."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size != n:
        raise ValueError(f'{name} must have {n} entries, got {arr.size}')
    return arr


def first_non_finite(**values) -> Optional[str]:
    """Name of the first argument that holds a NaN or inf, or None."""
    total = 0.0
    for value in values.values():
        if value is None:
            continue
        # (the ndarray method: a third of np.sum's cost on the controller's small vectors; a
        # number as it is: np.sum of a float costs about 5 us)
        if isinstance(value, np.ndarray):
            total += float(value.sum())
        elif isinstance(value, (float, int)):
            total += float(value)
        else:
            total += float(np.sum(value))
    if math.isfinite(total):  # fast path: NaN and inf propagate through the sum
        return None
    for name, value in values.items():
        if value is not None and not np.all(np.isfinite(np.asarray(value, dtype=float))):
            return name
    return None  # only an overflow of the sum: every entry is finite


def refused(n: int, reason: str) -> ControlOutput:
    """The fail-safe output: zero velocity, finite fields only."""
    return ControlOutput(np.zeros(n), Mode.REFUSED, 0.0, np.zeros(n), reason)


def check_contact(contact: ContactInput, n: int) -> None:
    """Shape check of a ContactInput (a programming error raises, bad numbers are refused)."""
    if np.asarray(contact.external_torque).reshape(-1).size != n:
        raise ValueError(f'contact.external_torque must have {n} entries, '
                         f'got {np.asarray(contact.external_torque).size}')
