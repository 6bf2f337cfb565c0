# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Waiting for the nodes' and a recorder's subscriptions before a bag is played into them."""

from balance_monitor.tools.graph_wait import (await_subscriptions, expected_subscriptions,
                                              GraphNotReady)
from helpers import REPOSITORY
import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from std_msgs.msg import String

pytestmark = [pytest.mark.ros, pytest.mark.slow]

CONFIG = REPOSITORY / 'config' / 'talos.yaml'
# What the three nodes subscribe to with talos.yaml, from their topic tables in the README.
THREE_NODES = {'/robot_description': 3, '/joint_states': 1, '/base_pose': 1,
               '/left_ankle_ft': 1, '/right_ankle_ft': 1, '/left_wrist_ft': 1,
               '/right_wrist_ft': 1, '/contacts': 2, '/com': 2, '/com_target': 1,
               '/chebyshev/com_radius': 1, '/com_commanded': 1}
NODE_INPUTS = {'/robot_description': 3, '/joint_states': 1, '/base_pose': 1,
               '/left_ankle_ft': 1, '/right_ankle_ft': 1, '/left_wrist_ft': 1,
               '/right_wrist_ft': 1, '/com_commanded': 1}


@pytest.fixture
def probe():
    context = Context()
    rclpy.init(context=context)
    node = Node('graph_wait_test', context=context)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def test_the_subscriptions_of_three_nodes_and_a_recorder():
    expected = expected_subscriptions(CONFIG, ['com', 'region/margin'], one_process=False)
    assert expected == {**THREE_NODES, '/com': 3, '/region/margin': 1}


def test_in_one_process_the_topics_between_the_nodes_have_none_but_the_recorders():
    expected = expected_subscriptions(CONFIG, ['com', 'region/margin'], one_process=True)
    assert expected == {**NODE_INPUTS, '/com': 1, '/region/margin': 1}


def test_a_namespace_and_a_model_from_a_file_change_the_names_and_counts(tmp_path):
    config = tmp_path / 'from_file.yaml'
    config.write_text(CONFIG.read_text() + '\n/talos/contact_estimator:\n  ros__parameters:\n'
                      '    urdf_path: /robot.urdf\n')
    expected = expected_subscriptions(config, [], one_process=False, namespace='/talos')
    assert expected == {f'/talos{topic}': count - (topic == '/robot_description')
                        for topic, count in THREE_NODES.items()}


def test_it_returns_once_the_subscriptions_are_there(probe):
    probe.create_subscription(String, 'graph_wait_a', lambda message: None, 1)
    assert await_subscriptions(probe, {'/graph_wait_a': 1}, 10.0, settle_s=0.2) >= 0.2


def test_a_timeout_names_the_topics_short_of_subscriptions(probe):
    probe.create_subscription(String, 'graph_wait_b', lambda message: None, 1)
    with pytest.raises(GraphNotReady, match=r'^after 0.3 s the graph still lacks subscriptions: '
                                            r'/graph_wait_b \(1 of 2\), '
                                            r'/graph_wait_c \(0 of 1\)$'):
        await_subscriptions(probe, {'/graph_wait_b': 2, '/graph_wait_c': 1}, 0.3)


def test_a_failure_ends_the_wait_with_its_reason(probe):
    with pytest.raises(GraphNotReady, match='^record ended with status 2$'):
        await_subscriptions(probe, {'/graph_wait_d': 1}, 30.0,
                            failed=lambda: 'record ended with status 2')
