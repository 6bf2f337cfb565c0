# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The sensor inputs read from CDR bytes, against what rclpy and rosbags serialize."""

import math
import warnings

from geometry_msgs.msg import PoseStamped, WrenchStamped
from msg_conversions.common import MessageError, Stamp
from msg_conversions.sensor_inputs import (JointStateReader, read_odometry_pose, read_pose_stamped,
                                           read_wrench_stamped)
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# Names of every length modulo 4 and a non-ASCII frame: each alignment case is met.
NAMES = ['a', 'bb', 'ccc', 'dddd', 'eeeee', 'leg_left_1_joint', 'ünïcode']
FRAME = 'wrist_ft_ß'


def rclpy_joint_state(names, positions, stamp=Stamp(7, 123456789)) -> bytes:
    message = JointState(name=list(names), position=list(positions))
    message.header.stamp.sec, message.header.stamp.nanosec = stamp.sec, stamp.nanosec
    message.header.frame_id = FRAME
    return serialize_message(message)


def rosbags(type_name: str, little_endian: bool, **fields) -> bytes:
    types = TYPESTORE.types
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=-3, nanosec=5), frame_id=FRAME)
    message = types[type_name](header=header, **fields)
    return bytes(TYPESTORE.serialize_cdr(message, type_name, little_endian=little_endian))


def test_a_joint_state_reads_as_rclpy_wrote_it():
    positions = np.linspace(-1.5, 2.5, len(NAMES))
    reading = JointStateReader().read(rclpy_joint_state(NAMES, positions))
    assert reading.stamp == Stamp(7, 123456789)
    assert reading.names == tuple(NAMES)
    assert np.array_equal(reading.positions, positions)


