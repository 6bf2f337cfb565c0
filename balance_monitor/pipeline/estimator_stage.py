# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The contact estimator's stage: sensors in, contacts and CoM out."""


from typing import Dict, List, Optional, Sequence

from balance_monitor.core.errors import InputError
from balance_monitor.params.specs import (contact_candidates, ContactCandidate,
                                          ESTIMATOR_PARAMETERS, stage_values)
from balance_monitor.pipeline.health import OK, STALE, WARN
from balance_monitor.pipeline.rate_limit import RateLimit
from balance_monitor.pipeline.stage import Output, Stage
from balance_monitor.robot.contact_estimator import ContactEstimator
from balance_monitor.robot.robot_model import RobotModel
from msg_conversions.common import MessageError, require_frame
from msg_conversions.contacts import contact_frames, contacts_to_cloud
from msg_conversions.factory import MessageFactory
from msg_conversions.sensor_inputs import (ForceReading, JointStateReader, read_odometry_pose,
                                           read_pose_stamped, read_wrench_stamped)
from msg_conversions.serialized import point_stamped_cdr

# base_pose_type -> the reader of base_pose's bytes (see config.BASE_POSE_TYPES).
_BASE_POSE_READERS = {'pose_stamped': read_pose_stamped, 'odometry': read_odometry_pose}


