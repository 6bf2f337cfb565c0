# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A physically consistent, quasi-static multi-contact recording of the Talos humanoid.

The robot (example-robot-data's ``talos_reduced.urdf``) follows a timeline of CoM targets and
hand targets. Inverse kinematics (pinocchio, damped Gauss-Newton) keeps the feet — and the hand
once it touches the wall — fixed on their surfaces while the CoM follows its path, at
``IK_RATE_HZ``; joint angles are interpolated to the recording rate. At every instant a force
distribution balances gravity (a least-squares QP inside the active contacts' wrench cones, with
the hand's share ramped in); the four force-torque sensors read it, expressed in their frames,
plus noise. Contact frames and sensors come from ``config/talos.yaml``, so the recording is what
the nodes expect. Once the CoM has left the region no balancing distribution exists (the robot
would fall): the sensors then read the least-norm wrenches that balance gravity with no cone
constraint.

The generator also returns its own ground truth: the true margin of the true CoM against the
region of the true contact set, computed without noise.
"""

from dataclasses import dataclass, replace
import math
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from balance_monitor.bag.files import offered_qos, written_whole
from balance_monitor.core.contact import Contact
from balance_monitor.core.equilibrium import build_equilibrium, least_norm_solution
from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.core.qp_backends import DaqpBackend, INFINITY, QpProblem
from balance_monitor.core.status import Status
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.params.specs import contact_candidates, ContactCandidate
from balance_monitor.pipeline.region_tracker import RegionTracker
from balance_monitor.robot.contact_estimator import missing_frames, rotation_from_rpy
from balance_monitor.robot.robots import talos_urdf
from msg_conversions.common import header, pose, Stamp
from msg_conversions.factory import RosbagsFactory
import numpy as np
import pinocchio as pin
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

IK_RATE_HZ = 50.0
IK_ITERATIONS = 6
GROUND_TRUTH_TOLERANCE_M = 1e-5   # the true region follows the true contacts this closely
HAND_SPEED_MPS = 0.25   # a free hand moves towards its target no faster (quasi-static)
HAND_TURN_RATE_RADPS = 1.0
# Talos' half-sitting posture (its SRDF), ankle rolls zero so that the soles are level.
HALF_SITTING = {
    'leg_left_3_joint': -0.411354, 'leg_left_4_joint': 0.859395, 'leg_left_5_joint': -0.448041,
    'leg_right_3_joint': -0.411354, 'leg_right_4_joint': 0.859395,
    'leg_right_5_joint': -0.448041, 'torso_2_joint': 0.006761,
    'arm_left_1_joint': 0.25847, 'arm_left_2_joint': 0.173046, 'arm_left_3_joint': -0.0002,
    'arm_left_4_joint': -0.525366, 'arm_left_7_joint': 0.1,
    'arm_right_1_joint': -0.25847, 'arm_right_2_joint': -0.173046, 'arm_right_3_joint': 0.0002,
    'arm_right_4_joint': -0.525366, 'arm_right_7_joint': 0.1,
}
SENSORS = {'left_foot': 'leg_left_6_link', 'right_foot': 'leg_right_6_link',
           'left_hand': 'wrist_left_ft_link', 'right_hand': 'wrist_right_ft_link'}
JOINT_NOISE_RAD = 2e-5
BASE_NOISE_M = 5e-5
FORCE_NOISE_N = 2.0
TORQUE_NOISE_NM = 0.2


@dataclass(frozen=True)
class Waypoint:
    """
    Where the robot should be at a time.

    :ivar time_s: time from the start [s].
    :ivar com_xy_m: CoM target, horizontal [m], world frame.
    :ivar hand_xyz_m: left-hand contact target [m] (None: the hand keeps its posture).
    :ivar hand_contact: the hand touches the wall (its pose is then held fixed).
    :ivar hand_share: least share of the weight carried by the hand along its normal.
    :ivar right_foot_lift_m: height of the right sole above the ground [m] (0: on it).
    """

    time_s: float
    com_xy_m: Tuple[float, float]
    hand_xyz_m: Optional[Tuple[float, float, float]] = None
    hand_contact: bool = False
    hand_share: float = 0.0
    right_foot_lift_m: float = 0.0


@dataclass(frozen=True)
class Frame:
    """
    One instant of the recording (ground truth, before noise).

    :ivar time_s: time from the start [s].
    :ivar q: pinocchio configuration (base pose, then joints).
    :ivar contacts: the true active contacts.
    :ivar wrenches: contact name -> 6-D wrench on the robot in its contact frame [N, N m].
    :ivar com_m: the CoM [m].
    :ivar margin_m: the true margin of the CoM (negative outside).
    :ivar balanced: a distribution inside the cones exists (else the wrenches are the
        least-norm ones that balance gravity).
    """

    time_s: float
    q: np.ndarray
    contacts: Tuple[Contact, ...]
    wrenches: Dict[str, np.ndarray]
    com_m: np.ndarray
    margin_m: float
    balanced: bool


class SceneError(BalanceMonitorError, ValueError):
    """A parameter file that does not describe the Talos scene; the message says why."""


class TalosScene:
    """
    The Talos model with its contact frames from a parameter file.

    :param config: parameter file with ``contacts.*`` (the nodes' file): the four candidates
        of :data:`SENSORS`, on frames of the Talos.
    :raises SceneError: another robot's file, or one without those candidates.
    """

    def __init__(self, config: Path):
        """Load the model, the candidates and the half-sitting posture on flat ground."""
        self.urdf = talos_urdf()
        self.model = pin.buildModelFromXML(self.urdf, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        self.mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        self.candidates = {candidate.name: candidate for candidate in contact_candidates(
            read_parameter_file(config, 'contact_estimator').__getitem__)}
        missing = [name for name in SENSORS if name not in self.candidates]
        if missing:
            raise SceneError(f'{config}: the recording needs the candidates '
                             f'{", ".join(SENSORS)}; the file has no {", ".join(missing)}')
        absent = missing_frames(self.candidates.values(), self.model.existFrame)
        if absent:
            raise SceneError(f'{config}: the recording is of the Talos, and this is not a Talos '
                             f'configuration (contact frames not in the model: {absent})')
        self.joint_names = [self.model.names[i] for i in range(2, self.model.njoints)]
        q = pin.neutral(self.model)
        for name, value in HALF_SITTING.items():
            q[self.joint_q(name)] = value
        pin.framesForwardKinematics(self.model, self.data, q)
        q[2] -= self.contact_placement(q, 'left_foot').translation[2]
        self.q_reference = q

    def joint_q(self, name: str) -> int:
        """Return the configuration index of a one-degree-of-freedom joint."""
        return self.model.joints[self.model.getJointId(name)].idx_q

    def contact_placement(self, q: np.ndarray, contact: str) -> pin.SE3:
        """Return a contact frame's world placement (frame placement times the offset)."""
        candidate = self.candidates[contact]
        pin.framesForwardKinematics(self.model, self.data, q)
        frame = self.data.oMf[self.model.getFrameId(candidate.frame)]
        return frame * pin.SE3(rotation_from_rpy(candidate.offset_rpy_rad),
                               np.asarray(candidate.offset_xyz_m))

    def contact(self, q: np.ndarray, name: str) -> Contact:
        """Return a candidate as an active contact at configuration q."""
        candidate: ContactCandidate = self.candidates[name]
        placement = self.contact_placement(q, name)
        return Contact(name, placement.translation,
                       pin.Quaternion(placement.rotation).coeffs(), candidate.friction,
                       candidate.half_length_m, candidate.half_width_m,
                       candidate.max_normal_force_n)

    def com_m(self, q: np.ndarray) -> np.ndarray:
        """Return the CoM [m]."""
        return pin.centerOfMass(self.model, self.data, q).copy()


def wall_rotation() -> np.ndarray:
    """Return the hand contact orientation on a wall in front: z = -x (normal into the robot)."""
    return pin.utils.rpyToMatrix(0.0, -math.pi / 2, 0.0)


class InverseKinematics:
    """
    Damped Gauss-Newton on stacked pose and CoM tasks, warm-started from the last solution.

    :param scene: the robot.
    """

    def __init__(self, scene: TalosScene):
        """Fix the feet where they stand at the reference posture."""
        self.scene = scene
        q = scene.q_reference
        self.feet = {name: scene.contact_placement(q, name)
                     for name in ('left_foot', 'right_foot')}
        self.q = q.copy()
        self.hand_hold: Optional[pin.SE3] = None

    def _pose_task(self, name: str, target: pin.SE3, weight: float):
        scene = self.scene
        current = scene.contact_placement(self.q, name)
        error = pin.log6(current.inverse() * target).vector
        candidate = scene.candidates[name]
        frame_id = scene.model.getFrameId(candidate.frame)
        jacobian = pin.getFrameJacobian(scene.model, scene.data, frame_id, pin.LOCAL)
        offset = pin.SE3(rotation_from_rpy(candidate.offset_rpy_rad),
                         np.asarray(candidate.offset_xyz_m))
        return weight * offset.inverse().action @ jacobian, weight * error

    def solve(self, waypoint: Waypoint) -> np.ndarray:
        """Return the configuration reaching the waypoint's targets (least squares)."""
        scene, model = self.scene, self.scene.model
        hand = self._hand_target(waypoint)
        for _ in range(IK_ITERATIONS):
            pin.computeJointJacobians(model, scene.data, self.q)
            pin.framesForwardKinematics(model, scene.data, self.q)
            rows, errors = [], []
            for name, placement in self.feet.items():
                if name == 'right_foot' and waypoint.right_foot_lift_m > 0.0:
                    placement = pin.SE3(placement.rotation, placement.translation
                                        + np.array([0.0, 0.0, waypoint.right_foot_lift_m]))
                jacobian, error = self._pose_task(name, placement, 100.0)
                rows.append(jacobian)
                errors.append(error)
            if hand is not None:
                jacobian, error = self._pose_task('left_hand', hand, 30.0)
                rows.append(jacobian)
                errors.append(error)
            com = pin.centerOfMass(model, scene.data, self.q)
            com_jacobian = pin.jacobianCenterOfMass(model, scene.data, self.q)
            rows.append(10.0 * com_jacobian[:2])
            errors.append(10.0 * (np.asarray(waypoint.com_xy_m) - com[:2]))
            # Regularisation: trunk upright, joints near half-sitting, base position free.
            posture = np.diag(np.r_[np.zeros(3), np.ones(3), 0.1 * np.ones(model.nv - 6)])
            rows.append(posture)
            errors.append(posture @ pin.difference(model, self.q, scene.q_reference))
            jacobian, error = np.vstack(rows), np.concatenate(errors)
            step = np.linalg.solve(jacobian.T @ jacobian + 1e-6 * np.eye(model.nv),
                                   jacobian.T @ error)
            self.q = pin.integrate(model, self.q, step)
        return self.q.copy()

    def _hand_target(self, waypoint: Waypoint) -> Optional[pin.SE3]:
        if waypoint.hand_contact:
            if self.hand_hold is None:
                self.hand_hold = pin.SE3(wall_rotation(), np.asarray(waypoint.hand_xyz_m))
            return self.hand_hold
        self.hand_hold = None
        if waypoint.hand_xyz_m is None:
            return None
        current = self.scene.contact_placement(self.q, 'left_hand')
        step = pin.log6(current.inverse() * pin.SE3(wall_rotation(),
                                                    np.asarray(waypoint.hand_xyz_m))).vector
        for part, limit in ((slice(0, 3), HAND_SPEED_MPS), (slice(3, 6), HAND_TURN_RATE_RADPS)):
            norm = float(np.linalg.norm(step[part]))
            if norm > limit / IK_RATE_HZ:
                step[part] *= limit / IK_RATE_HZ / norm
        return current * pin.exp6(step)


def interpolate_waypoints(waypoints: Sequence[Waypoint], time_s: float) -> Waypoint:
    """Return the waypoint at a time: targets linear between waypoints, flags from the last."""
    if time_s <= waypoints[0].time_s:
        return waypoints[0]
    for before, after in zip(waypoints, waypoints[1:]):
        if time_s <= after.time_s:
            alpha = (time_s - before.time_s) / (after.time_s - before.time_s)
            hand = before.hand_xyz_m
            if before.hand_xyz_m is not None and after.hand_xyz_m is not None:
                hand = tuple((1 - alpha) * np.asarray(before.hand_xyz_m)
                             + alpha * np.asarray(after.hand_xyz_m))
            return Waypoint(
                time_s, tuple((1 - alpha) * np.asarray(before.com_xy_m)
                              + alpha * np.asarray(after.com_xy_m)),
                hand, before.hand_contact,
                (1 - alpha) * before.hand_share + alpha * after.hand_share,
                (1 - alpha) * before.right_foot_lift_m + alpha * after.right_foot_lift_m)
    return replace(waypoints[-1], time_s=time_s)


class ForceDistribution:
    """
    Contact wrenches that balance gravity: least squares inside the cones (DAQP).

    Minimises the squared wrenches (weight-normalised) under static equilibrium, the cones,
    and a least normal force on the hand; without a solution (the CoM has left the region)
    returns the least-norm equilibrium wrenches, cones ignored.
    """

    def __init__(self):
        """Create the QP backend."""
        self._backend = DaqpBackend()

    def solve(self, contacts: Sequence[Contact], mass_kg: float, gravity_mps2: float,
              com_m: np.ndarray, least_normal_n: Dict[str, float]) -> Tuple[dict, bool]:
        """Return (name -> 6-D wrench in the contact frame [N, N m], balanced in the cones)."""
        model = build_equilibrium(contacts, mass_kg, gravity_mps2, com_m)
        size = model.wrench_count
        matrix = np.vstack([model.grasp, model.cone_matrix])
        lower = np.concatenate([model.equilibrium_rhs(), np.full(len(model.cone_bound),
                                                                 -INFINITY)])
        upper = np.concatenate([model.equilibrium_rhs(), model.cone_bound])
        equality = np.zeros(len(lower), dtype=bool)
        equality[:6] = True
        variable_lower = np.full(size, -INFINITY)
        for contact, part in zip(model.contacts, model.wrench_slices):
            variable_lower[part.start + 2] = least_normal_n.get(contact.name, 0.0) / \
                model.weight_n
        problem = QpProblem(np.eye(size), np.zeros(size), matrix, lower, upper, equality,
                            variable_lower, np.full(size, INFINITY))
        solution = self._backend.solve(problem)
        balanced = solution.status == Status.OPTIMAL
        stacked = solution.x if balanced else \
            least_norm_solution(model.grasp, model.equilibrium_rhs())
        return model.contact_wrenches(stacked), balanced


def true_contacts(scene: TalosScene, q: np.ndarray, waypoint: Waypoint) -> Tuple[Contact, ...]:
    """Return the contacts that touch at a waypoint, in ``contacts.names`` order."""
    names = ['left_foot'] + (['right_foot'] if waypoint.right_foot_lift_m <= 0.0 else []) + \
        (['left_hand'] if waypoint.hand_contact else [])
    return tuple(scene.contact(q, name) for name in names)


def generate_frames(scene: TalosScene, waypoints: Sequence[Waypoint], rate_hz: float,
                    progress: Optional[Callable[[float], None]] = None) -> List[Frame]:
    """
    Return the noise-free frames of a timeline at ``rate_hz``.

    :param scene: the robot.
    :param waypoints: the timeline (times increasing from 0).
    :param rate_hz: recording rate [Hz].
    :param progress: called with the fraction done.
    """
    duration = waypoints[-1].time_s
    ik = InverseKinematics(scene)
    key_times = np.arange(0.0, duration + 1.0 / IK_RATE_HZ, 1.0 / IK_RATE_HZ)
    keys = [ik.solve(interpolate_waypoints(waypoints, t)) for t in key_times]
    distribution = ForceDistribution()
    truth = RegionTracker(PolygonComputer(), GROUND_TRUTH_TOLERANCE_M)
    frames = []
    count = int(round(duration * rate_hz))
    for index in range(count):
        time_s = index / rate_hz
        key = min(int(time_s * IK_RATE_HZ), len(keys) - 2)
        alpha = time_s * IK_RATE_HZ - key
        q = pin.interpolate(scene.model, keys[key], keys[key + 1], alpha)
        waypoint = interpolate_waypoints(waypoints, time_s)
        contacts = true_contacts(scene, q, waypoint)
        com = scene.com_m(q)
        least = {'left_hand': waypoint.hand_share * scene.mass_kg * 9.81}
        wrenches, balanced = distribution.solve(contacts, scene.mass_kg, 9.81, com, least)
        truth.update(contacts, scene.mass_kg, 9.81)
        frames.append(Frame(time_s, q, contacts, wrenches, com,
                            signed_distance_m(truth.polygon, com[:2]), balanced))
        if progress is not None and index % 500 == 0:
            progress(index / count)
    return frames


def sensor_wrench(scene: TalosScene, q: np.ndarray, contact: Contact,
                  wrench: np.ndarray) -> np.ndarray:
    """Return a contact wrench as its force-torque sensor reads it: at and in the sensor frame."""
    pin.framesForwardKinematics(scene.model, scene.data, q)
    sensor = scene.data.oMf[scene.model.getFrameId(SENSORS[contact.name])]
    force_world = contact.rotation @ wrench[:3]
    torque_world = contact.rotation @ wrench[3:] + np.cross(
        np.asarray(contact.position_m) - sensor.translation, force_world)
    return np.concatenate([sensor.rotation.T @ force_world, sensor.rotation.T @ torque_world])


def default_timeline(scene: TalosScene) -> List[Waypoint]:
    """
    Return the bundled 20 s timeline.

    Double support (0-2 s); the CoM shifts left and forward (2-4.5 s); the left hand reaches a
    wall in front (4.5-8 s, at most at ``HAND_SPEED_MPS``) and touches it; the hand takes load
    (8-10 s); the robot leans on it,
    the CoM moving forward past the toes (10-15 s); the CoM is pushed on until it leaves the
    region (15-20 s).
    """
    com = scene.com_m(scene.q_reference)[:2]
    feet = [scene.contact(scene.q_reference, name) for name in ('left_foot', 'right_foot')]
    toes_x = max(foot.position_m[0] for foot in feet) + feet[0].half_length_m
    wall = (toes_x + 0.42, 0.25, 1.0)
    approach = (wall[0] - 0.08, wall[1], wall[2])
    shifted = (com[0] + 0.03, com[1] + 0.04)
    return [
        Waypoint(0.0, tuple(com)),
        Waypoint(2.0, tuple(com)),
        Waypoint(4.5, shifted),
        Waypoint(4.5, shifted, hand_xyz_m=approach),
        Waypoint(7.5, shifted, hand_xyz_m=approach),
        Waypoint(8.0, shifted, hand_xyz_m=wall, hand_contact=True),
        Waypoint(10.0, shifted, hand_xyz_m=wall, hand_contact=True, hand_share=0.08),
        Waypoint(15.0, (toes_x + 0.02, com[1] + 0.04), hand_xyz_m=wall, hand_contact=True,
                 hand_share=0.14),
        Waypoint(20.0, (toes_x + 0.28, com[1] + 0.04), hand_xyz_m=wall, hand_contact=True,
                 hand_share=0.16),
    ]


def single_support_timeline(scene: TalosScene) -> List[Waypoint]:
    """
    Return the analytic case: the right foot lifted, the CoM crossing the left sole's edge.

    The region of one flat rectangular foot is the foot's rectangle, so the true margin is
    the signed distance to it; the CoM moves outward across its outer edge at 3 s.
    """
    left = scene.contact(scene.q_reference, 'left_foot')
    centre = np.asarray(left.position_m[:2])
    edge_y = centre[1] + left.half_width_m
    return [
        Waypoint(0.0, tuple(centre + (0.0, -0.02))),
        Waypoint(1.0, tuple(centre), right_foot_lift_m=0.05),
        Waypoint(2.0, (centre[0], edge_y - 0.02), right_foot_lift_m=0.05),
        Waypoint(4.0, (centre[0], edge_y + 0.02), right_foot_lift_m=0.05),
    ]


TOPICS = {
    'robot_description': 'std_msgs/msg/String',
    'joint_states': 'sensor_msgs/msg/JointState',
    'base_pose': 'geometry_msgs/msg/PoseStamped',
    'left_ankle_ft': 'geometry_msgs/msg/WrenchStamped',
    'right_ankle_ft': 'geometry_msgs/msg/WrenchStamped',
    'left_wrist_ft': 'geometry_msgs/msg/WrenchStamped',
    'right_wrist_ft': 'geometry_msgs/msg/WrenchStamped',
}
START_TIME_NS = 1_765_000_000 * 10**9


def write_recording(path: Path, scene: TalosScene, frames: Sequence[Frame], seed: int,
                    storage: str = 'mcap') -> None:
    """
    Write frames as a rosbag2 recording, with sensor noise (deterministic for a seed).

    :param path: the bag folder to create (must not exist).
    :param scene: the robot.
    :param frames: the frames, from :func:`generate_frames`.
    :param seed: noise seed.
    :param storage: ``mcap`` (the Jazzy default of ``ros2 bag record``) or ``sqlite3``.
    """
    typestore = get_typestore(Stores.ROS2_JAZZY)
    factory = RosbagsFactory(typestore)
    rng = np.random.default_rng(seed)
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    sensor_topics = {'left_foot': 'left_ankle_ft', 'right_foot': 'right_ankle_ft',
                     'left_hand': 'left_wrist_ft', 'right_hand': 'right_wrist_ft'}
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        connections = {topic: writer.add_connection(
            '/' + topic, msgtype, typestore=typestore,   # full names, as ros2 bag records
            offered_qos_profiles=[offered_qos(topic == 'robot_description')])
            for topic, msgtype in TOPICS.items()}

        def write(topic: str, time_ns: int, message) -> None:
            writer.write(connections[topic], time_ns,
                         typestore.serialize_cdr(message, TOPICS[topic]))

        write('robot_description', START_TIME_NS,
              factory.make('std_msgs/msg/String', data=scene.urdf))
        joint_indices = [scene.joint_q(name) for name in scene.joint_names]
        for frame in frames:
            time_ns = START_TIME_NS + int(round(frame.time_s * 1e9))
            stamp = Stamp(time_ns // 10**9, time_ns % 10**9)
            position = frame.q[:3] + rng.normal(0.0, BASE_NOISE_M, 3)
            write('base_pose', time_ns, factory.make(
                'geometry_msgs/msg/PoseStamped', header=header(factory, stamp, 'world'),
                pose=pose(factory, position, frame.q[3:7])))
            contacts = {contact.name: contact for contact in frame.contacts}
            for name, topic in sensor_topics.items():
                reading = np.zeros(6)
                if name in contacts:
                    reading = sensor_wrench(scene, frame.q, contacts[name], frame.wrenches[name])
                reading += rng.normal(0.0, 1.0, 6) * np.r_[[FORCE_NOISE_N] * 3,
                                                           [TORQUE_NOISE_NM] * 3]
                write(topic, time_ns, factory.make(
                    'geometry_msgs/msg/WrenchStamped',
                    header=header(factory, stamp, SENSORS[name]),
                    wrench=factory.make(
                        'geometry_msgs/msg/Wrench',
                        force=factory.make('geometry_msgs/msg/Vector3', x=reading[0],
                                           y=reading[1], z=reading[2]),
                        torque=factory.make('geometry_msgs/msg/Vector3', x=reading[3],
                                            y=reading[4], z=reading[5]))))
            positions = frame.q[joint_indices] + rng.normal(0.0, JOINT_NOISE_RAD,
                                                            len(joint_indices))
            write('joint_states', time_ns, factory.make(
                'sensor_msgs/msg/JointState', header=header(factory, stamp, ''),
                name=list(scene.joint_names), position=factory.float_array(positions),
                velocity=factory.float_array([]), effort=factory.float_array([])))


TIMELINES = {'lean_on_wall': default_timeline, 'single_support': single_support_timeline}


def make_recording(path: Path, config: Path, timeline: str = 'lean_on_wall', seed: int = 1,
                   rate_hz: float = 500.0, storage: str = 'mcap') -> dict:
    """
    Generate and write a recording; return its ground truth.

    :param path: bag folder to create.
    :param config: the nodes' parameter file (contacts and sensors).
    :param timeline: ``lean_on_wall`` (the bundled 20 s) or ``single_support`` (analytic).
    :param seed: noise seed.
    :param rate_hz: recording rate [Hz].
    :param storage: ``mcap`` or ``sqlite3``.
    :return: ``time_s``, the true ``margin_m`` and CoM (``com_x_m``, ``com_y_m``) of every
        frame, and ``first_negative_s`` (None when the margin stays positive).
    """
    scene = TalosScene(config)
    frames = generate_frames(scene, TIMELINES[timeline](scene), rate_hz)
    with written_whole(path) as partial:   # interrupted, it leaves no bag that looks whole
        write_recording(partial, scene, frames, seed, storage)
    negative = [frame.time_s for frame in frames if frame.margin_m < 0.0]
    return {'timeline': timeline, 'seed': seed, 'rate_hz': rate_hz,
            'time_s': [frame.time_s for frame in frames],
            'margin_m': [frame.margin_m for frame in frames],
            'com_x_m': [float(frame.com_m[0]) for frame in frames],
            'com_y_m': [float(frame.com_m[1]) for frame in frames],
            'first_negative_s': negative[0] if negative else None}
