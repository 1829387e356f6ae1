"""Scripted joint-velocity profiles of the operator's master arm (the paper's qd_c, Eq. 6).

A profile is a sequence of segments of constant joint velocity, each entered with an optional
linear ramp from the previous velocity, evaluated at time t (s, from the start of the script):
``profile.velocity(t) -> qd_c`` (n,). Sec. IV-B drives the arm "towards a fixture attached to a
force gauge at a constant speed theta_dot_0"; :func:`constant_speed` builds that profile.

YAML, two forms (unknown keys, wrong lengths, non-numbers, NaN are refused with a reason)::

    type: segments              # default when 'segments' is given
    name: approach_and_back     # optional
    n_joints: 6                 # optional, else from the first velocity
    start_velocity: [0, 0, 0, 0, 0, 0]   # before t = 0 and the ramp origin of segment 1
    after: zero                 # after the last segment: 'zero' (default), 'hold', or
                                # 'repeat' (the segments again, from the first; a cycle)
    segments:
      - {duration: 2.0, velocity: [0.2, 0, 0, 0, 0, 0], ramp: 0.1}
      - {duration: .inf, velocity: [0, 0, 0, 0, 0, 0]}

    type: constant_speed        # constant speed toward the fixture on one joint
    n_joints: 6
    joint: 0                    # 0-based (the paper's joint 1, the base)
    speed: 0.2                  # rad/s; the sign is the direction toward the fixture
    start_time: 0.0             # s at rest first
    ramp: 0.0                   # s to reach the speed
    duration: .inf              # s at speed after the ramp, then 'after'
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Mapping, Sequence, Tuple, Union

import numpy as np
import yaml

AFTER_POLICIES = ('zero', 'hold', 'repeat')
_SEGMENTS_KEYS = {'type', 'name', 'n_joints', 'start_velocity', 'after', 'segments'}
_SEGMENT_KEYS = {'duration', 'velocity', 'ramp'}
_CONSTANT_KEYS = {'type', 'name', 'n_joints', 'joint', 'speed', 'start_time', 'ramp', 'duration',
                  'after'}


def _number(where: str, value: Any, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f'{where} must be a number, got {value!r}')
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ValueError(f'{where} must be finite, got {value}')
    return value


def _vector(where: str, value: Any, n: int) -> Tuple[float, ...]:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise ValueError(f'{where} must be a list of {n} numbers, got {value!r}')
    if len(value) != n:
        raise ValueError(f'{where} must have {n} entries (n_joints), got {len(value)}')
    return tuple(_number(f'{where}[{i}]', v) for i, v in enumerate(value))


def _check_keys(where: str, data: Mapping[str, Any], allowed: set) -> None:
    if not isinstance(data, Mapping):
        raise ValueError(f'{where} must be a mapping, got {type(data).__name__}')
    unknown = sorted(set(map(str, data)) - allowed)
    if unknown:
        raise ValueError(f'{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}')


@dataclass(frozen=True)
class Segment:
    """Constant joint velocity for ``duration`` s, reached by a linear ramp of ``ramp`` s."""

    duration: float
    velocity: Tuple[float, ...]
    ramp: float = 0.0

    def __post_init__(self) -> None:
        if not (self.duration > 0.0):
            raise ValueError(f'segment duration must be > 0 s, got {self.duration}')
        if not (math.isfinite(self.ramp) and 0.0 <= self.ramp <= self.duration):
            raise ValueError(f'segment ramp must be in [0, duration = {self.duration}] s, '
                             f'got {self.ramp}')
        if not all(math.isfinite(v) for v in self.velocity):
            raise ValueError(f'segment velocity must be finite, got {self.velocity}')


@dataclass(frozen=True)
class VelocityProfile:
    """A scripted qd_c(t): segments after ``start_velocity``, then ``after`` ('zero', 'hold'
    or 'repeat': the segments again from the first, for ever)."""

    segments: Tuple[Segment, ...]
    start_velocity: Tuple[float, ...]
    after: str = 'zero'
    name: str = ''

    def __post_init__(self) -> None:
        n = len(self.start_velocity)
        if n == 0:
            raise ValueError('a profile needs at least one joint')
        if not self.segments:
            raise ValueError('a profile needs at least one segment')
        for i, seg in enumerate(self.segments):
            if len(seg.velocity) != n:
                raise ValueError(f'segment {i}: velocity must have {n} entries, '
                                 f'got {len(seg.velocity)}')
            if math.isinf(seg.duration) and i != len(self.segments) - 1:
                raise ValueError(f'segment {i}: only the last segment may last forever')
        if not all(math.isfinite(v) for v in self.start_velocity):
            raise ValueError('start_velocity must be finite')
        if self.after not in AFTER_POLICIES:
            raise ValueError(f'after must be one of {AFTER_POLICIES}, got {self.after!r}')
        if self.after == 'repeat' and math.isinf(self.segments[-1].duration):
            raise ValueError("after 'repeat' needs segments of finite duration")
        starts = np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])])
        object.__setattr__(self, '_starts', starts)

    @property
    def n_joints(self) -> int:
        return len(self.start_velocity)

    @property
    def duration(self) -> float:
        """Total scripted time in s (inf if the last segment lasts forever)."""
        return float(self._starts[-1])

    def velocity(self, t: float) -> np.ndarray:
        """qd_c(t) (n,), in rad/s."""
        t = float(t)
        if math.isnan(t):
            raise ValueError('t must not be NaN')
        if t < 0.0:
            return np.asarray(self.start_velocity, dtype=float)
        if t >= self.duration:
            if self.after == 'repeat':
                return self.velocity(math.fmod(t, self.duration))
            if self.after == 'hold':
                return np.asarray(self.segments[-1].velocity, dtype=float)
            return np.zeros(self.n_joints)
        i = int(np.searchsorted(self._starts, t, side='right')) - 1
        seg = self.segments[i]
        target = np.asarray(seg.velocity, dtype=float)
        local = t - self._starts[i]
        if seg.ramp > 0.0 and local < seg.ramp:
            origin = np.asarray(self.segments[i - 1].velocity if i > 0 else self.start_velocity,
                                dtype=float)
            return origin + (target - origin) * (local / seg.ramp)
        return target

    def sample(self, times: Sequence[float]) -> np.ndarray:
        """qd_c at each time: (len(times), n)."""
        return np.stack([self.velocity(t) for t in np.asarray(times, dtype=float).reshape(-1)])


def constant_speed(speed: float, n_joints: int = 6, joint: int = 0, start_time: float = 0.0,
                   ramp: float = 0.0, duration: float = math.inf, after: str = 'zero',
                   name: str = 'constant_speed') -> VelocityProfile:
    """At rest for ``start_time`` s, then ``speed`` rad/s on ``joint`` (ramped over ``ramp`` s)
    for ``duration`` s after the ramp: the approach toward the fixture of Sec. IV-B."""
    n_joints = int(n_joints)
    if n_joints < 1:
        raise ValueError(f'n_joints must be >= 1, got {n_joints}')
    if not 0 <= joint < n_joints:
        raise ValueError(f'joint must be in [0, {n_joints}), got {joint}')
    speed = _number('speed', speed)
    start_time = _number('start_time', start_time)
    ramp = _number('ramp', ramp)
    duration = _number('duration', duration, allow_inf=True)
    if start_time < 0.0 or ramp < 0.0 or duration < 0.0 or ramp + duration <= 0.0:
        raise ValueError('need start_time >= 0, ramp >= 0, duration >= 0 and ramp + duration > 0')
    rest = tuple([0.0] * n_joints)
    moving = list(rest)
    moving[joint] = speed
    segments = []
    if start_time > 0.0:
        segments.append(Segment(start_time, rest))
    segments.append(Segment(ramp + duration, tuple(moving), ramp))
    return VelocityProfile(tuple(segments), rest, after, name)


def profile_from_dict(data: Mapping[str, Any]) -> VelocityProfile:
    """A profile from parsed YAML (see the module docstring), or ValueError with the reason."""
    if not isinstance(data, Mapping):
        raise ValueError(f'a profile must be a mapping, got {type(data).__name__}')
    kind = data.get('type', 'segments')
    name = str(data.get('name', ''))
    after = data.get('after', 'zero')
    if after not in AFTER_POLICIES:
        raise ValueError(f'after must be one of {AFTER_POLICIES}, got {after!r}')
    if kind == 'constant_speed':
        _check_keys('constant_speed profile', data, _CONSTANT_KEYS)
        if 'speed' not in data:
            raise ValueError('constant_speed profile: missing key speed')
        n = data.get('n_joints', 6)
        joint = data.get('joint', 0)
        for key, value in (('n_joints', n), ('joint', joint)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f'{key} must be an integer, got {value!r}')
        return constant_speed(data['speed'], n, joint, data.get('start_time', 0.0),
                              data.get('ramp', 0.0), data.get('duration', math.inf), after,
                              name or 'constant_speed')
    if kind != 'segments':
        raise ValueError(f"unknown profile type {kind!r}; use 'segments' or 'constant_speed'")
    _check_keys('segments profile', data, _SEGMENTS_KEYS)
    raw_segments = data.get('segments')
    if not isinstance(raw_segments, Sequence) or isinstance(raw_segments, (str, bytes)) \
            or not raw_segments:
        raise ValueError('segments profile: segments must be a non-empty list')
    n = data.get('n_joints')
    if n is None:
        first = raw_segments[0]
        velocity = first.get('velocity') if isinstance(first, Mapping) else None
        if not isinstance(velocity, Sequence) or isinstance(velocity, (str, bytes)):
            raise ValueError('segments[0].velocity must be a list (or give n_joints)')
        n = len(velocity)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f'n_joints must be a positive integer, got {n!r}')
    start = (_vector('start_velocity', data['start_velocity'], n)
             if 'start_velocity' in data else tuple([0.0] * n))
    segments = []
    for i, raw in enumerate(raw_segments):
        where = f'segments[{i}]'
        _check_keys(where, raw, _SEGMENT_KEYS)
        for key in ('duration', 'velocity'):
            if key not in raw:
                raise ValueError(f'{where}: missing key {key}')
        segments.append(Segment(_number(f'{where}.duration', raw['duration'], allow_inf=True),
                                _vector(f'{where}.velocity', raw['velocity'], n),
                                _number(f'{where}.ramp', raw.get('ramp', 0.0))))
    return VelocityProfile(tuple(segments), start, after, name)


def profile_from_yaml(text: str) -> VelocityProfile:
    """Parse YAML text into a profile."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f'profile is not valid YAML: {exc}') from None
    return profile_from_dict(data)


def load_profile(path: Union[str, Path]) -> VelocityProfile:
    """Read a profile from a YAML file."""
    return profile_from_yaml(Path(path).read_text())
