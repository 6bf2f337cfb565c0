# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
contact_estimator: the active contact set and the measured CoM, from the robot model.

Subscribes ``robot_description`` (unless ``urdf_path`` is set), ``joint_states``,
``base_pose`` (unless ``fixed_base``) and each force-activated contact's ``wrench_topic``.
Publishes, on every joint state and stamped with it: ``contacts`` (PointCloud2, see
:mod:`msg_conversions.contacts`), ``contacts/frames`` (PoseArray) and ``com`` (PointStamped).
"""

from pathlib import Path
from typing import Optional

from balance_monitor.config import (contact_candidates, contact_names, CONTACT_PARAMETERS,
                                    ESTIMATOR_PARAMETERS, FORCE)
from balance_monitor.contact_estimator import ContactEstimator, EstimatorInputError
from balance_monitor.nodes.base import BalanceNode, LATCHED_QOS, OUTPUT_QOS, run, SENSOR_QOS
from balance_monitor.robot_model import RobotModel, RobotModelError
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped, WrenchStamped
from msg_conversions.common import (MessageError, point_stamped, read_force, read_joint_state,
                                    read_pose, require_frame, Stamp)
from msg_conversions.contacts import contact_frames, contacts_to_cloud
from msg_conversions.diagnostics import ERROR, STALE, WARN
from sensor_msgs.msg import JointState, PointCloud2
from std_msgs.msg import String


class ContactEstimatorNode(BalanceNode):
    """
    The contact estimator node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    :raises ConfigError: invalid parameters at start-up.
    :raises RobotModelError: ``urdf_path`` unreadable or a contact frame not in its model.
    """

    def __init__(self, **kwargs):
        """Declare parameters, load the model if ``urdf_path`` is set, and subscribe."""
        super().__init__('contact_estimator', **kwargs)
        self.declare_specs(ESTIMATOR_PARAMETERS)
        for name in contact_names(self.lookup()):
            self.declare_specs(CONTACT_PARAMETERS, name)
        self.candidates = contact_candidates(self.lookup())
        self.world_frame = self.get_parameter('world_frame').value
        self.estimator: Optional[ContactEstimator] = None
        self._contacts = self.create_publisher(PointCloud2, 'contacts', OUTPUT_QOS)
        self._frames = self.create_publisher(PoseArray, 'contacts/frames', OUTPUT_QOS)
        self._com = self.create_publisher(PointStamped, 'com', OUTPUT_QOS)
        urdf_path = self.get_parameter('urdf_path').value
        if urdf_path:
            try:
                urdf = Path(urdf_path).read_text()
            except OSError as error:
                raise RobotModelError(f'urdf_path: cannot read {urdf_path}: {error}') from None
            self._load_model(urdf)
        else:
            self.create_subscription(String, 'robot_description', self.on_robot_description,
                                     LATCHED_QOS)
            self.health.update(STALE, 'waiting for robot_description')
        self.create_subscription(JointState, 'joint_states', self.on_joint_state, SENSOR_QOS)
        if not self.get_parameter('fixed_base').value:
            self.create_subscription(PoseStamped, 'base_pose', self.on_base_pose, SENSOR_QOS)
        for candidate in self.candidates:
            if candidate.activation == FORCE:
                self.create_subscription(
                    WrenchStamped, candidate.wrench_topic,
                    lambda message, name=candidate.name: self.on_wrench(name, message),
                    SENSOR_QOS)
        self.watch_parameters()

    def _load_model(self, urdf: str) -> None:
        model = RobotModel(urdf, fixed_base=self.get_parameter('fixed_base').value)
        self.estimator = ContactEstimator(model, self.candidates,
                                          self.get_parameter('input_timeout_s').value)
        self.get_logger().info(f'robot model: {len(model.joint_names)} joints, '
                               f'{model.mass_kg:.2f} kg')
        self.health.update(STALE, 'waiting for joint_states')

    def check_parameters(self, lookup) -> None:
        """Validate the candidates as they would be after an update."""
        contact_candidates(lookup)

    def apply_parameters(self) -> None:
        """Take updated thresholds, sizes and timeout (switch states are kept)."""
        self.candidates = contact_candidates(self.lookup())
        if self.estimator is not None:
            self.estimator.update_candidates(self.candidates,
                                             self.get_parameter('input_timeout_s').value)

    def on_robot_description(self, message: String) -> None:
        """Build the model; a URDF that does not parse is an ERROR, the old model stays."""
        try:
            self._load_model(message.data)
        except RobotModelError as error:
            self.get_logger().error(f'robot_description rejected: {error}')
            self.health.update(ERROR, f'robot_description rejected: {error}')

    def on_base_pose(self, message: PoseStamped) -> None:
        """Take the base pose (world frame)."""
        if self.estimator is None:
            return
        try:
            require_frame(message, self.world_frame, 'base_pose')
            position, orientation = read_pose(message)
            self.estimator.set_base_pose(position, orientation, Stamp.of(message).seconds)
        except (MessageError, EstimatorInputError) as error:
            self.reject(error)

    def on_wrench(self, contact: str, message: WrenchStamped) -> None:
        """Take a force reading of a contact's sensor; log switches."""
        if self.estimator is None or not self.estimator.has_joint_state:
            return  # nothing to rotate it with yet
        try:
            switched = self.estimator.add_wrench(contact, message.header.frame_id,
                                                 read_force(message), Stamp.of(message).seconds)
        except (MessageError, EstimatorInputError) as error:
            self.reject(error)
            return
        if switched:
            state = 'on' if self.estimator.is_active(contact) else 'off'
            self.get_logger().info(f'contact {contact} {state}')

    def on_joint_state(self, message: JointState) -> None:
        """Estimate and publish contacts, frames and CoM, stamped with the joint state."""
        if self.estimator is None:
            return
        stamp = Stamp.of(message)
        try:
            names, positions = read_joint_state(message)
            self.estimator.set_joint_state(names, positions)
            estimate = self.estimator.estimate(stamp.seconds)
        except (MessageError, EstimatorInputError) as error:
            self.reject(error)
            return
        self.input_received()
        self._contacts.publish(contacts_to_cloud(self.factory, stamp, self.world_frame,
                                                 estimate.contacts, estimate.contact_indices))
        self._frames.publish(contact_frames(self.factory, stamp, self.world_frame,
                                            estimate.contacts))
        self._com.publish(point_stamped(self.factory, stamp, self.world_frame, estimate.com_m))
        active = ', '.join(contact.name for contact in estimate.contacts) or 'none'
        self.health.values = {'active_contacts': active,
                              'com_m': ' '.join(f'{value:.4f}' for value in estimate.com_m)}
        if estimate.warnings:
            self.health.update(WARN, '; '.join(estimate.warnings))
        else:
            self.healthy(f'{len(estimate.contacts)} active contacts')


def main(args=None) -> int:
    """Run the contact estimator."""
    return run(ContactEstimatorNode, args)
