"""The live plots of the web viewer (issue 12): the last ``window_s`` of the run, pure (no
rclpy, no web code).

Each sample is what the view drew at one of its frames: the time (the joint state's stamp),
f_c = |F_c| of the contact estimate (Eq. 6's contact condition compares it with eps_c) against
the gauge's force, the operator's qd_c and the controller's qd_d of the plotted joints, and the
controller's mode as a level (:data:`MODE_LEVELS`). A field with nothing yet is NaN, which the
plot leaves as a gap.
"""

from collections import deque
from typing import Deque, Dict, Optional, Sequence, Tuple

import numpy as np

# the controller's modes (control/common.py Mode, control/controller.py), as plot levels
MODE_LEVELS = {'waiting': 0.0, 'pass_through': 1.0, 'reactive': 2.0, 'stopped': 3.0,
               'hold': 4.0, 'fail_safe': 5.0, 'refused': 6.0}


class ViewHistory:
    """Samples of the last ``window_s`` seconds, oldest first."""

    def __init__(self, joints: Sequence[str], window_s: float = 10.0) -> None:
        if not window_s > 0.0:
            raise ValueError('window_s must be > 0')
        self.joints = tuple(joints)
        self.window_s = float(window_s)
        self._rows: Deque[Tuple[float, ...]] = deque()

    def add(self, t: float, f_c: Optional[float], gauge: Optional[float],
            qd_c: Optional[Sequence[float]], qd_d: Optional[Sequence[float]],
            mode: Optional[str]) -> None:
        """One frame's sample; a time before the newest one starts the window again (a reset
        world, a replayed bag)."""
        if self._rows and t < self._rows[-1][0]:
            self._rows.clear()
        n = len(self.joints)

        def joints(values) -> Tuple[float, ...]:
            if values is None or len(values) != n:
                return (np.nan,) * n
            return tuple(float(v) for v in values)

        level = MODE_LEVELS.get(mode, np.nan) if mode is not None else np.nan
        self._rows.append((float(t), np.nan if f_c is None else float(f_c),
                           np.nan if gauge is None else float(gauge))
                          + joints(qd_c) + joints(qd_d) + (level,))
        while self._rows and self._rows[0][0] < t - self.window_s:
            self._rows.popleft()

    def __len__(self) -> int:
        return len(self._rows)

    def series(self) -> Dict[str, np.ndarray]:
        """Columns: ``t`` (s before the newest sample, <= 0), ``f_c``, ``gauge``,
        ``qd_c/<joint>``, ``qd_d/<joint>``, ``mode``."""
        n = len(self.joints)
        rows = np.array(self._rows, dtype=float).reshape(-1, 4 + 2 * n)
        out = {'t': rows[:, 0] - (rows[-1, 0] if len(rows) else 0.0),
               'f_c': rows[:, 1], 'gauge': rows[:, 2], 'mode': rows[:, -1]}
        for i, name in enumerate(self.joints):
            out[f'qd_c/{name}'] = rows[:, 3 + i]
            out[f'qd_d/{name}'] = rows[:, 3 + n + i]
        return out
