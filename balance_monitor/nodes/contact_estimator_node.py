# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
contact_estimator estimates the active contacts and the measured CoM from the robot model.

Subscribes ``robot_description`` (unless ``urdf_path`` is set), ``joint_states``,
``base_pose`` (unless ``fixed_base``; PoseStamped, or Odometry with ``base_pose_type``
``odometry``) and each force-activated contact's ``wrench_topic``.
Publishes, on every joint state and stamped with it: ``contacts`` (PointCloud2, see
:mod:`msg_conversions.contacts`), ``contacts/frames`` (PoseArray) and ``com`` (PointStamped).
The work is :class:`balance_monitor.pipeline.estimator_stage.EstimatorStage`'s.
"""

from pathlib import Path

from balance_monitor.nodes.base import BalanceNode, command_line, run
from balance_monitor.params.specs import (contact_candidates, contact_names, CONTACT_PARAMETERS,
                                          ESTIMATOR_PARAMETERS)
from balance_monitor.pipeline.estimator_stage import build_estimator_stage
from balance_monitor.pipeline.routes import routes
from balance_monitor.robot.robot_model import RobotModelError
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry

BASE_POSE_CLASSES = {'pose_stamped': PoseStamped, 'odometry': Odometry}


class ContactEstimatorNode(BalanceNode):
    """
    The contact estimator node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    :raises ConfigError: invalid parameters at start-up.
    :raises RobotModelError: ``urdf_path`` unreadable, or a contact frame not in its model.
    """

    def __init__(self, **kwargs):
        """Declare parameters, load the model if ``urdf_path`` is set, and subscribe."""
        super().__init__('contact_estimator', **kwargs)
        self.declare_specs(ESTIMATOR_PARAMETERS)
        for name in contact_names(self.lookup()):
            self.declare_specs(CONTACT_PARAMETERS, name)
        self.stage = build_estimator_stage(self.factory, self.lookup())
        self.advertise_outputs()
        urdf_path = self.value('urdf_path')
        if urdf_path:
            try:
                self.stage.load_model(Path(urdf_path).read_text())
            except OSError as error:
                raise RobotModelError(f'urdf_path: cannot read {urdf_path}: {error}') from None
            except RobotModelError as error:
                raise RobotModelError(f'urdf_path {urdf_path}: {error}') from None
        self.subscribe_routes(routes(self.stage.candidates, self.stage.base_pose_type))
        self.watch_parameters()

    def check_parameters(self, lookup) -> None:
        """Validate the candidates as they would be after an update."""
        contact_candidates(lookup)

    def apply_parameters(self) -> None:
        """Take updated thresholds, sizes, timeout and rate (contact states are kept)."""
        self.stage.update_candidates(contact_candidates(self.lookup()),
                                     self.value('input_timeout_s'))
        self.stage.output_rate.max_rate_hz = self.value('max_rate')


def main(args=None) -> int:
    """Run the contact estimator."""
    command_line('contact_estimator', __doc__, args)
    return run(lambda: [ContactEstimatorNode()], 'contact_estimator', args)