@pytest.mark.parametrize('little_endian', [True, False])
def test_each_input_reads_as_rosbags_wrote_it_in_either_byte_order(little_endian):
    types = TYPESTORE.types
    data = rosbags('sensor_msgs/msg/JointState', little_endian, name=NAMES[:3],
                   position=np.array([0.5, -0.25, 3.0]), velocity=np.zeros(0),
                   effort=np.zeros(3))
    reading = JointStateReader().read(data)
    assert reading.stamp == Stamp(-3, 5) and reading.names == tuple(NAMES[:3])
    assert reading.positions.tolist() == [0.5, -0.25, 3.0]
    pose = types['geometry_msgs/msg/Pose'](
        position=types['geometry_msgs/msg/Point'](x=1.0, y=-2.0, z=0.5),
        orientation=types['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=2.0, w=0.0))
    reading = read_pose_stamped(rosbags('geometry_msgs/msg/PoseStamped', little_endian,
                                        pose=pose), 'base_pose')
    assert (reading.frame_id, reading.stamp) == (FRAME, Stamp(-3, 5))
    assert reading.position_m.tolist() == [1.0, -2.0, 0.5]
    assert reading.orientation_xyzw.tolist() == [0.0, 0.0, 1.0, 0.0]   # normalised
    # An Odometry's child frame of every length modulo 4 puts its pose on each alignment.
    nines = types['geometry_msgs/msg/Vector3'](x=9.0, y=9.0, z=9.0)
    for child in ('', 'b', 'ba', 'bas', '/base_link'):
        odometry = rosbags('nav_msgs/msg/Odometry', little_endian, child_frame_id=child,
                           pose=types['geometry_msgs/msg/PoseWithCovariance'](
                               pose=pose, covariance=np.full(36, 7.0)),
                           twist=types['geometry_msgs/msg/TwistWithCovariance'](
                               twist=types['geometry_msgs/msg/Twist'](linear=nines,
                                                                      angular=nines),
                               covariance=np.full(36, 8.0)))
        reading = read_odometry_pose(odometry, 'base_pose')
        assert (reading.frame_id, reading.stamp) == (FRAME, Stamp(-3, 5))
        assert reading.child_frame_id == child.lstrip('/')
        assert reading.position_m.tolist() == [1.0, -2.0, 0.5]
        assert reading.orientation_xyzw.tolist() == [0.0, 0.0, 1.0, 0.0]
    vector = types['geometry_msgs/msg/Vector3']
    wrench = types['geometry_msgs/msg/Wrench'](
        force=vector(x=1.0, y=2.0, z=443.0), torque=vector(x=4.0, y=5.0, z=6.0))
    reading = read_wrench_stamped(rosbags('geometry_msgs/msg/WrenchStamped', little_endian,
                                          wrench=wrench), 'left_foot wrench')
    assert reading.frame_id == FRAME and reading.force_n.tolist() == [1.0, 2.0, 443.0]


def test_repeated_joint_names_are_decoded_once_and_new_ones_are_read():
    reader = JointStateReader()
    first = reader.read(rclpy_joint_state(NAMES, np.zeros(len(NAMES))))
    again = reader.read(rclpy_joint_state(NAMES, np.ones(len(NAMES))))
    assert again.names is first.names and again.positions.tolist() == [1.0] * len(NAMES)
    renamed = list(NAMES)
    renamed[2] = 'cxc'   # same count and lengths: only the bytes differ
    assert reader.read(rclpy_joint_state(renamed, np.zeros(len(NAMES)))).names == \
        tuple(renamed)


def test_every_truncation_is_a_message_error():
    message = WrenchStamped()
    message.header.frame_id = FRAME
    data = serialize_message(message)
    for length in range(len(data)):
        with pytest.raises(MessageError, match='left_foot wrench: truncated message'):
            read_wrench_stamped(data[:length], 'left_foot wrench')
    data = rosbags('sensor_msgs/msg/JointState', True, name=NAMES,
                   position=np.zeros(len(NAMES)), velocity=np.zeros(0), effort=np.zeros(0))
    for length in range(len(data) - 8):   # the (empty) velocities and efforts are not read
        with pytest.raises(MessageError, match='joint_states: truncated message'):
            JointStateReader().read(data[:length])
    odometry = Odometry(child_frame_id='base_link')
    data = serialize_message(odometry)
    for length in range(len(data)):   # the twist is not used, but a cut is noticed
        with pytest.raises(MessageError, match='base_pose: truncated message'):
            read_odometry_pose(data[:length], 'base_pose')
    assert read_odometry_pose(data, 'base_pose').child_frame_id == 'base_link'


def test_a_quaternion_near_the_float_limit_is_normalised_without_overflow():
    # Its squared norm overflowed to inf (a RuntimeWarning), and the quaternion became 0.
    pose = PoseStamped()
    pose.pose.orientation.z = pose.pose.orientation.w = 1e300
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        reading = read_pose_stamped(serialize_message(pose), 'base_pose')
    assert reading.orientation_xyzw.tolist() == pytest.approx([0.0, 0.0, 0.5 ** 0.5,
                                                               0.5 ** 0.5])


def test_other_encodings_and_bad_values_name_the_field():
    pose = PoseStamped()
    pose.pose.orientation.w = 0.0
    data = serialize_message(pose)
    with pytest.raises(MessageError, match='base_pose: not a CDR-serialized message '
                                           r'\(encapsulation 0007\)'):
        read_pose_stamped(b'\x00\x07' + data[2:], 'base_pose')
    with pytest.raises(MessageError, match='base_pose: pose.orientation: quaternion of zero'):
        read_pose_stamped(data, 'base_pose')
    pose.pose.orientation.w = 1.0
    pose.pose.position.y = math.inf
    with pytest.raises(MessageError, match=r'base_pose: pose.position contains NaN or Inf'):
        read_pose_stamped(serialize_message(pose), 'base_pose')
    odometry = Odometry()
    odometry.pose.pose.orientation.x = math.nan
    with pytest.raises(MessageError, match=r'base_pose: pose.pose.orientation contains NaN'):
        read_odometry_pose(serialize_message(odometry), 'base_pose')
    odometry.pose.pose.orientation.x = odometry.pose.pose.orientation.w = 0.0
    with pytest.raises(MessageError, match='base_pose: pose.pose.orientation: quaternion of '
                                           'zero norm'):
        read_odometry_pose(serialize_message(odometry), 'base_pose')
    wrench = WrenchStamped()
    wrench.wrench.torque.z = math.nan
    with pytest.raises(MessageError, match='hand wrench: wrench contains NaN or Inf'):
        read_wrench_stamped(serialize_message(wrench), 'hand wrench')
    wrench.header.frame_id = 'x'
    latin1 = serialize_message(wrench).replace(b'\x02\x00\x00\x00x\x00',
                                               b'\x02\x00\x00\x00\xff\x00')
    with pytest.raises(MessageError, match='not UTF-8'):
        read_wrench_stamped(latin1, 'hand wrench')
