"""The stop request of a node process: Ctrl-C / SIGTERM, seen between two callbacks.

Plain Python (no rclpy), so that an executable installs it before it imports its node and
rclpy: a Ctrl-C while a node is still starting (importing takes seconds on a loaded 2-core
machine) is then a clean stop too, and not a KeyboardInterrupt traceback from inside an import.
"""

import signal
from typing import Optional

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """The first SIGINT / SIGTERM asks the node to stop (``signal`` is set, nothing is raised);
    a second one raises KeyboardInterrupt at once, for a process stuck outside its spin loop."""

    def __init__(self) -> None:
        self.signal: Optional[int] = None

    def __call__(self, signum, frame) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signum

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def install(self) -> None:
        """Handle SIGINT and SIGTERM (again: a request that already came is kept)."""
        for sig in STOP_SIGNALS:
            signal.signal(sig, self)


# One per process: the executable's entry installs it, and the node's spin loop reads it.
PROCESS_STOP = StopRequest()
