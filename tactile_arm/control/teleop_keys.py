"""The operator's keys and status line for the interactive ``teleop`` (pure, no rclpy, no tty).

Keys (latched, like teleop_twist_keyboard: a jog runs until stopped)::

    d, +, right arrow   jog the selected joint +  (joint 1 +: toward the force-gauge fixture)
    a, -, left arrow    jog the selected joint -
    space, s            stop (all joints zero)
    1 .. 9              select the joint to jog (1 = the base, the paper's joint 1); stops
    ], up arrow         faster by one step      [, down arrow   slower by one step
    r                   resume after a reaction (the controller's ~/clear; refused while the
                        contact is still there); the jog stops: choose the way out
    p                   reset a protective stop: asks first, y confirms, any other key cancels
    q, Ctrl-D           quit (a zero command is sent first)

:func:`decode_keys` turns raw terminal bytes into key names, :class:`KeyJog` the keys into the
operator's joint velocity qd_c, :func:`status_line` formats what the operator sees: the command
and the contact force vector of ``/contact/wrench`` (the force feedback of paper 000's future
work, shown as numbers), and :func:`hold_notice` what holds the arm and which key resumes.
"""

import math
from typing import List, Optional, Sequence

import numpy as np

KEY_HELP = ('keys: d/+/right jog +, a/-/left jog -, space/s stop, 1-9 joint, ]/up faster, '
            '[/down slower, r resume after a reaction, p reset a protective stop, q quit')
RESET_QUESTION = 'reset the protective stop? y: yes, any other key: no'
ENGAGED = ('reactive', 'stopped')     # the controller's modes of a latched reaction
_ARROWS = {b'\x1b[A': 'up', b'\x1b[B': 'down', b'\x1b[C': 'right', b'\x1b[D': 'left',
           b'\x1bOA': 'up', b'\x1bOB': 'down', b'\x1bOC': 'right', b'\x1bOD': 'left'}
_ACTIONS = {'d': 'plus', '+': 'plus', 'right': 'plus', 'a': 'minus', '-': 'minus',
            'left': 'minus', ' ': 'stop', 's': 'stop', ']': 'faster', 'up': 'faster',
            '[': 'slower', 'down': 'slower', 'q': 'quit', 'Q': 'quit', '\x04': 'quit',
            'r': 'resume', 'R': 'resume', 'p': 'reset_ask', 'P': 'reset_ask'}


def decode_keys(data: bytes) -> List[str]:
    """Raw bytes from a terminal in cbreak mode -> key names (arrows as 'up', 'left', ...)."""
    keys: List[str] = []
    i = 0
    while i < len(data):
        seq = data[i:i + 3]
        if seq in _ARROWS:
            keys.append(_ARROWS[seq])
            i += 3
            continue
        keys.append(chr(data[i]) if data[i] < 128 else '')
        i += 1
    return [k for k in keys if k]


class KeyJog:
    """Keys -> the operator's joint velocity command qd_c (n,)."""

    def __init__(self, n_joints: int = 6, joint: int = 0, speed: float = 0.2,
                 speed_step: float = 0.05, max_speed: float = 1.0) -> None:
        if n_joints < 1 or not 0 <= joint < n_joints:
            raise ValueError(f'need n_joints >= 1 and 0 <= joint < n_joints, got {n_joints}, '
                             f'{joint}')
        for name, value in (('speed', speed), ('speed_step', speed_step),
                            ('max_speed', max_speed)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f'{name} must be finite and >= 0, got {value}')
        if speed > max_speed:
            raise ValueError(f'speed {speed} is above max_speed {max_speed}')
        self.n_joints = n_joints
        self.joint = joint
        self.speed = float(speed)
        self.speed_step = float(speed_step)
        self.max_speed = float(max_speed)
        self.direction = 0      # -1, 0, +1 on the selected joint
        self.quit = False
        self.asking = False     # the protective-stop reset waits for y

    @property
    def velocity(self) -> np.ndarray:
        """qd_c: the jog speed on the selected joint in the chosen direction, zero elsewhere."""
        qd_c = np.zeros(self.n_joints)
        qd_c[self.joint] = self.direction * self.speed
        return qd_c

    def press(self, key: str) -> Optional[str]:
        """Apply one key; returns what it did ('plus', 'stop', 'joint', 'resume',
        'reset_ask', 'reset_confirmed', 'reset_cancelled', ...) or None (ignored). After
        'reset_ask' the next key answers: y confirms, any other is consumed and cancels."""
        if self.asking:
            self.asking = False
            return 'reset_confirmed' if key in ('y', 'Y') else 'reset_cancelled'
        if key.isdigit() and key != '0':
            joint = int(key) - 1
            if joint >= self.n_joints:
                return None
            self.joint = joint
            self.direction = 0
            return 'joint'
        action = _ACTIONS.get(key)
        if action == 'plus':
            self.direction = 1
        elif action == 'minus':
            self.direction = -1
        elif action == 'stop':
            self.direction = 0
        elif action == 'faster':
            self.speed = min(self.max_speed, self.speed + self.speed_step)
        elif action == 'slower':
            self.speed = max(0.0, self.speed - self.speed_step)
        elif action == 'quit':
            self.direction = 0
            self.quit = True
        elif action in ('resume', 'reset_ask'):
            self.direction = 0      # after a hold the operator chooses the way out
            self.asking = action == 'reset_ask'
        return action


def hold_notice(controller_mode: str, protective_stop: bool) -> str:
    """What holds the arm and the key that resumes, or '' when nothing does."""
    if protective_stop:
        return 'PROTECTIVE STOP holds the arm: p resets (asks first)'
    if controller_mode in ENGAGED:
        return f'REACTION ({controller_mode}) holds the arm: r resumes'
    if controller_mode == 'fail_safe':
        return 'FAIL-SAFE holds the arm: no fresh contact estimate'
    return ''


def status_line(t: float, qd_c: Sequence[float], force: Optional[Sequence[float]],
                controller_mode: str = '', label: str = '', notice: str = '') -> str:
    """One line for the operator: sim time, the moving joints' commands, the contact force,
    the controller's mode and a ``notice`` (what holds the arm, an answer, a question)."""
    qd_c = np.asarray(qd_c, dtype=float)
    moving = [f'j{i + 1} {v:+.3f}' for i, v in enumerate(qd_c) if v != 0.0]
    parts = [f't={t:8.3f} s']
    if label:
        parts.append(label)
    parts.append('qd_c ' + (', '.join(moving) if moving else 'zero') + ' rad/s')
    if force is None:
        parts.append('F: no /contact/wrench yet')
    else:
        f = np.asarray(force, dtype=float)
        magnitude = np.linalg.norm(f)
        parts.append(f'F [{f[0]:+6.2f} {f[1]:+6.2f} {f[2]:+6.2f}] N |F| {magnitude:5.2f} N')
    if controller_mode:
        parts.append(f'controller: {controller_mode}')
    if notice:
        parts.append(notice)
    return ' | '.join(parts)
