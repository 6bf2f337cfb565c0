# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The QoS profiles of balance_monitor's publishers and subscriptions (see the README's tables).

Outputs are reliable, depth 1 (``region/polygon`` transient-local too, for late joiners).
High-rate inputs are subscribed as ``qos_profile_sensor_data`` is, best effort (it takes
reliable and best-effort publishers) and volatile, but deeper than its 5 messages, which are
10 ms at 500 Hz: a subscriber held up for longer would lose them.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

OUTPUT_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST)
# /clock as ros2 bag play publishes it: the latest time only; a reliable publisher is heard by
# best-effort (rclpy's and rclcpp's time sources) and reliable subscriptions alike.
CLOCK_QOS = OUTPUT_QOS
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def sensor_data_qos(depth: int) -> QoSProfile:
    """
    Return sensor data's QoS (best effort, volatile), ``depth`` messages deep.

    :param depth: the messages kept while the subscriber is busy (at least 1).
    """
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)
