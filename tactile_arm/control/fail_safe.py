"""The controller's fail-safe on a silent contact estimate (issue 5): pure, no rclpy.

The reactive strategies are only as safe as the contact estimate they react to. When the
estimate (``/contact/wrench``, expected at ``expected_rate_hz``, the TacLink's 100 Hz camera
rate by default) has been silent for more than ``timeout_periods`` of its periods, the controller
cannot see a collision: it commands zero velocity. Times are the controller's clock (the sim
time of the latest ``/joint_states``), the age is measured from the *receipt* of the last good
estimate, so an estimator's own latency does not count as silence. When the caller also gives
the wall-clock time (the node does), the estimate is silent only if it is older than the timeout
on both clocks: after a stall of the machine, a burst of queued joint states may be handled just
before the estimates queued with them, which is not silence (the sim-time age alone would say
so); a slow lockstep sim is still judged in sim time.

- **hold**: silent -> zero velocity, whatever the arm does (a stationary arm loses nothing).
- **tripped**: silent while the arm moves or is asked to move (|qd| or |demand| above
  ``moving_velocity``) -> the fail-safe trips; it is an error (``/diagnostics`` ERROR) and stays
  tripped, the arm held, until a good estimate arrives again. Silence while the arm rests and
  nobody asks it to move is only a warning (e.g. before the estimator has started).
- A non-finite estimate is not a sign of life: it is refused by the caller and does not reset
  the age, so a stream of NaN trips the fail-safe like silence.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

import numpy as np


@dataclass(frozen=True)
class WatchdogConfig:
    """Expected estimate rate (Hz), silence allowed (periods), 'moving' threshold (rad/s)."""

    expected_rate_hz: float = 100.0
    timeout_periods: float = 3.0
    moving_velocity: float = 0.01

    def __post_init__(self) -> None:
        if not (math.isfinite(self.expected_rate_hz) and self.expected_rate_hz > 0.0):
            raise ValueError(f'expected_rate_hz must be finite and > 0, '
                             f'got {self.expected_rate_hz}')
        if not (math.isfinite(self.timeout_periods) and self.timeout_periods >= 1.0):
            raise ValueError(f'timeout_periods must be finite and >= 1, '
                             f'got {self.timeout_periods}')
        if not (math.isfinite(self.moving_velocity) and self.moving_velocity >= 0.0):
            raise ValueError(f'moving_velocity must be finite and >= 0, '
                             f'got {self.moving_velocity}')

    @property
    def timeout_s(self) -> float:
        """Silence longer than this trips: timeout_periods / expected_rate_hz (s)."""
        return self.timeout_periods / self.expected_rate_hz


@dataclass(frozen=True)
class WatchdogStatus:
    """The verdict at one control step."""

    hold: bool        # command zero velocity now
    tripped: bool     # the fail-safe is active (silent while moving): an error
    age: float        # s since the last good estimate (inf if none yet)
    message: str


class ContactWatchdog:
    """Tracks the age of the contact estimate and trips on silence while moving."""

    def __init__(self, config: WatchdogConfig = WatchdogConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._last: Optional[float] = None
        self._last_wall: Optional[float] = None
        self.tripped = False
        self.trips = 0          # how many times the fail-safe tripped

    def heard(self, t: float, wall: Optional[float] = None) -> bool:
        """A good estimate was received at controller time t (and wall-clock time ``wall``,
        s, monotonic); True if this ends a trip."""
        self._last = float(t)
        self._last_wall = None if wall is None else float(wall)
        ended = self.tripped
        self.tripped = False
        return ended

    def age(self, t: float) -> float:
        if self._last is None:
            return math.inf
        return max(0.0, float(t) - self._last)

    def check(self, t: float, qd: Sequence[float], demand: Sequence[float],
              wall: Optional[float] = None) -> WatchdogStatus:
        """The verdict at controller time t (and wall-clock time ``wall``) for the measured
        velocities qd and the demanded ones."""
        cfg = self.config
        age = self.age(t)
        timeout = cfg.timeout_s + 1e-9   # 3 periods exactly is not yet silence
        if age <= timeout or (wall is not None and self._last_wall is not None
                              and wall - self._last_wall <= timeout):
            return WatchdogStatus(False, False, age, '')
        limit = cfg.moving_velocity
        moving = bool(np.max(np.abs(qd), initial=0.0) > limit
                      or np.max(np.abs(demand), initial=0.0) > limit)
        what = ('no contact estimate yet' if self._last is None else
                f'contact estimate silent for {1e3 * age:.0f} ms '
                f'(> {cfg.timeout_periods:g} periods of {cfg.expected_rate_hz:g} Hz)')
        if moving and not self.tripped:
            self.tripped = True
            self.trips += 1
        if self.tripped:
            return WatchdogStatus(True, True, age, f'fail-safe: {what} while moving: '
                                  'holding zero velocity until it resumes')
        return WatchdogStatus(True, False, age, f'{what}; arm at rest: holding zero velocity')
