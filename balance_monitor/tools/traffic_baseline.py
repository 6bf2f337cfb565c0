# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The latency benchmark's baseline (``--layouts traffic_only``): the nodes' traffic, not their work.

One node, spun as ``monitor`` is (:func:`balance_monitor.nodes.base.run`: the same
EventsExecutor and loop), with the estimator's subscriptions as a parameter file sets them
(``robot_description``, and ``joint_states``, ``base_pose`` and each force sensor's wrench
topic taken serialized, ``input_queue_depth`` deep), and ``region/margin`` published reliable
for every joint state. Its callbacks do nothing but that publication, which holds the joint
state's stamp [s] (read from its header) instead of a margin, so that the benchmark can match
it. What it takes is what rclpy and Fast DDS take for the benchmark's messages; the rest of a
layout's CPU is this package's.

Usage: ``python -m balance_monitor.tools.traffic_baseline CONFIG [--ros-args ...]``.
"""

import sys

from balance_monitor.nodes.base import run
from balance_monitor.nodes.contact_estimator_node import BASE_POSE_CLASSES
from balance_monitor.nodes.qos import LATCHED_QOS, OUTPUT_QOS, sensor_data_qos
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.params.specs import (contact_candidates, ESTIMATOR_PARAMETERS, FORCE,
                                          stage_values)
from geometry_msgs.msg import WrenchStamped
from msg_conversions.cdr import CdrReader
from msg_conversions.serialized import float64_cdr
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String


class TrafficBaseline(Node):
    """
    The estimator's subscriptions and the region's margin publisher, without their work.

    :param estimator_parameters: the contact_estimator's parameters (name -> value).
    """

    def __init__(self, estimator_parameters: dict):
        """Subscribe as the estimator would; publish region/margin as the region node does."""
        super().__init__('traffic_baseline')
        lookup = estimator_parameters.__getitem__
        values = stage_values(ESTIMATOR_PARAMETERS, lookup)
        inputs = sensor_data_qos(values['input_queue_depth'])
        self._margin = self.create_publisher(Float64, 'region/margin', OUTPUT_QOS)
        if not values['urdf_path']:
            self.create_subscription(String, 'robot_description', self._ignore, LATCHED_QOS)
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, inputs,
                                 raw=True)
        if not values['fixed_base']:
            self.create_subscription(BASE_POSE_CLASSES[values['base_pose_type']], 'base_pose',
                                     self._ignore, inputs, raw=True)
        for candidate in contact_candidates(lookup):
            if candidate.activation == FORCE:
                self.create_subscription(WrenchStamped, candidate.wrench_topic, self._ignore,
                                         inputs, raw=True)

    def _ignore(self, message) -> None:
        pass

    def _on_joint_state(self, data: bytes) -> None:
        stamp, _ = CdrReader(data, 'joint_states').header()
        self._margin.publish(float64_cdr(stamp.seconds))


def main(args=None) -> int:
    """Run the baseline node with a parameter file's estimator parameters (the first argument)."""
    args = sys.argv[1:] if args is None else args
    if not args or args[0].startswith('-'):
        print('usage: python -m balance_monitor.tools.traffic_baseline CONFIG [--ros-args ...]',
              file=sys.stderr)
        return 2
    config, ros_args = args[0], args[1:]
    # Read when the node is made: run() reports a file it cannot read as it does a bad value.
    return run(lambda: [TrafficBaseline(read_parameter_file(config, 'contact_estimator'))],
               'traffic_baseline', ['', *ros_args])


if __name__ == '__main__':
    sys.exit(main())