class EstimatorStage(Stage):
    """
    contact_estimator: active contacts, their frames and the measured CoM.

    :param candidates: candidate contacts.
    :param fixed_base: the model has no floating base.
    :param input_timeout_s: sensor readings older than this are reported stale [s].
    :param ignore_unknown_joints: joint names the URDF lacks are skipped, not rejected.
    :param max_rate_hz: largest output rate, by joint-state stamps (0: every joint state) [Hz].
    :param base_pose_type: ``pose_stamped`` or ``odometry``: the type of ``base_pose``.
    """

    def __init__(self, factory: MessageFactory, world_frame: str,
                 candidates: Sequence[ContactCandidate], fixed_base: bool,
                 input_timeout_s: float, ignore_unknown_joints: bool = False,
                 max_rate_hz: float = 0.0, base_pose_type: str = 'pose_stamped'):
        """Start without a model."""
        super().__init__(factory, world_frame)
        self.candidates = tuple(candidates)
        self.fixed_base = fixed_base
        self.base_pose_type = base_pose_type
        self._read_base_pose = _BASE_POSE_READERS[base_pose_type]
        self.ignore_unknown_joints = ignore_unknown_joints
        self.input_timeout_s = input_timeout_s
        self.output_rate = RateLimit(max_rate_hz)
        self.estimator: Optional[ContactEstimator] = None
        self._urdf: Optional[str] = None
        self._first_joint_state_s: Optional[float] = None
        self._early_wrenches: Dict[str, ForceReading] = {}
        self._joint_states = JointStateReader()
        self.health.update(STALE, 'waiting for robot_description')

    def load_model(self, urdf: str) -> None:
        """
        Build the model and the estimator.

        :raises RobotModelError: the URDF does not parse, or lacks a contact frame.
        """
        model = RobotModel(urdf, fixed_base=self.fixed_base,
                           ignore_unknown_joints=self.ignore_unknown_joints)
        self.estimator = ContactEstimator(model, self.candidates, self.input_timeout_s)
        self._urdf = urdf
        # A new model starts as the first did: readings wait for its first joint state.
        self._first_joint_state_s = None
        self.output_rate.reset()
        self.events.append(f'robot model: {len(model.joint_names)} joints, '
                           f'{model.mass_kg:.2f} kg')
        self.health.update(STALE, 'waiting for joint_states')

    def update_candidates(self, candidates: Sequence[ContactCandidate],
                          input_timeout_s: float) -> None:
        """Take updated thresholds, sizes and timeout (contact states are kept)."""
        self.candidates = tuple(candidates)
        self.input_timeout_s = input_timeout_s
        if self.estimator is not None:
            self.estimator.update_candidates(self.candidates, input_timeout_s)

    def on_robot_description(self, message) -> List[Output]:
        """
        Build the model; a URDF that does not parse is an ERROR and the old model stays.

        The same URDF again (a looping play publishes it at every start) changes nothing.
        """
        self.take_description(message.data, self._urdf, self.load_model)
        return []

    def on_base_pose(self, data: bytes) -> List[Output]:
        """
        Take the base pose (world frame), a serialized PoseStamped or Odometry.

        An Odometry's ``child_frame_id`` must be the root link, or empty: the pose of another
        frame is not the base's.
        """
        if self.estimator is not None:
            reading = self._read_base_pose(data, 'base_pose')
            require_frame(reading.frame_id, self.world_frame, 'base_pose')
            root_link = self.estimator.model.root_link
            if reading.child_frame_id not in ('', root_link):
                raise MessageError(f'base_pose: child_frame_id {reading.child_frame_id!r} is '
                                   f"not the model's root link {root_link!r}: the pose must be "
                                   "the base's")
            self.estimator.set_base_pose(reading.position_m, reading.orientation_xyzw,
                                         reading.stamp.seconds)
        return []

    def on_wrench(self, contact: str, data: bytes) -> List[Output]:
        """Take a force reading, a serialized WrenchStamped (kept until the first joint state)."""
        if self.estimator is None:
            return []
        reading = read_wrench_stamped(data, f'{contact} wrench')
        if not self.estimator.has_joint_state:   # nothing to rotate it with yet
            self._early_wrenches[contact] = reading
            return []
        self._add_wrench(contact, reading)
        return []

    def _add_wrench(self, contact: str, reading: ForceReading) -> None:
        if self.estimator.add_wrench(contact, reading.frame_id, reading.force_n,
                                     reading.stamp.seconds):
            state = 'on' if self.estimator.is_active(contact) else 'off'
            self.events.append(f'contact {contact} {state}')

    def on_joint_state(self, data: bytes) -> List[Output]:
        """Estimate contacts, frames and CoM from a serialized JointState, stamped with it."""
        if self.estimator is None:
            return []
        joint_state = self._joint_states.read(data)
        stamp = joint_state.stamp
        self.estimator.set_joint_state(joint_state.names, joint_state.positions)
        if self._first_joint_state_s is None:
            self._first_joint_state_s = stamp.seconds
            for contact, reading in self._early_wrenches.items():
                try:
                    self._add_wrench(contact, reading)
                except InputError as error:
                    self.reject(error)
            self._early_wrenches.clear()
        unread = self.estimator.unread_sensors()
        missing = ([] if self.estimator.has_base_pose else ['base_pose']) + (
            [f'the wrenches of {", ".join(unread)}'] if unread else [])
        if missing and stamp.seconds - self._first_joint_state_s < self.input_timeout_s:
            # At start-up, inputs that have not come yet would make a contact set that is
            # wrong (often empty, or placed with the base at the origin): wait for them, for
            # input_timeout_s at most.
            self.health.update(STALE, f'waiting for {" and ".join(missing)}')
            return []
        if self.output_rate.held_back(stamp.seconds):   # the model has the joints; no output
            return []
        estimate = self.estimator.estimate(stamp.seconds)
        frame = self.world_frame
        active = ', '.join(contact.name for contact in estimate.contacts) or 'none'
        com_x, com_y, com_z = estimate.com_m.tolist()
        self.health.values = {'active_contacts': active,
                              'com_m': f'{com_x:.4f} {com_y:.4f} {com_z:.4f}'}
        # What each sensor reads along its contact's normal: a sign or frame mistake shows.
        for contact, force_n in self.estimator.normal_forces_n.items():
            self.health.values[f'{contact}_normal_force_n'] = f'{force_n:.1f}'
        never_set = self.estimator.model.never_set_joints
        if never_set:   # at their zero position: the CoM is off if the robot has them elsewhere
            self.health.values['joints_never_received'] = ', '.join(never_set)
        warnings = self._reversed_wrenches() + list(estimate.warnings)
        if not estimate.contacts:   # nothing can balance the robot: say why first
            warnings.insert(0, 'no active contact: every sensor reads below its force_on_n'
                            if self.candidates else
                            'no candidate contacts: contacts.names is empty')
        if warnings:
            self.health.update(WARN, '; '.join(warnings))
        else:
            self.health.update(OK, f'{len(estimate.contacts)} active contacts')
        outputs = [('contacts', contacts_to_cloud(stamp, frame, estimate.contacts,
                                                  estimate.contact_indices))]
        if self.wanted('contacts/frames'):
            outputs.append(('contacts/frames', contact_frames(stamp, frame, estimate.contacts)))
        outputs.append(('com', point_stamped_cdr(stamp, frame, estimate.com_m)))
        return outputs

    def _reversed_wrenches(self) -> List[str]:
        """Say which sensors read a pull beyond their threshold: a wrench the other way round."""
        forces_n = self.estimator.normal_forces_n
        return [f'{candidate.name} reads {forces_n[candidate.name]:.1f} N along its normal: '
                'is its wrench the other way round? (contacts.'
                f'{candidate.name}.wrench_on_robot: {str(not candidate.wrench_on_robot).lower()})'
                for candidate in self.candidates
                if candidate.name in forces_n and candidate.force_on_n > 0.0
                and forces_n[candidate.name] <= -candidate.force_on_n]


def build_estimator_stage(factory: MessageFactory, lookup) -> EstimatorStage:
    """
    Return the estimator stage for parameter values (a ``name -> value`` lookup).

    :raises ConfigError: an invalid value.
    """
    values = stage_values(ESTIMATOR_PARAMETERS, lookup)
    return EstimatorStage(factory, values['world_frame'], contact_candidates(lookup),
                          values['fixed_base'], values['input_timeout_s'],
                          values['ignore_unknown_joints'], values['max_rate'],
                          values['base_pose_type'])
