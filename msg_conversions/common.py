# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Headers, stamps, points and the inputs of the estimator, for rclpy and rosbags messages alike.

Messages are read by attribute only and arrays through ``np.asarray``, so both libraries'
messages work. Readers raise :class:`MessageError` naming the topic field that is wrong.
"""

from dataclasses import dataclass
import math
from typing import Tuple

from balance_monitor.input_error import InputError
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
    def of(message) -> 'Stamp':
        """Return the stamp of a message with a header."""
        return Stamp(int(message.header.stamp.sec), int(message.header.stamp.nanosec))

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


def point_stamped(factory: MessageFactory, stamp: Stamp, frame_id: str, xyz):
    """Return a geometry_msgs/PointStamped."""
    return factory.make('geometry_msgs/msg/PointStamped', header=header(factory, stamp, frame_id),
                        point=point(factory, xyz))


def float64(factory: MessageFactory, value: float):
    """Return a std_msgs/Float64."""
    return factory.make('std_msgs/msg/Float64', data=float(value))


def pose(factory: MessageFactory, position_m, orientation_xyzw):
    """Return a geometry_msgs/Pose."""
    x, y, z, w = (float(value) for value in orientation_xyzw)
    return factory.make('geometry_msgs/msg/Pose', position=point(factory, position_m),
                        orientation=factory.make('geometry_msgs/msg/Quaternion', x=x, y=y, z=z,
                                                 w=w))


def _finite(values: np.ndarray, what: str) -> np.ndarray:
    if not np.isfinite(values).all():
        raise MessageError(f'{what} contains NaN or Inf: {values.tolist()}')
    return values


def read_point(message, what: str = 'point') -> np.ndarray:
    """Return a PointStamped's point as x y z [m]; raise on NaN/Inf."""
    return _finite(np.array([message.point.x, message.point.y, message.point.z], dtype=float),
                   what)


def read_pose(message) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return a PoseStamped's position [m] and orientation (x y z w), unit-normalised.

    :raises MessageError: NaN/Inf or a quaternion of (near) zero norm.
    """
    position = _finite(np.array([message.pose.position.x, message.pose.position.y,
                                 message.pose.position.z], dtype=float), 'pose.position')
    orientation = message.pose.orientation
    quaternion = _finite(np.array([orientation.x, orientation.y, orientation.z, orientation.w],
                                  dtype=float), 'pose.orientation')
    norm = float(np.linalg.norm(quaternion))
    if norm < 1e-6:
        raise MessageError('pose.orientation: quaternion of zero norm')
    return position, quaternion / norm


def read_joint_state(message) -> Tuple[list, np.ndarray]:
    """
    Return a JointState's names and positions.

    :raises MessageError: arrays of unequal length, or NaN/Inf positions.
    """
    names = list(message.name)
    positions = np.asarray(message.position, dtype=float)
    if len(names) != len(positions):
        raise MessageError(f'joint_states: {len(names)} names but {len(positions)} positions')
    if not np.isfinite(positions).all():
        bad = [name for name, value in zip(names, positions) if not math.isfinite(value)]
        raise MessageError(f'joint_states: NaN or Inf position for {", ".join(bad)}')
    return names, positions


def read_force(message) -> np.ndarray:
    """Return a WrenchStamped's force [N]; raise on NaN/Inf (torque included)."""
    wrench = message.wrench
    values = np.array([wrench.force.x, wrench.force.y, wrench.force.z, wrench.torque.x,
                       wrench.torque.y, wrench.torque.z], dtype=float)
    return _finite(values, 'wrench')[:3]


def require_frame(message, expected: str, topic: str) -> None:
    """Raise :class:`MessageError` unless the message's ``header.frame_id`` is ``expected``."""
    if message.header.frame_id != expected:
        raise MessageError(f'{topic}: frame_id {message.header.frame_id!r}, expected '
                           f'{expected!r}')
