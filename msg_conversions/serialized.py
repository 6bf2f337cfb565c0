# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The stages' per-frame points and numbers (``com``, ``com_target``, radii, margins) as CDR bytes.

Each frame the stages publish a handful of geometry_msgs/PointStamped and std_msgs/Float64 and
read each other's. They build and read them serialized: rclpy publishes bytes as they are, raw
subscriptions and the local bus of ``monitor`` hand bytes on, and the replay writes them to the
bag unchanged, so no Python message is built or converted on the way (see
:mod:`msg_conversions.sensor_inputs` for the inputs from the robot).
"""

from dataclasses import dataclass
import functools
import struct
from typing import Tuple

from msg_conversions.cdr import CdrReader, CdrWriter, LITTLE_ENDIAN, read_stamped_floats
from msg_conversions.common import finite_array, Stamp
import numpy as np

_FLOAT64_MESSAGE = struct.Struct('<4sd')


@dataclass(frozen=True)
class PointReading:
    """
    A stamped point.

    :ivar stamp: the message's stamp.
    :ivar frame_id: the frame the point is expressed in.
    :ivar point_m: x y z [m].
    """

    stamp: Stamp
    frame_id: str
    point_m: np.ndarray


def point_stamped_cdr(stamp: Stamp, frame_id: str, xyz) -> bytes:
    """Return a serialized geometry_msgs/PointStamped."""
    return stamped_doubles_cdr(stamp, frame_id, xyz)


def stamped_doubles_cdr(stamp: Stamp, frame_id: str, values) -> bytes:
    """Return a message of a header then float64 fields only (PointStamped, WrenchStamped)."""
    layout, frame_block = _stamped_doubles_layout(frame_id, len(values))
    return layout.pack(LITTLE_ENDIAN, stamp.sec, stamp.nanosec, frame_block, *values)


@functools.lru_cache(maxsize=64)
def _stamped_doubles_layout(frame_id: str, count: int) -> Tuple[struct.Struct, bytes]:
    """
    Return the layout of a header in ``frame_id`` then ``count`` float64, and the frame block.

    The frame block is the encoded frame id with the padding before the first float64. One
    ``pack`` then writes a message: the frame id repeats every frame, and a writer's calls cost
    more than the values.
    """
    writer = CdrWriter()
    writer.header(Stamp(0, 0), frame_id)
    writer.float64s([0.0])   # pads the frame string as before the first value
    frame_block = writer.body()[8:-8]
    return struct.Struct(f'<4siI{len(frame_block)}s{count}d'), frame_block


def float64_cdr(value: float) -> bytes:
    """Return a serialized std_msgs/Float64."""
    return _FLOAT64_MESSAGE.pack(LITTLE_ENDIAN, value)


def read_point_stamped(data: bytes, topic: str) -> PointReading:
    """
    Return a serialized PointStamped.

    :raises MessageError: not a PointStamped, or NaN/Inf (the error names ``topic``).
    """
    stamp, frame_id, values = read_stamped_floats(data, topic, 3)
    return PointReading(stamp, frame_id, finite_array(values, topic))


def read_float64(data: bytes, topic: str) -> float:
    """
    Return a serialized Float64's value (NaN and Inf included: the caller judges it).

    :raises MessageError: not a Float64.
    """
    if len(data) == _FLOAT64_MESSAGE.size and data[:2] == LITTLE_ENDIAN[:2]:
        return _FLOAT64_MESSAGE.unpack(data)[1]
    return CdrReader(data, topic).float64s(1)[0]
