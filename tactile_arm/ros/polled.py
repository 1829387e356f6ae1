"""Subscriptions read at a node's own cycle instead of by callbacks (ros2_control's "read").

A node that works at a fixed cycle, or on another input's events, needs the latest messages of
a stream only then: the driver applies the velocity commands at each tick of its 500 Hz loop
(read, update, write), the TacLink estimator reads the joint states when an image pair comes.
A callback for every message of a 500 Hz stream wakes the executor and runs Python 500 times
a second for nothing. A :class:`PolledSubscription` lives on a hidden helper node
(``_<node>_<what>``: ``ros2 node list`` shows it only with ``--all``) that is never added to an
executor: DDS keeps the messages in the subscription's history (its QoS depth), and
:meth:`take` hands over what has arrived, oldest first, when the owner asks.
"""

from typing import Any, List, Tuple

from rclpy.node import Node
from rclpy.qos import QoSProfile


def take_waiting(subscription, limit: int) -> List[Any]:
    """Take up to ``limit`` messages already waiting on ``subscription`` (as its callback would
    get them: serialized bytes for a raw one), outside any executor; an executor it belongs to
    finds nothing left for their events and skips them."""
    taken = []
    while len(taken) < limit:
        with subscription.handle:
            result = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if result is None:
            break
        taken.append(result[0])
    return taken


def newest_waiting(subscription, first: Any, limit: int = 1000) -> Tuple[Any, int]:
    """``first`` (a message the executor just handed to ``subscription``'s callback) or, when
    newer ones already wait behind it, the newest of them; and how many were passed over.

    A node that has fallen behind its input (a stall of the machine, a burst after it) then
    works on the present instead of working through the past: ros2_control's update reads the
    latest state, a camera driver drops the frames it could not process. The executor finds
    nothing left for the passed-over messages' events and skips them."""
    newer = take_waiting(subscription, limit)
    if not newer:
        return first, 0
    return newer[-1], len(newer)


class PolledSubscription:
    """A subscription of ``owner``'s context whose messages are taken, not called back."""

    def __init__(self, owner: Node, msg_type, topic: str, qos: QoSProfile, what: str,
                 raw: bool = True) -> None:
        name = f'_{owner.get_name()}_{what}'
        self.node = Node(name, context=owner.context, namespace=owner.get_namespace(),
                         start_parameter_services=False, enable_rosout=False)
        self.subscription = self.node.create_subscription(msg_type, topic, lambda _m: None,
                                                          qos, raw=raw)
        self.topic = topic

    def take(self, limit: int = 1000) -> List[Any]:
        """What arrived since the last call, oldest first (at most ``limit``)."""
        return take_waiting(self.subscription, limit)

    def destroy(self) -> None:
        self.node.destroy_node()
