"""Counters and /diagnostics messages shared by the nodes."""

from collections import Counter
import math
import time
from typing import Dict, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE


class Counts(Counter):
    """Named event counts (rejected inputs, faults) reported on /diagnostics."""


# s between two warnings of one kind, in every node (refused inputs, faults, lateness)
WARN_PERIOD_S = 1.0


class Refusals:
    """Count a refused input and warn, throttled for each kind apart.

    rclpy's ``throttle_duration_sec`` is per call site, so one kind of refusal hid the others,
    and it costs tens of microseconds a call (it inspects the caller's frame) even when it
    logs nothing: a flood of refused commands cost about ten times as much as accepted ones.
    Here a throttled refusal is a counter and a clock read.
    """

    def __init__(self, logger, counts: Counts, period_s: float) -> None:
        self.logger = logger
        self.counts = counts
        self.period_s = period_s
        self._last: Dict[str, float] = {}

    def __call__(self, key: str, message: str) -> None:
        self.counts[key] += 1
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self.period_s:
            self._last[key] = now
            self.logger.warn(f'{message} (x{self.counts[key]})')


def status(name: str, level: int, message: str, values: Mapping[str, object],
           hardware_id: str = 'sim') -> DiagnosticStatus:
    st = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
    return st


def array(stamp, statuses) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = list(statuses)
    return msg


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f'{v:.6g}'
    return str(v)


def as_dict(msg: DiagnosticStatus) -> Dict[str, str]:
    return {kv.key: kv.value for kv in msg.values}
