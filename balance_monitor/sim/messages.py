# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A sensor frame as the messages a robot's drivers publish, serialized (CDR), without a typestore.

``/clock`` (rosgraph_msgs/Clock), one geometry_msgs/WrenchStamped per force-torque sensor,
``base_pose`` (geometry_msgs/PoseStamped or nav_msgs/Odometry, world frame),
``com_commanded`` (geometry_msgs/PointStamped, world frame) and ``joint_states``
(sensor_msgs/JointState: names and positions), in that order, every header stamped with the
frame's simulated time. At 500 Hz a frame's messages built field by field with rosbags'
classes and serializer cost more than the stages that read them: each message here is one
``struct`` pack of a layout kept per frame name (and the joint names encoded once).
"""

from dataclasses import dataclass
import struct
from typing import List, Tuple

from balance_monitor.sim.simulation import SensorFrame
from msg_conversions.cdr import CdrWriter, LITTLE_ENDIAN
from msg_conversions.common import Stamp
from msg_conversions.serialized import point_stamped_cdr, stamped_doubles_cdr
import numpy as np

CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
POINT_TYPE = 'geometry_msgs/msg/PointStamped'
BASE_POSE_MESSAGE_TYPES = {'pose_stamped': 'geometry_msgs/msg/PoseStamped',
                           'odometry': 'nav_msgs/msg/Odometry'}
_CLOCK = struct.Struct('<4siI')
_NO_COVARIANCE = bytes(36 * 8)


@dataclass(frozen=True)
class EncodedFrame:
    """
    One sensor frame's messages.

    :ivar time_ns: the stamp, simulated time [ns] (the bag's log time).
    :ivar stamp: the same, as a ROS time.
    :ivar messages: ``(topic, type, CDR bytes)`` in publication order.
    :ivar commanded_com_m: the commanded CoM, world frame [m] (3,).
    """

    time_ns: int
    stamp: Stamp
    messages: List[Tuple[str, str, bytes]]
    commanded_com_m: np.ndarray


def clock_cdr(stamp: Stamp) -> bytes:
    """Return a serialized rosgraph_msgs/Clock."""
    return _CLOCK.pack(LITTLE_ENDIAN, stamp.sec, stamp.nanosec)


class FrameEncoder:
    """
    Builds the messages of each frame.

    :param world_frame: the frame of ``base_pose`` and ``com_commanded`` (the monitor's).
    :param base_pose_type: ``pose_stamped`` or ``odometry`` (the monitor's ``base_pose_type``).
    """

    def __init__(self, world_frame: str, base_pose_type: str = 'pose_stamped'):
        """Keep the frame names."""
        if base_pose_type not in BASE_POSE_MESSAGE_TYPES:
            raise ValueError(f'base_pose_type: expected one of '
                             f'{", ".join(BASE_POSE_MESSAGE_TYPES)}, got {base_pose_type!r}')
        self.world_frame = world_frame
        self.base_pose_type = base_pose_type
        self.base_pose_msgtype = BASE_POSE_MESSAGE_TYPES[base_pose_type]
        self._names: Tuple[str, ...] = ()
        self._names_block = b''

    def _joint_state(self, stamp: Stamp, names: Tuple[str, ...], positions) -> bytes:
        if names != self._names:
            block = CdrWriter()
            block.uint32(len(names))
            for name in names:
                block.string(name)
            self._names, self._names_block = names, block.body()
        writer = CdrWriter()
        writer.header(stamp, '')
        writer.raw(self._names_block)
        writer.uint32(len(positions))
        writer.float64_array(np.asarray(positions, dtype=float))
        writer.uint32(0)   # velocity
        writer.uint32(0)   # effort
        return writer.getvalue()

    def _base_pose(self, stamp: Stamp, position, orientation) -> bytes:
        pose = (*position, *orientation)
        if self.base_pose_type == 'pose_stamped':
            return stamped_doubles_cdr(stamp, self.world_frame, pose)
        writer = CdrWriter()
        writer.header(stamp, self.world_frame)
        writer.string('')   # child_frame_id: the root link
        writer.float64s(pose)
        writer.buffer += _NO_COVARIANCE
        writer.float64s([0.0] * 6)   # twist
        writer.buffer += _NO_COVARIANCE
        return writer.getvalue()

    def encode(self, frame: SensorFrame, commanded_com_m) -> EncodedFrame:
        """Return a frame's messages, stamped with its time."""
        time_ns = round(frame.stamp_s * 1e9)
        stamp = Stamp(time_ns // 10**9, time_ns % 10**9)
        messages = [('/clock', CLOCK_TYPE, clock_cdr(stamp))]
        for topic, reading in frame.wrenches.items():
            messages.append((topic, WRENCH_TYPE, stamped_doubles_cdr(
                stamp, reading.frame_id, (*reading.force_n.tolist(),
                                          *reading.torque_nm.tolist()))))
        messages.append(('base_pose', self.base_pose_msgtype, self._base_pose(
            stamp, frame.base_position_m.tolist(), frame.base_orientation_xyzw.tolist())))
        commanded = np.asarray(commanded_com_m, dtype=float)
        messages.append(('com_commanded', POINT_TYPE,
                         point_stamped_cdr(stamp, self.world_frame, commanded.tolist())))
        messages.append(('joint_states', JOINT_STATE_TYPE, self._joint_state(
            stamp, tuple(frame.joint_names), frame.joint_positions_rad)))
        return EncodedFrame(time_ns, stamp, messages, commanded)
