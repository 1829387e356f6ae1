"""Errors of the bag library: every one names the file and the problem."""

from pathlib import Path
from typing import Optional, Union


class BagError(Exception):
    """A bag, a bag file or a request on a bag that cannot be honoured.

    ``path`` is the file (or directory) the problem is in, ``problem`` says what is wrong.
    """

    def __init__(self, path: Optional[Union[str, Path]], problem: str) -> None:
        self.path = None if path is None else Path(path)
        self.problem = problem
        super().__init__(problem if path is None else f'{path}: {problem}')


class NotABagError(BagError):
    """The path is neither a rosbag2 directory, nor an MCAP file (a foreign file)."""


class CorruptFileError(BagError):
    """An MCAP file is truncated or damaged; what comes before the damage is still readable."""


class MetadataError(BagError):
    """``metadata.yaml`` is missing, unreadable or disagrees with the bag's files."""


class UnknownMessageTypeError(BagError):
    """No ``.msg`` definition for a message type under any search prefix."""
