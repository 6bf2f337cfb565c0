# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Reading and writing serialized ROS 2 messages (CDR, as DDS and rosbag2 carry them) field by field.

A serialized message is a 4-byte encapsulation header (``00 01``: little endian, ``00 00``: big
endian, then two option bytes) followed by the fields in declaration order, each primitive
aligned to its own size counted from the end of that header. A string is a uint32 length
(terminating NUL included), the bytes and the NUL; a sequence is a uint32 count then the
elements. Padding bytes are never read: their content is unspecified (the writer writes
zeros, as rosbags does; rclpy leaves them as they were in memory).
"""

import struct
from typing import Optional, Tuple

from msg_conversions.common import MessageError, Stamp
import numpy as np

# The encapsulation header of a little-endian plain-CDR message (what this package writes).
LITTLE_ENDIAN = b'\x00\x01\x00\x00'
_ENCAPSULATIONS = {LITTLE_ENDIAN[:2]: '<', b'\x00\x00': '>'}
_HEADER_SIZE = 4
_PADDING = (b'', b'\x00', b'\x00' * 2, b'\x00' * 3, b'\x00' * 4, b'\x00' * 5, b'\x00' * 6,
            b'\x00' * 7)


class CdrReader:
    """
    A cursor over one serialized message.

    :param data: the message's bytes, encapsulation header included.
    :param topic: named in every error.
    :raises MessageError: too short, or not plain CDR (XCDR2 and others are not read).
    """

    __slots__ = ('data', 'offset', 'topic', '_uint32', '_int32_uint32', '_order')

    def __init__(self, data: bytes, topic: str):
        """Check the encapsulation header."""
        self.data = data if isinstance(data, bytes) else bytes(data)
        self.topic = topic
        if len(self.data) < _HEADER_SIZE:
            raise MessageError(f'{topic}: truncated message ({len(self.data)} bytes)')
        order = _ENCAPSULATIONS.get(self.data[:2])
        if order is None:
            raise MessageError(f'{topic}: not a CDR-serialized message (encapsulation '
                               f'{self.data[:2].hex()})')
        self._order = order
        self._uint32 = _struct(order + 'I').unpack_from
        self._int32_uint32 = _struct(order + 'iI').unpack_from
        self.offset = _HEADER_SIZE

    def _align(self, size: int) -> int:
        self.offset += -(self.offset - _HEADER_SIZE) % size
        return self.offset

    def _need(self, size: int) -> int:
        start = self.offset
        if start + size > len(self.data):
            raise MessageError(f'{self.topic}: truncated message ({len(self.data)} bytes)')
        self.offset = start + size
        return start

    def uint8(self) -> int:
        """Read an unsigned byte (a bool, a PointField datatype)."""
        return self.data[self._need(1)]

    def uint32(self) -> int:
        """Read an unsigned 32-bit integer (a length, a count)."""
        self._align(4)
        return self._uint32(self.data, self._need(4))[0]

    def float64s(self, count: int) -> Tuple[float, ...]:
        """Read ``count`` float64 as floats."""
        self._align(8)
        return _struct(f'{self._order}{count}d').unpack_from(self.data, self._need(8 * count))

    def float64_sequence(self) -> np.ndarray:
        """Read a ``float64[]`` as an array (a copy)."""
        count = self.uint32()
        if count == 0:
            return np.zeros(0)
        self._align(8)
        return np.frombuffer(self.data, dtype=f'{self._order}f8', count=count,
                             offset=self._need(8 * count)).astype(float)

    def uint8_sequence(self) -> bytes:
        """Read a ``uint8[]`` (a point cloud's data)."""
        count = self.uint32()
        start = self._need(count)
        return self.data[start:start + count]

    def skip_block(self, block: bytes) -> bool:
        """
        Step over ``block`` if the next bytes, from a 4-byte boundary, are exactly it.

        :return: whether they were (else nothing is read).
        """
        start = self._align(4)
        if self.data[start:start + len(block)] != block:
            return False
        self.offset = start + len(block)
        return True

    def string_bytes(self) -> bytes:
        """Read a string's bytes (without the NUL)."""
        length = self.uint32()
        start = self._need(length)
        return self.data[start:start + max(length - 1, 0)]

    def string(self) -> str:
        """Read a string."""
        raw = self.string_bytes()
        try:
            return raw.decode('utf-8')
        except UnicodeDecodeError:
            raise MessageError(f'{self.topic}: a string that is not UTF-8: {raw!r}') from None

    def string_sequence(self, cache: Optional['StringSequenceCache'] = None) -> Tuple[str, ...]:
        """
        Read a ``string[]``.

        :param cache: the last sequence read at this place; reused while its bytes repeat.
        """
        count = self.uint32()
        start = self.offset
        if cache is not None and count == cache.count:
            end = start + len(cache.block)
            if self.data[start:end] == cache.block:
                self.offset = end
                return cache.strings
        strings = tuple(self.string() for _ in range(count))
        if cache is not None:
            cache.count, cache.block, cache.strings = count, self.data[start:self.offset], strings
        return strings

    def header(self) -> Tuple[Stamp, str]:
        """Read a std_msgs/Header: stamp and frame_id."""
        self._align(4)
        sec, nanosec = self._int32_uint32(self.data, self._need(8))
        return Stamp(sec, nanosec), self.string()


class StringSequenceCache:
    """
    The last ``string[]`` read at one place (a JointState's names, the same in every message).

    Equal bytes from the same start parse to the same strings, so a byte comparison replaces
    decoding them again.
    """

    __slots__ = ('count', 'block', 'strings')

    def __init__(self):
        """Start empty."""
        self.count, self.block, self.strings = -1, b'', ()


_STAMP_AND_LENGTH = struct.Struct('<iII')
_FRAME_START = _HEADER_SIZE + _STAMP_AND_LENGTH.size


def read_stamped_floats(data: bytes, topic: str, count: int) -> Tuple[Stamp, str, tuple]:
    """
    Read a message made of a std_msgs/Header then ``count`` float64 (PointStamped: 3, ...).

    The same as :meth:`CdrReader.header` then :meth:`CdrReader.float64s`, in one step for a
    little-endian message: these are most of what the stages read each frame, and a cursor's
    dozen calls cost more than the message's content. Anything else goes through the cursor,
    which gives the errors.

    :return: ``(stamp, frame_id, the floats)``.
    :raises MessageError: as :class:`CdrReader`.
    """
    if data[:2] == LITTLE_ENDIAN[:2] and len(data) >= _FRAME_START:
        sec, nanosec, length = _STAMP_AND_LENGTH.unpack_from(data, _HEADER_SIZE)
        end = _FRAME_START + length
        start = end + (_HEADER_SIZE - end) % 8
        if length and start + 8 * count <= len(data):
            try:
                frame_id = str(data[_FRAME_START:end - 1], 'utf-8')
            except UnicodeDecodeError:
                pass
            else:
                return (Stamp(sec, nanosec), frame_id,
                        _struct(f'<{count}d').unpack_from(data, start))
    reader = CdrReader(data, topic)
    stamp, frame_id = reader.header()
    return stamp, frame_id, reader.float64s(count)


class CdrWriter:
    """
    Builds one little-endian serialized message, field by field, in declaration order.

    Field blocks that hold nothing wider than 4 bytes (strings, uint32, uint8) encode the same
    wherever they start on a 4-byte boundary, so :meth:`raw` can append one encoded once.
    """

    __slots__ = ('buffer',)

    def __init__(self):
        """Start with the encapsulation header."""
        self.buffer = bytearray(LITTLE_ENDIAN)

    def _align(self, size: int) -> None:
        self.buffer += _PADDING[-(len(self.buffer) - _HEADER_SIZE) % size]

    def uint8(self, value: int) -> None:
        """Write an unsigned byte (a bool, a PointField datatype)."""
        self.buffer.append(value)

    def uint32(self, value: int) -> None:
        """Write an unsigned 32-bit integer."""
        self._align(4)
        self.buffer += _struct('<I').pack(value)

    def int32s(self, values) -> None:
        """Write int32 values."""
        self._align(4)
        self.buffer += _struct(f'<{len(values)}i').pack(*values)

    def float32s(self, values) -> None:
        """Write float32 values (a colour)."""
        self._align(4)
        self.buffer += _struct(f'<{len(values)}f').pack(*values)

    def float64s(self, values) -> None:
        """Write float64 values (none: nothing, not even the padding)."""
        if len(values):
            self._align(8)
            self.buffer += _struct(f'<{len(values)}d').pack(*values)

    def float64_array(self, values: np.ndarray) -> None:
        """Write a float64 array's values in C order (a sequence of points; none: nothing)."""
        if values.size:
            self._align(8)
            self.buffer += np.ascontiguousarray(values, dtype='<f8').tobytes()

    def string(self, text: str) -> None:
        """Write a string: its length with the NUL, its bytes, then the NUL."""
        raw = text.encode('utf-8')
        self.uint32(len(raw) + 1)
        self.buffer += raw
        self.buffer.append(0)

    def uint8_sequence(self, data: bytes) -> None:
        """Write a ``uint8[]`` (a point cloud's data)."""
        self.uint32(len(data))
        self.buffer += data

    def header(self, stamp: Stamp, frame_id: str) -> None:
        """Write a std_msgs/Header."""
        self._align(4)
        self.buffer += _struct('<iI').pack(stamp.sec, stamp.nanosec)
        self.string(frame_id)

    def raw(self, block: bytes) -> None:
        """Append an encoded block of fields at most 4 bytes wide, at a 4-byte boundary."""
        self._align(4)
        self.buffer += block

    def body(self) -> bytes:
        """Return the fields written so far, without the encapsulation header (for ``raw``)."""
        return bytes(self.buffer[_HEADER_SIZE:])

    def getvalue(self) -> bytes:
        """Return the message's bytes."""
        return bytes(self.buffer)


_STRUCTS = {}


def _struct(fmt: str) -> struct.Struct:
    compiled = _STRUCTS.get(fmt)
    if compiled is None:
        compiled = _STRUCTS[fmt] = struct.Struct(fmt)
    return compiled
