# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The MuJoCo simulation of a scene: physics, the quasi-static controller, sensors, falls.

The robot starts in the posture the IK finds for the scene's contacts and CoM, holds it for
``settle_time`` (a robot that does not settle raises :class:`SceneError`), then t = 0: the
controller moves the CoM along the scene's waypoints (or toward the latest
:meth:`Simulation.set_com_target`) while holding every active contact frame, and position
servos track the IK's joints with the gravity feed-forward and the damping of the commanded
joint velocity folded into their set point (``ctrl = q_ik + (tau_ff + kv v_ik) / kp``, so the
URDF's effort limits bound the whole torque). The feed-forward's contact wrenches are
distributed over the monitor's own contact wrench cones (see
:mod:`balance_monitor.sim.controller`). Slow loops close on the simulator's state: an
integral on the horizontal CoM (the servos' sag would offset the measured CoM from the
commanded one), an admittance on each preloaded contact (a hand: force controlled along its
three axes, from its preload up to the monitor's ceiling of its normal force), and one on
each foot's normal force (foot force difference control): each moves its contact's target
until the contact carries the distribution's force.

A fall is decided physically, from MuJoCo's state and independently of the monitor: a
contact frame rotates more than :data:`TIP_ANGLE_RAD` from its settled orientation (tip),
slides more than :data:`SLIP_DISTANCE_M` along its surface (slip), or carries less than
:data:`SEPARATION_FORCE_N` for :data:`SEPARATION_TIME_S` (separation). The tip criterion
applies to soles (contacts named ``*_foot``). The first is :attr:`Simulation.fall`; every
first (cause, contact) is kept in :attr:`Simulation.events`. Only the contact boxes collide:
a fallen robot goes through the floor (the ground truth is decided before).
"""

from dataclasses import dataclass
import enum
import math
from typing import Dict, List, Optional, Set, Tuple

from balance_monitor.robot.robots import robots_directory, talos_urdf
from balance_monitor.sim.controller import ContactTask, TANGENT_COST, WholeBodyController
from balance_monitor.sim.robot import (build_mujoco_spec, FREE_JOINT, PinocchioRobot,
                                       rotation_angle_rad, rotation_rpy, servo_gains,
                                       surface_frame)
from balance_monitor.sim.scene import Scene, SceneError
import mujoco
import numpy as np
import pinocchio as pin

TALOS_SRDF = 'talos_data/srdf/talos.srdf'
REFERENCE_POSTURE = 'half_sitting'
# The base's height above the soles in half-sitting [m]: where the IK starts from.
HALF_SITTING_BASE_HEIGHT_M = 1.02
TIP_ANGLE_RAD = math.radians(2.0)
SLIP_DISTANCE_M = 0.005
SEPARATION_FORCE_N = 1.0
SEPARATION_TIME_S = 0.05
# The sensors' period [s] (500 Hz): read :meth:`Simulation.sensors` every
# ``steps_per_sensor_frame`` steps.
SENSOR_PERIOD_S = 0.002
# Falls are checked (and contact forces summed) at this period [s].
CHECK_PERIOD_S = 0.004
# Settled: every joint and the base slower than this [rad/s, m/s] at the end of settling.
SETTLED_SPEED = 0.02
# Settled: every active contact carries at least this normal force [N].
SETTLED_FORCE_N = 10.0
# The IK's initial posture must reach the contacts within this [m].
IK_TOLERANCE_M = 1e-4
# Admittance of a preloaded contact (a hand): its target moves, along each axis of the
# contact frame, at this rate per newton that the hand lacks of the feed-forward's desired
# force [m/(N s)] (time constant ~0.25 s with the arm's ~4 kN/m), within MAX_PRESS_M of where
# it touched, never asking less than MIN_PRESS_N. Without it the hand's force would be
# whatever the servos' compliance makes it: the arm saturated its torques long before the
# monitor's region said it must push that hard, and a hand dragged along by the body slid
# on a low-friction wall. The bound is wide: with the CoM far over one sole, that sole's
# soft contact rolls it by ~1 degree, the whole robot leans ~3 cm further toward the wall
# than the IK's model, and the hand's target must retreat that much (at 3 cm the hand pushed
# 60 N against a 35 N ceiling).
ADMITTANCE_M_PER_NS = 1e-3
MAX_PRESS_M = 0.08
# The same on the feet, along the normal only: the legs are ~25 times stiffer than an arm
# (time constant ~0.1 s). The servos alone would share the weight by the legs' stiffness and
# sag, not as the distribution asks (a foot came off 2 cm inside the static region).
FOOT_ADMITTANCE_M_PER_NS = 1e-4
MIN_PRESS_N = 10.0
# Integral gain of the horizontal CoM correction [1/s] and its bound [m].
COM_INTEGRAL_GAIN = 2.0
COM_CORRECTION_M = 0.02
# Hands cost this much more than feet in the feed-forward's wrench distribution,
HAND_COST = 10.0
# ... and their friction this much more than their normal force: the feet hold the robot
# as long as they can, a hand's friction is the last resort.
HAND_TANGENT_COST = 1000.0
# The distribution keeps every foot at least this loaded while it can [N]: a foot is let go
# only within a few millimetres of the region's edge.
MIN_FOOT_FORCE_N = 30.0


class FallCause(enum.Enum):
    """Why the robot is deemed fallen."""

    TIP = 'tip'
    SLIP = 'slip'
    SEPARATION = 'separation'


@dataclass(frozen=True)
class Fall:
    """
    The first loss of a contact.

    :ivar time_s: simulated time [s] (t = 0 at the end of settling).
    :ivar cause: tip, slip or separation.
    :ivar contact: the contact's name.
    :ivar value: the rotation [rad], slide [m] or normal force [N] that decided it.
    """

    time_s: float
    cause: FallCause
    contact: str
    value: float


@dataclass(frozen=True)
class SensorWrench:
    """
    One force-torque sensor: the environment's wrench on the robot's limb.

    :ivar frame_id: the URDF frame it is expressed in (and taken about).
    :ivar force_n: force [N] (3,).
    :ivar torque_nm: torque about the frame's origin [N m] (3,).
    """

    frame_id: str
    force_n: np.ndarray
    torque_nm: np.ndarray


@dataclass(frozen=True)
class SensorFrame:
    """
    All sensors at one instant.

    :ivar stamp_s: simulated time [s].
    :ivar joint_names: URDF joint names.
    :ivar joint_positions_rad: positions, same order [rad].
    :ivar base_position_m: the root link's origin, world frame [m].
    :ivar base_orientation_xyzw: the root link's orientation, world from base.
    :ivar wrenches: force-torque topic -> reading.
    """

    stamp_s: float
    joint_names: Tuple[str, ...]
    joint_positions_rad: np.ndarray
    base_position_m: np.ndarray
    base_orientation_xyzw: np.ndarray
    wrenches: Dict[str, SensorWrench]


@dataclass
class _ContactState:
    """Fall bookkeeping of one active contact (settled pose, world frame)."""

    name: str
    site_id: int
    position_m: np.ndarray
    rotation: np.ndarray
    is_sole: bool
    unloaded_since_s: Optional[float] = None


_AXES = np.arange(3)


def _cross_rows(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Return the row-wise cross products of two k x 3 arrays (np.cross costs ~30 us)."""
    return np.stack([first[:, 1] * second[:, 2] - first[:, 2] * second[:, 1],
                     first[:, 2] * second[:, 0] - first[:, 0] * second[:, 2],
                     first[:, 0] * second[:, 1] - first[:, 1] * second[:, 0]], axis=1)


def is_sole(contact: str) -> bool:
    """Whether a contact is a sole (``*_foot``): the tip criterion applies to soles only."""
    return contact.endswith('foot')


def reference_posture(robot: PinocchioRobot, overrides: Dict[str, float],
                      where: str = 'scene') -> np.ndarray:
    """
    Return half-sitting (Talos' SRDF) with joint overrides, base at the origin.

    :param robot: the model.
    :param overrides: joint -> position [rad].
    :param where: the scene file's name, for errors.
    :raises SceneError: an override names no joint.
    """
    model = robot.model
    srdf = robots_directory() / TALOS_SRDF
    q = pin.neutral(model)
    if srdf.is_file():
        pin.loadReferenceConfigurations(model, str(srdf), False)
        if REFERENCE_POSTURE in model.referenceConfigurations:
            q = model.referenceConfigurations[REFERENCE_POSTURE].copy()
    for joint, value in overrides.items():
        if joint not in robot.q_index:
            raise SceneError(f'{where}: posture.{joint}: not a joint of the URDF')
        q[robot.q_index[joint]] = value
    q[:3] = 0.0
    return q


class Simulation:
    """
    A scene in MuJoCo with its controller.

    :param scene: the validated scene.
    :param urdf_xml: the robot's URDF (default: Talos, talos_reduced).
    :raises SceneError: the IK cannot reach the scene's contacts, or the robot does not
        settle in its initial posture.
    """

    def __init__(self, scene: Scene, urdf_xml: Optional[str] = None):
        """Build both models, solve the initial posture and settle."""
        self.scene = scene
        self.urdf_xml = urdf_xml if urdf_xml is not None else talos_urdf()
        try:
            self.robot = PinocchioRobot(self.urdf_xml, scene.contact_geometries)
            spec = build_mujoco_spec(self.urdf_xml, scene.contact_geometries, scene.surfaces,
                                     scene.timestep_s)
        except ValueError as error:
            raise SceneError(f'{scene.path.name}: monitor_config: {error}') from None
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._index_model()
        self._rng = np.random.default_rng(scene.noise.seed)
        self._steps = 0
        # Physics steps since the start, settling included (for the contact force cache).
        self._total_steps = 0
        self._wrenches_step = -1
        self._wrenches: Dict[str, Tuple[np.ndarray, np.ndarray]] = {}
        self._check_every = max(1, round(CHECK_PERIOD_S / scene.timestep_s))
        self.steps_per_sensor_frame = max(1, round(SENSOR_PERIOD_S / scene.timestep_s))
        self._com_target_input: Optional[np.ndarray] = None
        self._path_index = 0
        self._pressed: Dict[str, Tuple[pin.SE3, np.ndarray]] = {}
        # The first loss of a contact, and every first (cause, contact) since t = 0.
        self.fall: Optional[Fall] = None
        self.events: List[Fall] = []
        self._event_keys: Set[Tuple[FallCause, str]] = set()
        q_reference = reference_posture(self.robot, scene.posture_rad, scene.path.name)
        self.controller = WholeBodyController(self.robot, q_reference)
        self.q_command = self._initial_posture(q_reference)
        self._set_state(self.q_command)
        self._com_target = self.robot.com_m(self.q_command)
        self._com_correction = np.zeros(3)
        self.commanded_com_m = self._com_target.copy()
        self._settle()

    # --- model ---------------------------------------------------------------------------

    def _index_model(self) -> None:
        model = self.model
        self.joint_names = tuple(self.robot.joint_names)
        self._mj_qpos = np.array([model.joint(name).qposadr[0] for name in self.joint_names])
        self._pin_q = np.array([self.robot.q_index[name] for name in self.joint_names])
        self._pin_v = np.array([self.robot.v_index[name] for name in self.joint_names])
        self._actuators = np.array([model.actuator(name).id for name in self.joint_names])
        self._stiffness = np.array([servo_gains(name)[0] for name in self.joint_names])
        self._damping = np.array([servo_gains(name)[1] for name in self.joint_names])
        self._free_qpos = model.joint(FREE_JOINT).qposadr[0]
        self._root_body = model.joint(FREE_JOINT).bodyid[0]
        self._sites = {geometry.name: model.site(f'contact_{geometry.name}').id
                       for geometry in self.scene.contact_geometries}
        self._contact_names = [geometry.name for geometry in self.scene.contact_geometries]
        # geom id -> index of the contact candidate it is the box of, -1 for the others.
        self._geom_owner = np.full(model.ngeom, -1, dtype=int)
        for index, name in enumerate(self._contact_names):
            self._geom_owner[model.geom(f'contact_{name}').id] = index
        self._sensor_bodies = {
            geometry.wrench_topic: (geometry.name, geometry.sensor_frame,
                                    model.body(geometry.sensor_frame).id)
            for geometry in self.scene.contact_geometries
            if geometry.wrench_topic and geometry.sensor_frame}

    def _set_state(self, q: np.ndarray) -> None:
        data = self.data
        data.qpos[self._free_qpos:self._free_qpos + 3] = q[:3]
        x, y, z, w = q[3:7]
        data.qpos[self._free_qpos + 3:self._free_qpos + 7] = [w, x, y, z]
        data.qpos[self._mj_qpos] = q[self._pin_q]
        data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, data)

    def measured_q(self) -> np.ndarray:
        """Return the simulator's configuration in pinocchio's layout."""
        q = np.zeros(self.robot.model.nq)
        base = self.data.qpos[self._free_qpos:self._free_qpos + 7]
        q[:3] = base[:3]
        q[3:7] = [base[4], base[5], base[6], base[3]]
        q[self._pin_q] = self.data.qpos[self._mj_qpos]
        return q

    # --- initial posture and settling ----------------------------------------------------

    def _initial_posture(self, q_reference: np.ndarray) -> np.ndarray:
        tasks = []
        for placement in self.scene.contacts:
            point, rotation = surface_frame(self.scene.surface(placement.surface))
            position = np.asarray(placement.position_m, dtype=float)
            position = position - rotation[:, 2] * (rotation[:, 2] @ (position - point))
            yaw = placement.yaw_rad or 0.0
            target = pin.SE3(rotation @ rotation_rpy((0.0, 0.0, yaw)), position)
            hand = placement.name.endswith('hand')
            tasks.append(ContactTask(placement.name, target, placement.yaw_rad is None,
                                     placement.preload_n, HAND_COST if hand else 1.0,
                                     self.scene.geometry(placement.name),
                                     HAND_TANGENT_COST if hand else TANGENT_COST,
                                     placement.preload_n if hand else MIN_FOOT_FORCE_N))
        self.controller.set_tasks(tasks)
        q = q_reference.copy()
        centre = np.mean([task.target.translation for task in tasks], axis=0)
        q[:2] = centre[:2]
        q[2] = HALF_SITTING_BASE_HEIGHT_M + centre[2]
        q = self.controller.solve(q, np.asarray(self.scene.com_m), iterations=1500)
        errors = self.controller.task_errors(q)
        worst = max(errors, key=errors.get)
        if errors[worst] > IK_TOLERANCE_M:
            raise SceneError(f'{self.scene.path.name}: contacts.{worst}: the IK cannot reach '
                             f'it (off by {errors[worst] * 1e3:.1f} mm)')
        # The tasks then hold their full pose; preloaded contacts are force controlled.
        self._pressed = {}
        for task in self.controller.tasks:
            task.target = pin.SE3(self.controller.data.oMf[
                self.robot.frame_id(f'contact_{task.name}')])
            task.normal_only = False
            self._pressed[task.name] = (task.target.copy(), np.zeros(3))
        return q

    def _settle(self) -> None:
        scene = self.scene
        steps = round(scene.settle_time_s / scene.timestep_s)
        self._contacts = []
        for placement in scene.contacts:
            site = self.model.site(f'contact_{placement.name}').id
            self._contacts.append(_ContactState(placement.name, site, np.zeros(3), np.eye(3),
                                                is_sole(placement.name)))
        placed = {task.name: task.target.translation.copy() for task in self.controller.tasks}
        for _ in range(steps):
            self._step_physics(settling=True)
        speed = float(np.max(np.abs(self.data.qvel)))
        forces = self.normal_forces_n()
        unloaded = [contact.name for contact in self._contacts
                    if forces.get(contact.name, 0.0) < SETTLED_FORCE_N]
        moved = {contact.name: float(np.linalg.norm(self.data.site_xpos[contact.site_id]
                                                    - placed[contact.name]))
                 for contact in self._contacts}
        worst = max(moved, key=moved.get)
        why = ''
        if unloaded:
            why = f'contacts {", ".join(unloaded)} unloaded'
        elif moved[worst] > SLIP_DISTANCE_M:
            why = f'{worst} moved {moved[worst] * 1e3:.1f} mm'
        elif speed > SETTLED_SPEED:
            why = f'still moving at {speed:.3f} rad/s'
        if why:
            raise SceneError(f'{scene.path.name}: the robot does not settle in its initial '
                             f'posture within {scene.settle_time_s} s ({why})')
        for contact in self._contacts:
            contact.position_m = self.data.site_xpos[contact.site_id].copy()
            contact.rotation = self.data.site_xmat[contact.site_id].reshape(3, 3).copy()
        self.fall = None
        self.events = []
        self._event_keys = set()
        self.data.time = 0.0
        self._steps = 0
        self._path_index = 0

    # --- stepping ------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Return the simulated time since the end of settling [s]."""
        return float(self.data.time)

    @property
    def measured_com_m(self) -> np.ndarray:
        """Return the simulator's CoM (the root's subtree CoM), world frame [m]."""
        return self.data.subtree_com[self._root_body].copy()

    @property
    def contact_names(self) -> Tuple[str, ...]:
        """Return the active contacts' names (held by the controller)."""
        return tuple(contact.name for contact in self._contacts)

    def contact_frames(self) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
        """
        Return each active contact's frame now: origin [m] and orientation x y z w, world.

        The frame of the monitor's configuration (its ``frame`` and offset), measured in the
        simulator: what the contact estimator computes from the sensors.
        """
        frames = {}
        for contact in self._contacts:
            quaternion = np.zeros(4)
            mujoco.mju_mat2Quat(quaternion, self.data.site_xmat[contact.site_id])
            frames[contact.name] = (self.data.site_xpos[contact.site_id].copy(),
                                    np.roll(quaternion, -1))
        return frames

    def set_com_target(self, com_m) -> None:
        """
        Take the monitor's latest CoM target (``track_target`` scenes).

        :param com_m: target, world frame [m]; approached at the scene's speed, its x and y
            (the CoM keeps its height: the monitor's region is horizontal).
        """
        target = np.asarray(com_m, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ValueError(f'com target must be 3 finite numbers, got {target.tolist()}')
        self._com_target_input = target

    def _advance_target(self, dt_s: float) -> None:
        scene = self.scene
        reach = scene.speed_mps * dt_s
        if scene.track_target:
            goal = None
            if self._com_target_input is not None:
                # The region is horizontal: the CoM keeps its height.
                goal = np.append(self._com_target_input[:2], self._com_target[2])
        else:
            goal = None
            while self._path_index < len(scene.waypoints_m):
                goal = scene.waypoints_m[self._path_index]
                if np.linalg.norm(goal - self._com_target) > 1e-9:
                    break
                self._path_index += 1
                goal = None
        if goal is None:
            return
        delta = goal - self._com_target
        distance = float(np.linalg.norm(delta))
        self._com_target = goal.copy() if distance <= reach else \
            self._com_target + delta * (reach / distance)

    def _control(self, moving: bool) -> None:
        dt_s = self.scene.timestep_s * self.scene.control_divisor
        if moving:
            self._advance_target(dt_s)
            if self.fall is None:
                # Integral action on the horizontal CoM: the servos' sag (a mm or two) would
                # otherwise offset the measured CoM from the commanded one for good, and a
                # target computed from the measured CoM (the monitor's reference) would walk.
                error = self._com_target[:2] - self.measured_com_m[:2]
                self._com_correction[:2] = np.clip(
                    self._com_correction[:2] + COM_INTEGRAL_GAIN * dt_s * error,
                    -COM_CORRECTION_M, COM_CORRECTION_M)
        if self.fall is None:
            self._admit(dt_s)
        previous = self.q_command[self._pin_q]
        self.q_command, torques = self.controller.update(self.q_command,
                                                         self._com_target + self._com_correction)
        self.commanded_com_m = self.robot.com_m(self.q_command)
        # The servos' damping acts on the error to the commanded joint velocity (the IK's
        # step over the update), not on the velocity itself: a moving joint is not dragged.
        velocity = (self.q_command[self._pin_q] - previous) / dt_s
        # The feed-forward is the previous command's, one update (<= 10 ms) old: one kinematics
        # pass serves both.
        self.data.ctrl[self._actuators] = (
            self.q_command[self._pin_q]
            + (torques[self._pin_v - 6] + self._damping * velocity) / self._stiffness)

    def _admit(self, dt_s: float) -> None:
        """Move each pressed contact's target toward the feed-forward's desired force."""
        if not self._pressed:
            return
        wrenches = self.contact_wrenches()
        for task in self.controller.tasks:
            if task.name not in self._pressed:
                continue
            surface_pose, offset = self._pressed[task.name]
            rotation = surface_pose.rotation
            desired = rotation.T @ self.controller.desired_force_n.get(
                task.name, rotation[:, 2] * task.preload_n)
            # The hand is force controlled, from its preload up to the monitor's ceiling of
            # its normal force (what the arm pushes in the scene's posture within its effort
            # limits); with the CoM outside the static region (no distribution in the cones)
            # it presses as hard as that ceiling allows and holds its place (its tangential
            # forces are then what holding the robot takes: beyond its friction, it slides).
            ceiling = task.geometry.max_normal_force_n if task.geometry is not None else \
                math.inf
            feasible = self.controller.distribution_feasible
            measured = rotation.T @ wrenches.get(task.name, (np.zeros(3),))[0]
            if task.preload_n > 0.0:
                if not feasible and math.isfinite(ceiling):
                    desired[2] = ceiling
                desired[2] = min(max(desired[2], task.preload_n, MIN_PRESS_N), ceiling)
                error = desired - measured
                if not feasible:
                    error[:2] = 0.0
                gain = ADMITTANCE_M_PER_NS
            else:
                # A foot: its normal force only (foot force difference control), and held
                # where it is outside the region (the distribution is then least squares).
                error = np.array([0.0, 0.0, max(desired[2], 0.0) - measured[2]])
                if not feasible:
                    error[2] = 0.0
                gain = FOOT_ADMITTANCE_M_PER_NS
            offset = np.clip(offset + gain * dt_s * error, -MAX_PRESS_M, MAX_PRESS_M)
            self._pressed[task.name] = (surface_pose, offset)
            # +offset is against the force on the robot: into the surface for the normal.
            task.target = pin.SE3(rotation, surface_pose.translation - rotation @ offset)

    def _step_physics(self, settling: bool) -> None:
        if self._steps % self.scene.control_divisor == 0:
            self._control(moving=not settling)
        mujoco.mj_step(self.model, self.data)
        self._steps += 1
        self._total_steps += 1

    def step(self) -> None:
        """Advance by one physics step; the controller runs at its divisor, falls are checked."""
        self._step_physics(settling=False)
        if self._steps % self._check_every == 0:
            self._check_fall()

    def run_until(self, time_s: float, stop_on_fall: bool = False) -> Optional[Fall]:
        """
        Step until a simulated time [s]; return the fall, if any.

        :param stop_on_fall: return as soon as a fall is recorded.
        """
        while self.data.time < time_s - 0.5 * self.scene.timestep_s:
            self.step()
            if stop_on_fall and self.fall is not None:
                break
        return self.fall

    # --- contact forces, falls and sensors -----------------------------------------------

    def contact_wrenches(self) -> Dict[str, Tuple[np.ndarray, np.ndarray]]:
        """
        Return each touching contact's wrench from the environment on the robot, world frame.

        :return: contact name -> (force [N], moment about the world origin [N m]); computed
            once per physics step. With elliptic cones a contact's constraint forces are its
            force in the contact frame (normal, tangents): read from ``efc_force`` at once.
        """
        if self._wrenches_step == self._total_steps:
            return self._wrenches
        data = self.data
        wrenches = {}
        if data.ncon:
            contacts = data.contact
            owner = self._geom_owner[contacts.geom]     # ncon x 2: candidate index or -1
            limb = owner.max(axis=1)                    # robot geoms never touch each other
            address = contacts.efc_address
            used = np.flatnonzero((limb >= 0) & (address >= 0))
            if used.size:
                limb = limb[used]
                local = data.efc_force[address[used][:, None] + _AXES]
                # The contact frame's rows are its axes; MuJoCo's force acts on geom2.
                sign = np.where(owner[used, 1] >= 0, 1.0, -1.0)
                forces = np.einsum('kij,ki->kj', contacts.frame[used].reshape(-1, 3, 3),
                                   local) * sign[:, None]
                moments = _cross_rows(contacts.pos[used], forces)
                count = len(self._contact_names)
                force_sums = np.zeros((count, 3))
                moment_sums = np.zeros((count, 3))
                np.add.at(force_sums, limb, forces)
                np.add.at(moment_sums, limb, moments)
                wrenches = {self._contact_names[index]: (force_sums[index], moment_sums[index])
                            for index in set(limb.tolist())}
        self._wrenches, self._wrenches_step = wrenches, self._total_steps
        return wrenches

    def normal_forces_n(self) -> Dict[str, float]:
        """Return each touching contact's force along its contact frame's z (normal) [N]."""
        site_xmat = self.data.site_xmat
        return {name: float(force @ site_xmat[self._sites[name]].reshape(3, 3)[:, 2])
                for name, (force, _) in self.contact_wrenches().items()}

    def _check_fall(self) -> None:
        forces = self.normal_forces_n()
        now = self.time_s
        for contact in self._contacts:
            rotation = self.data.site_xmat[contact.site_id].reshape(3, 3)
            angle = rotation_angle_rad(contact.rotation, rotation)
            moved = self.data.site_xpos[contact.site_id] - contact.position_m
            normal = contact.rotation[:, 2]
            slide = float(np.linalg.norm(moved - normal * (normal @ moved)))
            force = forces.get(contact.name, 0.0)
            if force < SEPARATION_FORCE_N:
                if contact.unloaded_since_s is None:
                    contact.unloaded_since_s = now
            else:
                contact.unloaded_since_s = None
            if contact.is_sole and angle > TIP_ANGLE_RAD:
                self._record(Fall(now, FallCause.TIP, contact.name, angle))
            if slide > SLIP_DISTANCE_M:
                self._record(Fall(now, FallCause.SLIP, contact.name, slide))
            if contact.unloaded_since_s is not None and \
                    now - contact.unloaded_since_s >= SEPARATION_TIME_S - 1e-9:
                self._record(Fall(now, FallCause.SEPARATION, contact.name, force))

    def _record(self, event: Fall) -> None:
        key = (event.cause, event.contact)
        if key not in self._event_keys:
            self._event_keys.add(key)
            self.events.append(event)
            if self.fall is None:
                self.fall = event

    def check_fall(self) -> Optional[Fall]:
        """Check the fall criteria now (:meth:`step` does at its period); return the fall."""
        self._check_fall()
        return self.fall

    def sensors(self) -> SensorFrame:
        """Return the sensors now (noise as the scene asks, deterministic for its seed)."""
        data, noise, rng = self.data, self.scene.noise, self._rng
        base = data.qpos[self._free_qpos:self._free_qpos + 7]
        position = base[:3].copy()
        orientation = np.array([base[4], base[5], base[6], base[3]])
        if noise.base_position_m:
            position = position + rng.normal(0.0, noise.base_position_m, 3)
        if noise.base_orientation_rad:
            turn = pin.exp3(rng.normal(0.0, noise.base_orientation_rad, 3))
            rotation = pin.Quaternion(orientation).toRotationMatrix() @ turn
            orientation = pin.Quaternion(rotation).coeffs().copy()
        contact_wrenches = self.contact_wrenches()
        wrenches = {}
        for topic, (contact, frame, body) in self._sensor_bodies.items():
            rotation = data.xmat[body].reshape(3, 3)
            force, moment = contact_wrenches.get(contact, (np.zeros(3), np.zeros(3)))
            # About the sensor's origin o: M_o = M_0 - o x F.
            ox, oy, oz = data.xpos[body]
            fx, fy, fz = force
            torque = moment - np.array([oy * fz - oz * fy, oz * fx - ox * fz, ox * fy - oy * fx])
            force, torque = force @ rotation, torque @ rotation
            if noise.force_n:
                force = force + rng.normal(0.0, noise.force_n, 3)
            if noise.torque_nm:
                torque = torque + rng.normal(0.0, noise.torque_nm, 3)
            wrenches[topic] = SensorWrench(frame, force, torque)
        return SensorFrame(
            stamp_s=self.time_s, joint_names=self.joint_names,
            joint_positions_rad=data.qpos[self._mj_qpos].copy(),
            base_position_m=position, base_orientation_xyzw=orientation, wrenches=wrenches)
