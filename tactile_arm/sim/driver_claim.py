"""One arm driver per domain: the claim each driver publishes, and who yields (no rclpy here).

Two drivers on one ROS domain interleave two arms in one ``/joint_states`` stream. The start
gate's graph check (``exclusive_check_s``) sees a running driver only if discovery has matched
it within that window, which a loaded machine or a late network link does not promise. So each
driver also publishes a claim on a hidden, transient-local topic and listens to the others'
for as long as it runs: whenever two drivers discover each other, however late, both read the
other's claim, and the one that started later stops (exit 2) while the first runs on. The
order is the wall clock at each driver's start, ties broken by host, pid and node name, so
both sides reach the same verdict without talking further.
"""

from dataclasses import dataclass
import json
import os
import socket
import time
from typing import Optional, Tuple

CLAIM_TOPIC = '/_tactile_arm/arm_driver_claim'   # hidden: `bag record -a` leaves it out
CLAIM_VERSION = 1


@dataclass(frozen=True)
class DriverClaim:
    """Who runs the arm: a driver's node, host, pid and start time (wall ns)."""

    node: str
    host: str
    pid: int
    started_ns: int

    @classmethod
    def mine(cls, node: str, started_ns: Optional[int] = None) -> 'DriverClaim':
        return cls(node, socket.gethostname(), os.getpid(),
                   time.time_ns() if started_ns is None else int(started_ns))

    @property
    def order(self) -> Tuple[int, str, int, str]:
        return (self.started_ns, self.host, self.pid, self.node)

    def is_me(self, other: 'DriverClaim') -> bool:
        return (self.node, self.host, self.pid) == (other.node, other.host, other.pid)

    def yields_to(self, other: 'DriverClaim') -> bool:
        """True if this driver started after ``other`` and must stop."""
        return not self.is_me(other) and other.order < self.order

    def describe(self) -> str:
        started = time.strftime('%H:%M:%S', time.localtime(self.started_ns / 1e9))
        return f'{self.node} (pid {self.pid} on {self.host}, started {started})'

    def encode(self) -> str:
        return json.dumps({'version': CLAIM_VERSION, 'node': self.node, 'host': self.host,
                           'pid': self.pid, 'started_ns': self.started_ns}, sort_keys=True)

    @classmethod
    def decode(cls, text: str) -> 'DriverClaim':
        """The claim in ``text``; ValueError naming what is wrong with a malformed one."""
        try:
            data = json.loads(text)
        except (TypeError, ValueError) as err:
            raise ValueError(f'not JSON ({err})') from None
        if not isinstance(data, dict):
            raise ValueError('not a JSON object')
        if data.get('version') != CLAIM_VERSION:
            raise ValueError(f'version {data.get("version")!r}, expected {CLAIM_VERSION}')
        kinds = {'node': str, 'host': str, 'pid': int, 'started_ns': int}
        for key, kind in kinds.items():
            value = data.get(key)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise ValueError(f'{key} is {value!r}, expected {kind.__name__}')
        return cls(data['node'], data['host'], data['pid'], data['started_ns'])
