# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Contact estimation: which candidate contacts are active, and where they are.

Positions and orientations come from the robot model (frame placements for the current joint
positions and base pose). A contact on a fixed surface of known normal (a point foot, whose
frame turns with its leg, on level ground) takes that normal as its z axis instead. A contact
whose activation is ``force`` switches with hysteresis on the normal force its sensor reads:
on above ``force_on_n``, off below ``force_off_n``, and never twice within ``min_hold_s``, so
a noisy reading at a threshold does not flicker the set. When time goes back (a replay that
loops), the hold ends.
"""

from dataclasses import dataclass
import math
from typing import Dict, List, Optional, Sequence, Tuple

from balance_monitor.core.contact import Contact
from balance_monitor.core.errors import InputError
from balance_monitor.robot.candidates import ALWAYS, ContactCandidate
from balance_monitor.robot.robot_model import quaternion_xyzw, RobotModel, RobotModelError
import numpy as np


# A URDF whose links carry no <inertial> (a kinematics-only description) has no CoM.
MASSLESS_URDF = 'the URDF has no mass (no link has an <inertial>): the CoM is undefined'


def rotation_from_rpy(roll_pitch_yaw_rad) -> np.ndarray:
    """Return the rotation of URDF roll-pitch-yaw angles (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    roll, pitch, yaw = roll_pitch_yaw_rad
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def surface_aligned(rotation: np.ndarray, normal) -> np.ndarray:
    """
    Return a contact frame whose z axis is a surface's normal and x the frame's x projected.

    :param rotation: the frame's orientation (3x3, world from frame).
    :param normal: unit surface normal, same frame as ``rotation``'s columns.
    :return: 3x3 rotation; x is the projection of the frame's x axis on the surface (of its y
        axis, turned a quarter, when x is along the normal).
    """
    normal = np.asarray(normal, dtype=float)
    x_axis = rotation[:, 0] - (rotation[:, 0] @ normal) * normal
    if x_axis @ x_axis < 1e-12:
        x_axis = np.cross(rotation[:, 1], normal)
    x_axis = x_axis / math.sqrt(x_axis @ x_axis)
    return np.column_stack([x_axis, np.cross(normal, x_axis), normal])


def missing_frames(candidates: Sequence[ContactCandidate], has_frame) -> str:
    """
    Return the candidates' frames (contact and sensor) a model lacks, ``name: frame, ...``.

    :param has_frame: whether the model has a frame, by name.
    :return: '' when it has them all.
    """
    return ', '.join(f'{candidate.name}: {frame}' for candidate in candidates
                     for frame in (candidate.frame, candidate.sensor_frame)
                     if frame and not has_frame(frame))


def _fixed_offsets(candidates: Sequence[ContactCandidate]) -> List[tuple]:
    """Return each candidate's (offset [m], offset rotation), None where there is none."""
    offsets = []
    for candidate in candidates:
        offset_m = np.asarray(candidate.offset_xyz_m, dtype=float)
        offsets.append((offset_m if offset_m.any() else None,
                        rotation_from_rpy(candidate.offset_rpy_rad)
                        if any(candidate.offset_rpy_rad) else None))
    return offsets


class ContactSwitch:
    """
    Hysteresis on a sensed normal force.

    :param candidate: the contact's thresholds and hold time.
    """

    def __init__(self, candidate: ContactCandidate):
        """Start inactive, free to switch at once."""
        self.candidate = candidate
        self.active = False
        self._switched_at_s = -math.inf

    def update(self, normal_force_n: float, stamp_s: float) -> bool:
        """
        Feed one reading; return whether the state changed.

        :param normal_force_n: sensed normal force [N] (positive: pushing on the robot).
        :param stamp_s: the reading's time [s]; earlier than the last switch (a looping
            replay, a simulation reset), the hold is over.
        """
        held_s = stamp_s - self._switched_at_s
        if 0.0 <= held_s < self.candidate.min_hold_s:
            return False
        wanted = normal_force_n >= self.candidate.force_on_n if not self.active else \
            normal_force_n > self.candidate.force_off_n
        if wanted == self.active:
            return False
        self.active = wanted
        self._switched_at_s = stamp_s
        return True


@dataclass(frozen=True)
class ContactEstimate:
    """
    The active contacts at one instant.

    :ivar contacts: the active contacts, world frame, in ``contacts.names`` order.
    :ivar contact_indices: each one's index in ``contacts.names``.
    :ivar com_m: the measured CoM (x y z), world frame [m].
    :ivar warnings: stale or missing inputs, in words ('' items are never added).
    """

    contacts: Tuple[Contact, ...]
    contact_indices: Tuple[int, ...]
    com_m: np.ndarray
    warnings: Tuple[str, ...] = ()


class EstimatorInputError(InputError):
    """An input message is unusable; the message says which field and why."""


class ContactEstimator:
    """
    Active contacts and measured CoM from a robot model and sensor readings.

    :param model: the robot model.
    :param candidates: candidate contacts (validated by :func:`config.contact_candidates`).
    :param input_timeout_s: wrench and base-pose readings older than this (relative to the
        joint state) are reported stale [s].
    :raises RobotModelError: the model has no mass (no CoM), or a candidate's frame is not in
        it.
    """

    def __init__(self, model: RobotModel, candidates: Sequence[ContactCandidate],
                 input_timeout_s: float):
        """Check the model's mass and frames, and precompute the fixed offsets."""
        if not model.mass_kg > 0.0:
            raise RobotModelError(MASSLESS_URDF)
        missing = missing_frames(candidates, model.has_frame)
        if missing:
            raise RobotModelError(f'contact frames not in the model: {missing}')
        self.model = model
        self.candidates = tuple(candidates)
        self.input_timeout_s = input_timeout_s
        self._offsets = _fixed_offsets(self.candidates)
        self._sensor_normals: Dict[Tuple[int, str], Optional[np.ndarray]] = {}
        self._switches: Dict[str, ContactSwitch] = {
            candidate.name: ContactSwitch(candidate) for candidate in self.candidates
            if candidate.activation != ALWAYS}
        self._index = {candidate.name: index for index, candidate in enumerate(self.candidates)}
        self._wrench_stamps_s: Dict[str, float] = {}
        # The last normal force each sensor read [N], for the diagnostics.
        self.normal_forces_n: Dict[str, float] = {}
        self._base_stamp_s: Optional[float] = None
        self._has_joint_state = False

    def update_candidates(self, candidates: Sequence[ContactCandidate],
                          input_timeout_s: float) -> None:
        """
        Take new thresholds, sizes and friction (names, frames and activations are fixed).

        Contact states are kept, so an update does not drop a contact.
        """
        self.candidates = tuple(candidates)
        self.input_timeout_s = input_timeout_s
        self._offsets = _fixed_offsets(self.candidates)
        self._sensor_normals.clear()
        for candidate in self.candidates:
            if candidate.name in self._switches:
                self._switches[candidate.name].candidate = candidate

    @property
    def has_joint_state(self) -> bool:
        """Whether a joint state has been received (placements are known)."""
        return self._has_joint_state

    def set_joint_state(self, names: Sequence[str], positions) -> None:
        """
        Take a joint state.

        :raises EstimatorInputError: unequal lengths, NaN/Inf or unknown names (the state is
            then left unchanged).
        """
        try:
            self.model.set_joint_positions(names, positions)
        except RobotModelError as error:
            raise EstimatorInputError(f'joint_states: {error}') from None
        self._has_joint_state = True

    def set_base_pose(self, position_m, orientation_xyzw, stamp_s: float) -> None:
        """
        Take the floating base's pose in the world frame.

        :raises EstimatorInputError: NaN/Inf, a quaternion that is not unit, or a fixed base.
        """
        try:
            self.model.set_base_pose(position_m, orientation_xyzw)
        except RobotModelError as error:
            raise EstimatorInputError(f'base_pose: {error}') from None
        self._base_stamp_s = stamp_s

    def add_wrench(self, contact: str, frame_id: str, force_n, stamp_s: float) -> bool:
        """
        Take a force sensor reading; return whether the contact switched.

        :param contact: the contact the sensor belongs to.
        :param frame_id: model frame the force is expressed in (the candidate's
            ``sensor_frame`` instead, when it has one).
        :param force_n: force the environment exerts on the robot, in ``frame_id`` [N] (the
            robot's on the environment for a candidate whose ``wrench_on_robot`` is False).
        :param stamp_s: the reading's time [s].
        :raises EstimatorInputError: not a force-activated contact, unknown frame, NaN/Inf, or
            no joint state yet.
        """
        if contact not in self._switches:
            raise EstimatorInputError(f'wrench of {contact}: not a force-activated contact')
        index = self._index[contact]
        frame_id = self.candidates[index].sensor_frame or frame_id
        force = np.asarray(force_n, dtype=float)
        if force.shape != (3,) or not all(map(math.isfinite, force.tolist())):
            raise EstimatorInputError(f'wrench of {contact}: force must be 3 finite numbers, '
                                      f'got {force.tolist()}')
        if not self.model.has_frame(frame_id):
            raise EstimatorInputError(
                f'wrench of {contact}: frame {frame_id!r} is not in the model (a name of the '
                f'driver? set contacts.{contact}.sensor_frame to the URDF frame it stands for, '
                'or to universe, the world frame, for a force given in the world)')
        if not self._has_joint_state:
            raise EstimatorInputError(f'wrench of {contact}: no joint state yet')
        normal = self.candidates[index].surface_normal
        if normal is None:
            in_sensor = self._sensor_normal(index, frame_id)
            if in_sensor is not None:
                normal_force_n = float(in_sensor @ force)
            else:   # in the base frame: without kinematics after a new base pose
                sensor = self.model.placement_in_base(frame_id)
                normal = self._contact_pose(index, self.model.placement_in_base)[1][:, 2]
                normal_force_n = float(normal @ (sensor.rotation @ force))
        else:   # a fixed surface, given in the world frame
            sensor = self.model.frame_placement(frame_id)
            normal_force_n = float(np.asarray(normal) @ (sensor.rotation @ force))
        if not self.candidates[index].wrench_on_robot:
            normal_force_n = -normal_force_n
        self._wrench_stamps_s[contact] = stamp_s
        self.normal_forces_n[contact] = normal_force_n
        return self._switches[contact].update(normal_force_n, stamp_s)

    def _sensor_normal(self, index: int, frame_id: str) -> Optional[np.ndarray]:
        """
        Return a candidate's normal in a sensor frame on its contact frame's joint, else None.

        Such a sensor (a foot's, under the sole) sees the normal fixed: computed once.
        """
        key = (index, frame_id)
        if key not in self._sensor_normals:
            rotation = self.model.rigid_rotation(frame_id, self.candidates[index].frame)
            offset_rotation = self._offsets[index][1]
            if rotation is not None and offset_rotation is not None:
                rotation = rotation @ offset_rotation
            self._sensor_normals[key] = None if rotation is None else rotation[:, 2].copy()
        return self._sensor_normals[key]

    def _contact_pose(self, index: int, placement) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return a candidate's contact frame: origin [m] and rotation.

        :param placement: the model's ``frame_placement`` (world frame) or
            ``placement_in_base``.
        """
        frame = placement(self.candidates[index].frame)
        offset_m, offset_rotation = self._offsets[index]
        position = frame.position_m if offset_m is None else \
            frame.position_m + frame.rotation @ offset_m
        rotation = frame.rotation if offset_rotation is None else \
            frame.rotation @ offset_rotation
        return position, rotation

    @property
    def has_base_pose(self) -> bool:
        """Whether the base is placed: a base pose came, or the base is fixed."""
        return self.model.fixed_base or self._base_stamp_s is not None

    def unread_sensors(self) -> List[str]:
        """Return the force-activated contacts whose sensor has not been read yet."""
        return [contact for contact in self._switches if contact not in self._wrench_stamps_s]

    def is_active(self, contact: str) -> bool:
        """Whether a candidate contact is active now."""
        switch = self._switches.get(contact)
        return switch is None or switch.active

    def estimate(self, stamp_s: float) -> ContactEstimate:
        """
        Return the active contacts and the measured CoM for the current joint state.

        :param stamp_s: the joint state's time [s], against which inputs are judged stale.
        :raises EstimatorInputError: no joint state yet.
        """
        if not self._has_joint_state:
            raise EstimatorInputError('no joint state yet')
        indices = tuple(index for index, candidate in enumerate(self.candidates)
                        if self.is_active(candidate.name))
        return ContactEstimate(tuple(self.contact(index) for index in indices), indices,
                               self.model.com_m(), tuple(self._stale_inputs(stamp_s)))

    def contact(self, index: int) -> Contact:
        """
        Return a candidate as a contact at the model's configuration, active or not.

        :param index: the candidate's index in ``candidates``.
        """
        candidate = self.candidates[index]
        position, rotation = self._contact_pose(index, self.model.frame_placement)
        if candidate.surface_normal is not None:
            rotation = surface_aligned(rotation, candidate.surface_normal)
        return Contact(name=candidate.name, position_m=position,
                       orientation_xyzw=quaternion_xyzw(rotation), friction=candidate.friction,
                       half_length_m=candidate.half_length_m,
                       half_width_m=candidate.half_width_m,
                       max_normal_force_n=candidate.max_normal_force_n)

    def _stale_inputs(self, stamp_s: float) -> List[str]:
        # An unset stamp (0, a driver that leaves it) defeats staleness and the hold time
        # (readings all at t = 0 never leave min_hold_s): said instead of an age.
        warnings = [] if stamp_s else ['joint_states are not stamped (0)']
        if not self.model.fixed_base:
            if self._base_stamp_s is None:
                warnings.append('no base_pose yet (base at the origin)')
            elif not self._base_stamp_s:
                warnings.append('base_pose is not stamped (0)')
            elif stamp_s - self._base_stamp_s > self.input_timeout_s:
                warnings.append(f'base_pose is {stamp_s - self._base_stamp_s:.3g} s old')
        for contact in self._switches:
            stamp = self._wrench_stamps_s.get(contact)
            if stamp is None:
                warnings.append(f'no wrench for {contact} yet')
            elif not stamp:
                warnings.append(f'wrench of {contact} is not stamped (0)')
            elif stamp_s - stamp > self.input_timeout_s:
                warnings.append(f'wrench of {contact} is {stamp_s - stamp:.3g} s old')
        return warnings
