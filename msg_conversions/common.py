# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Headers, stamps and points, for rclpy and rosbags messages alike.

Messages are read by attribute only and arrays through ``np.asarray``, so both libraries'
messages work. Readers raise :class:`MessageError` naming the topic field that is wrong.
"""

from dataclasses import dataclass
import math

from balance_monitor.core.errors import InputError
from msg_conversions.factory import MessageFactory
import numpy as np


class MessageError(InputError):
    """An input message is unusable; the text names the field and why."""


@dataclass(frozen=True)
class Stamp:
    """
    A ROS time, kept exact (outputs carry their input's stamp unchanged).

    :ivar sec: seconds.
    :ivar nanosec: nanoseconds, 0 to 999 999 999.
    """

    sec: int
    nanosec: int

    @property
    def seconds(self) -> float:
        """Return the time in seconds [s]."""
        return self.sec + self.nanosec * 1e-9

    @staticmethod
    def from_seconds(seconds: float) -> 'Stamp':
        """Return the stamp nearest ``seconds`` [s]."""
        nanoseconds = int(round(seconds * 1e9))
        return Stamp(nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000)


def header(factory: MessageFactory, stamp: Stamp, frame_id: str):
    """Return a std_msgs/Header."""
    return factory.make('std_msgs/msg/Header', frame_id=frame_id,
                        stamp=factory.make('builtin_interfaces/msg/Time', sec=stamp.sec,
                                           nanosec=stamp.nanosec))


def point(factory: MessageFactory, xyz) -> object:
    """Return a geometry_msgs/Point."""
    x, y, z = (float(value) for value in xyz)
    return factory.make('geometry_msgs/msg/Point', x=x, y=y, z=z)


def pose(factory: MessageFactory, position_m, orientation_xyzw):
    """Return a geometry_msgs/Pose."""
    x, y, z, w = (float(value) for value in orientation_xyzw)
    return factory.make('geometry_msgs/msg/Pose', position=point(factory, position_m),
                        orientation=factory.make('geometry_msgs/msg/Quaternion', x=x, y=y, z=z,
                                                 w=w))


def finite_array(values, what: str) -> np.ndarray:
    """Return ``values`` as an array; raise :class:`MessageError` naming ``what`` on NaN/Inf."""
    # Plain floats first: numpy's per-call cost dominates on 3- and 4-vectors.
    if not all(map(math.isfinite, values)):
        raise MessageError(f'{what} contains NaN or Inf: {values}')
    return np.array(values)


def read_point(message, what: str = 'point') -> np.ndarray:
    """Return a PointStamped's point as x y z [m]; raise on NaN/Inf."""
    point_field = message.point
    return finite_array([float(point_field.x), float(point_field.y), float(point_field.z)], what)


def frame_name(frame_id: str) -> str:
    """Return a frame_id without the leading slash of ROS 1 days (``/world``: ``world``)."""
    return frame_id[1:] if frame_id.startswith('/') else frame_id


def require_frame(frame_id: str, expected: str, topic: str) -> None:
    """
    Raise :class:`MessageError` unless a message's ``frame_id`` is ``expected``.

    A leading slash is no difference (tf2 drops it too).
    """
    if frame_id != expected and frame_name(frame_id) != frame_name(expected):
        raise MessageError(f'{topic}: frame_id {frame_id!r}, expected {expected!r}')
