"""The operator's master arm and gamepad: their messages -> qd_c (pure: no rclpy, no messages).

- :class:`MasterFollower`: paper 000's master arm (Fig. 1). The leader's joint positions q_m
  (``/master/joint_states``) map to the follower's target q_t = scale q_m + offset, joint by
  joint, and the operator's command is a velocity feed-forward plus a proportional correction,
  bounded: qd_c = clip(scale qd_m + gain (q_t - q), -max_speed, max_speed), as a follower on a
  velocity interface does (the UR5e takes joint velocities). Without master velocities the
  feed-forward is the difference of the last two master positions.
- :class:`JoyMapping`: a gamepad's ``sensor_msgs/Joy`` (as ROS's ``joy`` node publishes it)
  mapped by a config file (``config/teleop_joy.yaml``): axes -> joint velocities with a scale
  and a dead zone, a deadman button that must be held, a resume button.

Both refuse bad input with a reason (non-finite values, wrong sizes) and command zero when
their input is stale (older than ``timeout_s``) or, for the gamepad, when the deadman button is
released; the node counts why on /diagnostics.
"""

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

MASTER_TIMEOUT_S = 0.1      # a master or gamepad silent this long: zero velocity (issue 12)


def _vector(name: str, values: Sequence[float], n: int) -> Tuple[Optional[np.ndarray], str]:
    a = np.asarray(values, dtype=float).reshape(-1)
    if a.size != n:
        return None, f'{name}: {a.size} values, need {n}'
    if not np.all(np.isfinite(a)):
        return None, f'{name}: NaN or Inf'
    return a, ''


class MasterFollower:
    """q_m (and qd_m) of the master, q of the arm -> qd_c."""

    def __init__(self, n: int, scale: Sequence[float], offset: Sequence[float],
                 gain: float = 10.0, max_speed: float = 1.0,
                 timeout_s: float = MASTER_TIMEOUT_S) -> None:
        self.n = int(n)
        self.scale = np.asarray(scale, dtype=float).reshape(-1)
        self.offset = np.asarray(offset, dtype=float).reshape(-1)
        if self.scale.size != self.n or self.offset.size != self.n:
            raise ValueError(f'master scale and offset need {self.n} values each, got '
                             f'{self.scale.size} and {self.offset.size}')
        for name, value in (('gain', gain), ('max_speed', max_speed), ('timeout_s', timeout_s)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'master {name} must be finite and > 0, got {value}')
        if not (np.all(np.isfinite(self.scale)) and np.all(np.isfinite(self.offset))):
            raise ValueError('master scale and offset must be finite')
        self.gain, self.max_speed, self.timeout_s = float(gain), float(max_speed), float(timeout_s)
        self._master: Optional[Tuple[float, np.ndarray, Optional[np.ndarray]]] = None
        self._previous: Optional[Tuple[float, np.ndarray]] = None
        self._arm: Optional[Tuple[float, np.ndarray]] = None

    def master(self, t: float, q_m: Sequence[float],
               qd_m: Optional[Sequence[float]] = None) -> str:
        """One master state at ``t`` (s); '' if taken, else why it is refused."""
        q, why = _vector('master positions', q_m, self.n)
        if q is None:
            return why
        qd = None
        if qd_m is not None and len(qd_m):
            qd, why = _vector('master velocities', qd_m, self.n)
            if qd is None:
                return why
        if self._master is not None:
            self._previous = (self._master[0], self._master[1])
        self._master = (float(t), q, qd)
        return ''

    def arm(self, t: float, q: Sequence[float]) -> str:
        positions, why = _vector('arm positions', q, self.n)
        if positions is None:
            return why
        self._arm = (float(t), positions)
        return ''

    def target(self) -> Optional[np.ndarray]:
        """q_t = scale q_m + offset, or None before a master state."""
        return None if self._master is None else self.scale * self._master[1] + self.offset

    def tracking_error(self) -> Optional[np.ndarray]:
        """q_t - q (rad), or None before both states."""
        if self._master is None or self._arm is None:
            return None
        return self.target() - self._arm[1]

    def command(self, now: float) -> Tuple[np.ndarray, str]:
        """(qd_c, why it is zero or '')."""
        zero = np.zeros(self.n)
        if self._master is None:
            return zero, 'no master state yet'
        if now - self._master[0] > self.timeout_s:
            return zero, 'master silent'
        if self._arm is None:
            return zero, 'no arm state yet'
        if now - self._arm[0] > self.timeout_s:
            return zero, 'arm state stale'
        t, q_m, qd_m = self._master
        if qd_m is None:
            prev = self._previous
            qd_m = (q_m - prev[1]) / (t - prev[0]) if prev and t > prev[0] else zero
        qd_c = self.scale * qd_m + self.gain * (self.target() - self._arm[1])
        return np.clip(qd_c, -self.max_speed, self.max_speed), ''


