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


def _finite(values: list, what: str) -> np.ndarray:
    # Plain floats first: numpy's per-call cost dominates on 3- and 4-vectors.
    if not all(map(math.isfinite, values)):
        raise MessageError(f'{what} contains NaN or Inf: {values}')
    return np.array(values)


def read_point(message, what: str = 'point') -> np.ndarray:
    """Return a PointStamped's point as x y z [m]; raise on NaN/Inf."""
    point_field = message.point
    return _finite([float(point_field.x), float(point_field.y), float(point_field.z)], what)


def read_pose(message) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return a PoseStamped's position [m] and orientation (x y z w), unit-normalised.

    :raises MessageError: NaN/Inf or a quaternion of (near) zero norm.
    """
    position, orientation = message.pose.position, message.pose.orientation
    position = _finite([float(position.x), float(position.y), float(position.z)],
                       'pose.position')
    quaternion = _finite([float(orientation.x), float(orientation.y), float(orientation.z),
                          float(orientation.w)], 'pose.orientation')
    norm = math.sqrt(float(quaternion @ quaternion))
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
    force, torque = message.wrench.force, message.wrench.torque
    values = _finite([float(force.x), float(force.y), float(force.z), float(torque.x),
                      float(torque.y), float(torque.z)], 'wrench')
    return values[:3]


def require_frame(message, expected: str, topic: str) -> None:
    """Raise :class:`MessageError` unless the message's ``header.frame_id`` is ``expected``."""
    if message.header.frame_id != expected:
        raise MessageError(f'{topic}: frame_id {message.header.frame_id!r}, expected '
                           f'{expected!r}')
