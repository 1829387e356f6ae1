"""Counters and /diagnostics messages shared by the nodes."""

from collections import Counter
from typing import Dict, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE


class Counts(Counter):
    """Named event counts (rejected inputs, faults) reported on /diagnostics."""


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