@dataclass(frozen=True)
class JoyAxis:
    axis: int                 # index in Joy.axes
    joint: int                # 0-based joint of qd_c
    scale: float              # rad/s at full deflection (sign: direction)


@dataclass(frozen=True)
class JoyMapping:
    """A gamepad's axes and buttons -> qd_c, the deadman and the resume button."""

    axes: Tuple[JoyAxis, ...]
    deadman_button: int
    resume_button: int = -1           # -1: none
    deadzone: float = 0.05            # |axis| below this is zero
    timeout_s: float = MASTER_TIMEOUT_S

    def __post_init__(self) -> None:
        if not self.axes:
            raise ValueError('joy mapping: no axes')
        for a in self.axes:
            if a.axis < 0 or a.joint < 0 or not math.isfinite(a.scale):
                raise ValueError(f'joy mapping: bad axis {a}')
        if self.deadman_button < 0:
            raise ValueError('joy mapping: a deadman button is required')
        if not (0.0 <= self.deadzone < 1.0) or not (self.timeout_s > 0.0):
            raise ValueError('joy mapping: deadzone in [0, 1) and timeout_s > 0')

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = 'joy mapping') -> 'JoyMapping':
        if not isinstance(data, Mapping):
            raise ValueError(f'{source}: expected a mapping')
        known = {'axes', 'deadman_button', 'resume_button', 'deadzone'}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f'{source}: unknown keys {", ".join(sorted(unknown))}')
        try:
            axes = tuple(JoyAxis(int(a['axis']), int(a['joint']), float(a['scale']))
                         for a in data.get('axes') or ())
            return cls(axes, int(data['deadman_button']), int(data.get('resume_button', -1)),
                       float(data.get('deadzone', 0.05)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f'{source}: {exc}') from exc

    @classmethod
    def load(cls, path: Union[str, Path]) -> 'JoyMapping':
        import yaml
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text(encoding='utf-8'))
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f'{path}: {exc}') from exc
        return cls.from_dict(data or {}, str(path))

    def check(self, n_joints: int) -> None:
        bad = [a.joint for a in self.axes if a.joint >= n_joints]
        if bad:
            raise ValueError(f'joy mapping: joints {bad} beyond the {n_joints} of the command')


class JoyInput:
    """The latest Joy message -> qd_c, with the deadman and staleness."""

    def __init__(self, mapping: JoyMapping, n_joints: int) -> None:
        mapping.check(n_joints)
        self.mapping = mapping
        self.n = n_joints
        self._t: Optional[float] = None
        self._axes = np.zeros(0)
        self._buttons: List[int] = []
        self.resume_pressed = False

    def joy(self, t: float, axes: Sequence[float], buttons: Sequence[int]) -> str:
        """One Joy message; '' if taken, else why refused. Sets ``resume_pressed`` on the
        resume button's press (its rising edge)."""
        a = np.asarray(axes, dtype=float).reshape(-1)
        need_axis = max(x.axis for x in self.mapping.axes)
        need_button = max(self.mapping.deadman_button, self.mapping.resume_button)
        if a.size <= need_axis or len(buttons) <= need_button:
            return (f'joy: {a.size} axes and {len(buttons)} buttons, the mapping needs axis '
                    f'{need_axis} and button {need_button}')
        if not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0 + 1e-6):
            return 'joy: an axis is NaN, Inf or beyond [-1, 1]'
        r = self.mapping.resume_button
        was = self._buttons[r] if r >= 0 and len(self._buttons) > r else 0
        self.resume_pressed = r >= 0 and bool(buttons[r]) and not was
        self._t, self._axes, self._buttons = float(t), a, [int(b) for b in buttons]
        return ''

    def command(self, now: float) -> Tuple[np.ndarray, str]:
        """(qd_c, why it is zero or '')."""
        zero = np.zeros(self.n)
        if self._t is None:
            return zero, 'no joy message yet'
        if now - self._t > self.mapping.timeout_s:
            return zero, 'joy silent'
        if not self._buttons[self.mapping.deadman_button]:
            return zero, 'deadman released'
        qd_c = zero.copy()
        for a in self.mapping.axes:
            value = self._axes[a.axis]
            if abs(value) >= self.mapping.deadzone:
                qd_c[a.joint] += a.scale * value
        return qd_c, ''
