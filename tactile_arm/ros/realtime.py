"""A node of the sensing-to-command chain takes its real-time priority (tactile_arm.scheduling)."""

from rclpy.node import Node

from tactile_arm.ros import diagnostics as diag
from tactile_arm.scheduling import Scheduling, set_thread_priority


def apply_thread_priority(node: Node, priority: int) -> Scheduling:
    """Set ``priority`` (the node's ``thread_priority``) on every thread of the process and log
    what it got: info when granted, a warning when refused (the node runs on, normally)."""
    got = set_thread_priority(priority)
    log = node.get_logger()
    if got.error:
        log.warn(f'thread_priority {priority}: {got.error}; under load the sensing-to-command '
                 'latency grows and the fail-safe may trip (docs/architecture.md, "Real time")')
    elif priority:
        log.info(f'threads under {got.text}')
    return got


def scheduling_status(name: str, got: Scheduling):
    """``<name>: scheduling`` for /diagnostics: WARN when the asked priority was refused."""
    return diag.status(f'{name}: scheduling', diag.WARN if got.error else diag.OK, got.text,
                       {'policy': got.policy, 'priority': got.priority,
                        'thread_priority': got.asked})
