# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The estimator's sensor inputs, read from their serialized form.

``joint_states`` (sensor_msgs/JointState), ``base_pose`` (geometry_msgs/PoseStamped, or the
pose of a nav_msgs/Odometry) and the force sensors (geometry_msgs/WrenchStamped) arrive at the
robot's rate, six messages a frame.
The nodes subscribe to them raw and the replay passes the bag's bytes, so no Python message is
built per reading: rclpy's conversion cost ~30 µs of CPU a message, this reading a few. Each
reader validates what the estimator relies on and raises :class:`MessageError` naming the
topic and the field.
"""

from dataclasses import dataclass
import math
from typing import Tuple

from msg_conversions.cdr import CdrReader, read_stamped_floats, StringSequenceCache
from msg_conversions.common import finite_array, frame_name, MessageError, Stamp
import numpy as np


@dataclass(frozen=True)
class JointStateReading:
    """
    Joint positions.

    :ivar stamp: the message's stamp.
    :ivar names: joint names.
    :ivar positions: joint positions [rad or m] (as many as names in a valid message).
    """

    stamp: Stamp
    names: Tuple[str, ...]
    positions: np.ndarray


@dataclass(frozen=True)
class PoseReading:
    """
    A pose.

    :ivar stamp: the message's stamp.
    :ivar frame_id: the frame the pose is expressed in.
    :ivar position_m: position [m].
    :ivar orientation_xyzw: unit quaternion (x y z w).
    :ivar child_frame_id: the frame whose pose it is (an Odometry's ``child_frame_id``; empty
        for a PoseStamped, which does not say).
    """

    stamp: Stamp
    frame_id: str
    position_m: np.ndarray
    orientation_xyzw: np.ndarray
    child_frame_id: str = ''


@dataclass(frozen=True)
class ForceReading:
    """
    The force of a wrench reading (its torque is checked, not kept).

    :ivar stamp: the message's stamp.
    :ivar frame_id: the sensor frame the wrench is expressed in.
    :ivar force_n: force [N].
    """

    stamp: Stamp
    frame_id: str
    force_n: np.ndarray


class JointStateReader:
    """Reads serialized JointState messages, decoding the joint names once while they repeat."""

    def __init__(self, topic: str = 'joint_states'):
        """:param topic: named in errors."""
        self.topic = topic
        self._names = StringSequenceCache()

    def read(self, data: bytes) -> JointStateReading:
        """
        Return the names and positions (velocities and efforts are not read).

        The robot model checks them against each other and against its joints.

        :raises MessageError: not a serialized JointState.
        """
        reader = CdrReader(data, self.topic)
        stamp, _ = reader.header()
        names = reader.string_sequence(self._names)
        return JointStateReading(stamp, names, reader.float64_sequence())


def read_pose_stamped(data: bytes, topic: str) -> PoseReading:
    """
    Return a serialized PoseStamped, its quaternion unit-normalised.

    :raises MessageError: not a PoseStamped, NaN/Inf, or a quaternion of (near) zero norm.
    """
    stamp, frame_id, values = read_stamped_floats(data, topic, 7)
    return _pose_reading(stamp, frame_id, values, topic, 'pose')


# After the pose: its covariance (36), the twist (6) and its covariance (36).
_ODOMETRY_FLOATS_AFTER_POSE = 36 + 6 + 36


def read_odometry_pose(data: bytes, topic: str) -> PoseReading:
    """
    Return the pose of a serialized nav_msgs/Odometry, its quaternion unit-normalised.

    The pose is ``child_frame_id``'s in the header's frame; the covariances and the twist are
    not used.

    :raises MessageError: not an Odometry, NaN/Inf in the pose, or a quaternion of (near) zero
        norm.
    """
    reader = CdrReader(data, topic)
    stamp, frame_id = reader.header()
    child_frame_id = frame_name(reader.string())
    values = reader.float64s(7)
    reader.float64s(_ODOMETRY_FLOATS_AFTER_POSE)   # there: a message cut short is noticed
    return _pose_reading(stamp, frame_id, values, topic, 'pose.pose', child_frame_id)


def _pose_reading(stamp: Stamp, frame_id: str, values: tuple, topic: str, field: str,
                  child_frame_id: str = '') -> PoseReading:
    position = finite_array(values[:3], f'{topic}: {field}.position')
    quaternion = finite_array(values[3:], f'{topic}: {field}.orientation')
    norm = math.hypot(*values[3:])   # no overflow for components near the float limit
    if norm < 1e-6:
        raise MessageError(f'{topic}: {field}.orientation: quaternion of zero norm')
    return PoseReading(stamp, frame_id, position, quaternion / norm, child_frame_id)


def read_wrench_stamped(data: bytes, topic: str) -> ForceReading:
    """
    Return the force of a serialized WrenchStamped, its frame_id without a leading slash.

    :raises MessageError: not a WrenchStamped, or NaN/Inf (torque included).
    """
    stamp, frame_id, values = read_stamped_floats(data, topic, 6)
    values = finite_array(values, f'{topic}: wrench')
    return ForceReading(stamp, frame_name(frame_id), values[:3])
