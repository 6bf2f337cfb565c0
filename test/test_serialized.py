# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The stages' points and numbers as CDR bytes, against what rclpy and rosbags make of them."""

import math

from geometry_msgs.msg import PointStamped
from msg_conversions.common import MessageError, Stamp
from msg_conversions.serialized import (float64_cdr, point_stamped_cdr, read_float64,
                                        read_point_stamped)
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import Float64

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
POINT = 'geometry_msgs/msg/PointStamped'


@pytest.mark.parametrize('frame_id', ['', 'a', 'bb', 'ccc', 'wörld'])
def test_a_point_is_what_rosbags_writes_and_rclpy_reads(frame_id):
    # Frames of every length modulo 4 put the point after each amount of padding.
    data = point_stamped_cdr(Stamp(-4, 999_999_999), frame_id, (0.5, -1.25, 3e-9))
    message = TYPESTORE.deserialize_cdr(data, POINT)
    assert bytes(TYPESTORE.serialize_cdr(message, POINT)) == data
    message = deserialize_message(data, PointStamped)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (-4, 999_999_999)
    assert message.header.frame_id == frame_id
    assert (message.point.x, message.point.y, message.point.z) == (0.5, -1.25, 3e-9)
    reading = read_point_stamped(serialize_message(message), 'com')
    assert (reading.stamp, reading.frame_id) == (Stamp(-4, 999_999_999), frame_id)
    assert reading.point_m.tolist() == [0.5, -1.25, 3e-9]


@pytest.mark.parametrize('little_endian', [True, False])
def test_a_point_reads_as_rclpy_or_rosbags_wrote_it(little_endian):
    message = PointStamped()
    message.header.stamp.sec, message.header.frame_id = 3, 'world'
    message.point.x, message.point.z = 1.5, -0.75
    data = serialize_message(message)
    if not little_endian:
        data = bytes(TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(data, POINT), POINT,
                                             little_endian=False))
    reading = read_point_stamped(data, 'com')
    assert (reading.stamp, reading.frame_id) == (Stamp(3, 0), 'world')
    assert reading.point_m.tolist() == [1.5, 0.0, -0.75]


def test_a_bad_point_is_rejected_naming_the_topic():
    with pytest.raises(MessageError, match=r'com_target contains NaN or Inf: \(1.0, nan'):
        read_point_stamped(point_stamped_cdr(Stamp(0, 0), 'world', (1.0, math.nan, 0.0)),
                           'com_target')
    data = point_stamped_cdr(Stamp(0, 0), 'world', (1.0, 2.0, 3.0))
    for size in (2, 10, len(data) - 1):
        with pytest.raises(MessageError, match=rf'com: truncated message \({size} bytes\)'):
            read_point_stamped(data[:size], 'com')


def test_a_frame_that_is_not_utf8_or_overruns_the_message_is_rejected():
    data = bytearray(point_stamped_cdr(Stamp(0, 0), 'wxyz', (1.0, 2.0, 3.0)))
    data[16] = 0xff
    with pytest.raises(MessageError, match=r"com: a string that is not UTF-8: b'\\xffxyz'"):
        read_point_stamped(bytes(data), 'com')
    data[12] = 200   # the frame's length, past the end
    with pytest.raises(MessageError, match=r'com: truncated message \(52 bytes\)'):
        read_point_stamped(bytes(data), 'com')


@pytest.mark.parametrize('value', [0.0, -0.0123, 1e300, math.inf])
def test_a_number_is_what_rclpy_and_rosbags_read(value):
    data = float64_cdr(value)
    assert deserialize_message(data, Float64).data == value
    assert TYPESTORE.deserialize_cdr(data, 'std_msgs/msg/Float64').data == value
    assert read_float64(serialize_message(Float64(data=value)), 'region/margin') == value


def test_a_number_cut_short_is_rejected():
    with pytest.raises(MessageError, match=r'region/margin: truncated message \(11 bytes\)'):
        read_float64(float64_cdr(1.0)[:11], 'region/margin')
