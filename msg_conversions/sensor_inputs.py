# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The estimator's sensor inputs, read from their serialized form.

``joint_states`` (sensor_msgs/JointState), ``base_pose`` (geometry_msgs/PoseStamped) and the
force sensors (geometry_msgs/WrenchStamped) arrive at the robot's rate, six messages a frame.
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
    """

    stamp: Stamp
    frame_id: str
    position_m: np.ndarray
    orientation_xyzw: np.ndarray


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
    position = finite_array(values[:3], f'{topic}: pose.position')
    quaternion = finite_array(values[3:], f'{topic}: pose.orientation')
    norm = math.sqrt(float(quaternion @ quaternion))
    if norm < 1e-6:
        raise MessageError(f'{topic}: pose.orientation: quaternion of zero norm')
    return PoseReading(stamp, frame_id, position, quaternion / norm)


def read_wrench_stamped(data: bytes, topic: str) -> ForceReading:
    """
    Return the force of a serialized WrenchStamped, its frame_id without a leading slash.

    :raises MessageError: not a WrenchStamped, or NaN/Inf (torque included).
    """
    stamp, frame_id, values = read_stamped_floats(data, topic, 6)
    values = finite_array(values, f'{topic}: wrench')
    return ForceReading(stamp, frame_name(frame_id), values[:3])
