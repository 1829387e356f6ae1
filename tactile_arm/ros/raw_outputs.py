"""Serialized (CDR) messages of fixed layout for the high-rate publishers (``publish(bytes)``).

The 500 Hz streams of the driver and the controller have the same shape every time: a
``sensor_msgs/JointState`` of the same joint names, a ``std_msgs/Float64MultiArray`` of the same
length, a stamped wrench or point. Building the rclpy message and letting rclpy convert it costs
about 8 us a publish; filling the stamp and the numbers into a byte template made once costs
about 2 us (``../shared/DESIGN.md``, measured with these wheels). The layout is the one
:mod:`tactile_arm.ros.raw_inputs` reads (plain little-endian CDR, XCDR1: fields aligned to their
size, at most 8, relative to the end of the 4-byte encapsulation header); a unit test checks
each template against rclpy's own deserialization. Nothing here imports rclpy.
"""

import struct
from typing import Sequence

import numpy as np

_ORIGIN = 4
_HEADER = b'\x00\x01\x00\x00'      # plain CDR, little endian
_STAMP = struct.Struct('<iI')
NS = 1_000_000_000


class CdrWriter:
    """Sequential CDR writes into a growing buffer (the template of a message)."""

    def __init__(self) -> None:
        self.buffer = bytearray(_HEADER)

    def align(self, size: int) -> None:
        self.buffer += bytes((-(len(self.buffer) - _ORIGIN)) % size)

    def uint32(self, value: int) -> int:
        self.align(4)
        offset = len(self.buffer)
        self.buffer += struct.pack('<I', value)
        return offset

    def stamp(self) -> int:
        """A builtin_interfaces/Time, zero; its offset (fill with :func:`pack_stamp`)."""
        self.align(4)
        offset = len(self.buffer)
        self.buffer += bytes(8)
        return offset

    def string(self, text: str) -> None:
        data = text.encode('utf-8') + b'\x00'
        self.uint32(len(data))
        self.buffer += data

    def strings(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for text in texts:
            self.string(text)

    def float64s(self, count: int) -> int:
        """A sequence of ``count`` doubles, zero; the offset of the first."""
        self.uint32(count)
        if count:
            self.align(8)
        offset = len(self.buffer)
        self.buffer += bytes(8 * count)
        return offset

    def uint8(self, value: int) -> None:
        self.buffer += bytes((value,))

    def float64_values(self, values: Sequence[float]) -> None:
        """A fixed-size field of doubles (no length), aligned."""
        self.align(8)
        self.buffer += np.asarray(values, dtype='<f8').tobytes()

    def float64_sequence(self, values: Sequence[float]) -> None:
        """A sequence of doubles (its length, then the values)."""
        offset = self.float64s(len(values))
        self.buffer[offset:] = np.asarray(values, dtype='<f8').tobytes()

    def float64_array(self, count: int) -> int:
        """``count`` doubles of a fixed-size field (no length), zero; the offset of the first."""
        self.align(8)
        offset = len(self.buffer)
        self.buffer += bytes(8 * count)
        return offset


def split_ns(stamp_ns: int):
    """(sec, nanosec) of a stamp in integer nanoseconds."""
    return divmod(int(stamp_ns), NS)


JOINT_STATE_ARRAYS = ('position', 'velocity', 'effort')


class JointStateTemplate:
    """``sensor_msgs/JointState`` of fixed ``names`` and frame: the stamp and the arrays of
    ``arrays`` filled in (``len(names)`` values each; the others are empty)."""

    def __init__(self, names: Sequence[str], frame_id: str = '',
                 arrays: Sequence[str] = JOINT_STATE_ARRAYS) -> None:
        unknown = set(arrays) - set(JOINT_STATE_ARRAYS)
        if unknown:
            raise ValueError(f'no JointState array {sorted(unknown)}')
        w = CdrWriter()
        self._stamp = w.stamp()
        w.string(frame_id)
        w.strings(list(names))
        self.n = len(names)
        self.arrays = tuple(a for a in JOINT_STATE_ARRAYS if a in arrays)
        self._offsets = [w.float64s(self.n if a in arrays else 0) for a in JOINT_STATE_ARRAYS]
        self._template = bytes(w.buffer)

    def serialize(self, stamp_ns: int, position=None, velocity=None, effort=None) -> bytes:
        """The message; each array of ``arrays`` must be given, the others not."""
        buf = bytearray(self._template)
        _STAMP.pack_into(buf, self._stamp, *split_ns(stamp_ns))
        size = 8 * self.n
        for name, offset, values in zip(JOINT_STATE_ARRAYS, self._offsets,
                                        (position, velocity, effort)):
            if name not in self.arrays:
                if values is not None:
                    raise ValueError(f'this JointState has no {name}')
                continue
            data = np.asarray(values, dtype='<f8').tobytes()
            if len(data) != size:
                raise ValueError(f'{len(data) // 8} values for {self.n} joints')
            buf[offset:offset + size] = data
        return bytes(buf)


class StampedDoublesTemplate:
    """A message that is a ``std_msgs/Header`` and then only doubles: ``geometry_msgs/
    WrenchStamped`` (6: force, torque), ``PointStamped`` (3), ``Vector3Stamped`` (3)."""

    def __init__(self, frame_id: str, count: int) -> None:
        w = CdrWriter()
        self._stamp = w.stamp()
        w.string(frame_id)
        self._offset = w.float64_array(count)
        self.count = count
        self._template = bytes(w.buffer)

    def serialize(self, stamp_ns: int, values) -> bytes:
        buf = bytearray(self._template)
        _STAMP.pack_into(buf, self._stamp, *split_ns(stamp_ns))
        data = np.asarray(values, dtype='<f8').tobytes()
        if len(data) != 8 * self.count:
            raise ValueError(f'{len(data) // 8} values, the message has {self.count}')
        buf[self._offset:self._offset + len(data)] = data
        return bytes(buf)


class Float64ArrayTemplate:
    """``std_msgs/Float64MultiArray`` without a layout (no dims, offset 0) of ``count`` values:
    the joint velocity commands."""

    def __init__(self, count: int) -> None:
        w = CdrWriter()
        w.uint32(0)          # layout.dim: empty
        w.uint32(0)          # layout.data_offset
        self._offset = w.float64s(count)
        self.count = count
        self._template = bytes(w.buffer)

    def serialize(self, values) -> bytes:
        data = np.asarray(values, dtype='<f8').tobytes()
        if len(data) != 8 * self.count:
            raise ValueError(f'{len(data) // 8} values, the command has {self.count}')
        return self._template[:self._offset] + data


class ImageTemplate:
    """``sensor_msgs/Image`` of a fixed frame, size and encoding: stamp and pixels filled in.
    The pixel bytes are the message's last field, so the message is the header bytes (stamp
    patched) followed by them (no copy into a template)."""

    def __init__(self, frame_id: str, height: int, width: int, encoding: str, step: int,
                 is_bigendian: int = 0) -> None:
        w = CdrWriter()
        self._stamp = w.stamp()
        w.string(frame_id)
        w.uint32(height)
        w.uint32(width)
        w.string(encoding)
        w.uint8(is_bigendian)
        w.uint32(step)
        self.size = height * step
        w.uint32(self.size)          # the data's length; the bytes follow
        self._prefix = bytes(w.buffer)

    def serialize(self, stamp_ns: int, data: bytes) -> bytes:
        if len(data) != self.size:
            raise ValueError(f'{len(data)} pixel bytes, the image has {self.size}')
        head = bytearray(self._prefix)
        _STAMP.pack_into(head, self._stamp, *split_ns(stamp_ns))
        return bytes(head) + data


class StampedTemplate:
    """A message of constant content but its header stamp (first field), e.g. a
    ``sensor_msgs/CameraInfo`` sent with every image: the bytes made once, the stamp patched."""

    def __init__(self, serialized: bytes) -> None:
        if len(serialized) < 12 or serialized[:2] != _HEADER[:2]:
            raise ValueError('needs a little-endian CDR message that starts with a header')
        self._template = bytes(serialized)

    def serialize(self, stamp_ns: int) -> bytes:
        buf = bytearray(self._template)
        _STAMP.pack_into(buf, 4, *split_ns(stamp_ns))
        return bytes(buf)


def camera_info(frame_id: str, height: int, width: int, distortion_model: str,
                d: Sequence[float], k: Sequence[float], r: Sequence[float],
                p: Sequence[float]) -> StampedTemplate:
    """``sensor_msgs/CameraInfo`` (binning 0, full-image ROI) as a :class:`StampedTemplate`."""
    if (len(k), len(r), len(p)) != (9, 9, 12):
        raise ValueError('CameraInfo needs K and R of 9 values and P of 12')
    w = CdrWriter()
    w.stamp()
    w.string(frame_id)
    w.uint32(height)
    w.uint32(width)
    w.string(distortion_model)
    w.float64_sequence(d)
    w.float64_values(k)
    w.float64_values(r)
    w.float64_values(p)
    w.uint32(0)                  # binning_x
    w.uint32(0)                  # binning_y
    for _ in range(4):           # roi: x_offset, y_offset, height, width
        w.uint32(0)
    w.uint8(0)                   # roi.do_rectify
    return StampedTemplate(bytes(w.buffer))


def clock(stamp_ns: int) -> bytes:
    """``rosgraph_msgs/Clock``."""
    return _HEADER + _STAMP.pack(*split_ns(stamp_ns))
