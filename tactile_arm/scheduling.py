"""Real-time scheduling of the sensing-to-command chain: pure, no rclpy.

On a loaded machine the latency of the chain (skin -> camera -> estimator -> controller) is
set by the scheduler, not by the work per message: with the graph, a recorder and a viewer
sharing two cores, a frame waits behind whichever process holds the CPU, and three late
frames in a row trip the controller's fail-safe (30 ms of silence). A real robot's control
stack gives its loop a real-time priority: ros2_control's controller manager runs its update
thread under ``SCHED_FIFO`` (priority 50 by default) and warns when it cannot. The nodes of the
chain do the same with the read-only parameter ``thread_priority``: every thread of the process
(the executor's and the DDS receive threads) gets ``SCHED_FIFO`` at that priority, so a frame
or an estimate is handled as soon as it arrives, ahead of the operator, the recorder, the
viewer and the simulated arm itself (which is paced by the wall clock and catches up).

The nodes block when idle (event-driven), so a real-time node takes the CPU only for the work
of its messages; the kernel's real-time throttling (``/proc/sys/kernel/sched_rt_runtime_us``,
95 % by default) keeps a runaway one from locking the machine. Setting it needs
``CAP_SYS_NICE`` (root) or an ``rtprio`` limit (``/etc/security/limits.conf``); without it the
node runs under the normal scheduler and says so (a warning and ``/diagnostics``), as
ros2_control does. ``thread_priority: 0`` asks for the normal scheduler.
"""

from dataclasses import dataclass
import os
from typing import List

from tactile_arm.params import ParamSpec

DEFAULT_PRIORITY = 50           # ros2_control's controller_manager thread_priority
MAX_PRIORITY = 99


def thread_priority_spec(default: int = DEFAULT_PRIORITY) -> ParamSpec:
    """The ``thread_priority`` parameter of a node of the chain."""
    return ParamSpec('thread_priority', default,
                     'SCHED_FIFO priority of all the node\'s threads (1-99), so its inputs are '
                     'handled ahead of the rest of the machine, as ros2_control\'s update '
                     'thread; 0: the normal scheduler. Needs CAP_SYS_NICE or an rtprio limit; '
                     'without it the node warns and runs normally',
                     min_value=0, max_value=MAX_PRIORITY, read_only=True)


@dataclass(frozen=True)
class Scheduling:
    """What a process got: ``policy`` 'SCHED_FIFO' or 'SCHED_OTHER', its priority, and a
    reason when the asked priority could not be set ('' otherwise)."""

    policy: str
    priority: int
    asked: int
    error: str = ''

    @property
    def text(self) -> str:
        got = (f'SCHED_FIFO priority {self.priority}' if self.policy == 'SCHED_FIFO'
               else 'the normal scheduler')
        return got if not self.error else f'{got} ({self.error})'


def _threads() -> List[int]:
    try:
        return sorted(int(t) for t in os.listdir('/proc/self/task'))
    except OSError:             # no procfs: this thread only
        return [0]


def set_thread_priority(priority: int) -> Scheduling:
    """Put every thread of this process under SCHED_FIFO at ``priority`` (0: the normal
    scheduler); threads started later inherit it from the thread that starts them. Never
    raises for a refusal: the result says what the process got and why."""
    if isinstance(priority, bool) or not isinstance(priority, int) or not (
            0 <= priority <= MAX_PRIORITY):
        raise ValueError(f'thread_priority must be an integer in [0, {MAX_PRIORITY}], '
                         f'got {priority!r}')
    if priority == 0:
        policy, param = os.SCHED_OTHER, os.sched_param(0)
    else:
        policy, param = os.SCHED_FIFO, os.sched_param(priority)
    error = ''
    for tid in _threads():
        try:
            os.sched_setscheduler(tid, policy, param)
        except ProcessLookupError:
            continue            # a thread that ended meanwhile
        except (PermissionError, OSError) as exc:
            error = (f'SCHED_FIFO {priority} refused ({exc.strerror or exc}): needs '
                     'CAP_SYS_NICE or an rtprio limit; running under the normal scheduler')
            for t in _threads():            # all or nothing: no half real-time process
                try:
                    os.sched_setscheduler(t, os.SCHED_OTHER, os.sched_param(0))
                except OSError:
                    pass
            break
    return current(priority, error)


def current(asked: int = 0, error: str = '') -> Scheduling:
    """The policy and priority of the calling thread."""
    policy = os.sched_getscheduler(0)
    name = 'SCHED_FIFO' if policy == os.SCHED_FIFO else (
        'SCHED_RR' if policy == os.SCHED_RR else 'SCHED_OTHER')
    return Scheduling(name, os.sched_getparam(0).sched_priority, asked, error)
