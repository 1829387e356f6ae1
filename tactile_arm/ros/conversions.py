"""Messages <-> numpy, small typed functions (in the style of sensor_msgs_py.point_cloud2)."""

from typing import Dict, Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState, PointCloud2, PointField

_FLOAT32 = PointField.FLOAT32


def to_time(seconds: float) -> Time:
    """Seconds (sim time) -> builtin_interfaces/Time, exact to the nanosecond."""
    ns = int(round(seconds * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def joint_state(stamp: Time, names: Sequence[str], position: np.ndarray,
                velocity: np.ndarray, effort: np.ndarray) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = position.tolist()
    msg.velocity = velocity.tolist()
    msg.effort = effort.tolist()
    return msg


def point_cloud(stamp: Time, frame_id: str, columns: Sequence[str],
                data: np.ndarray) -> PointCloud2:
    """An unorganised float32 PointCloud2 with one field per column of ``data`` (K, C)."""
    data = np.ascontiguousarray(data, dtype=np.float32).reshape(-1, len(columns))
    msg = PointCloud2()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height = 1
    msg.width = data.shape[0]
    msg.fields = [PointField(name=c, offset=4 * i, datatype=_FLOAT32, count=1)
                  for i, c in enumerate(columns)]
    msg.is_bigendian = False
    msg.point_step = 4 * len(columns)
    msg.row_step = msg.point_step * msg.width
    msg.is_dense = True
    msg.data = data.tobytes()
    return msg


def read_point_cloud(msg: PointCloud2) -> Tuple[Tuple[str, ...], np.ndarray]:
    """(field names, (K, C) float32 array) of a float32 PointCloud2 written by point_cloud."""
    names = tuple(f.name for f in msg.fields)
    if any(f.datatype != _FLOAT32 or f.count != 1 for f in msg.fields):
        raise ValueError('only float32 scalar fields are supported')
    if msg.point_step != 4 * len(names):
        raise ValueError(f'point_step {msg.point_step} does not match {len(names)} fields')
    buf = np.frombuffer(bytes(msg.data), dtype=np.float32)
    expected = msg.width * msg.height * len(names)
    if buf.size != expected:
        raise ValueError(f'point cloud holds {buf.size} floats, expected {expected}')
    return names, buf.reshape(-1, len(names))


class JointIndex:
    """Positions of a fixed list of joints in messages' name lists (cached per name list)."""

    def __init__(self, joints: Sequence[str]) -> None:
        self.joints = tuple(joints)
        self._cache: Dict[Tuple[str, ...], Optional[np.ndarray]] = {}

    def __call__(self, names: Sequence[str]) -> Optional[np.ndarray]:
        """Indices of our joints in ``names``, or None if one of them is missing."""
        key = tuple(names)
        if key not in self._cache:
            where = {n: i for i, n in enumerate(key)}
            self._cache[key] = (np.array([where[j] for j in self.joints])
                                if all(j in where for j in self.joints) else None)
        return self._cache[key]
