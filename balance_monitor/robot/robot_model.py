# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The robot's kinematic model (pinocchio): frame placements and centre of mass.

The model is built from a URDF string (what ``robot_description`` carries). With a floating
base, pinocchio's kinematics run with the base at the origin, when the joint positions change;
world placements and the CoM are those composed with the base pose (world from base). A new
base pose then costs no kinematics, and a rotation between two frames of the robot (a force
sensor's and a contact's) is read in the base frame, where it does not depend on the base, or
from the URDF alone when both frames ride on one joint.
A URDF mimic joint (a gripper's or a hand's fingers) follows the joint it mimics, as
robot_state_publisher moves it, unless a joint state names it.
"""

from dataclasses import dataclass
import math
from typing import Dict, Optional, Sequence, Tuple
from xml.etree import ElementTree

from balance_monitor.core.contact import rotation_from_quaternion
from balance_monitor.core.errors import BalanceMonitorError
import numpy as np
import pinocchio as pin

QUATERNION_NORM_TOLERANCE = 1e-3
# pinocchio's position limit where there is none (the free flyer's): the largest double.
_NO_LIMIT = np.finfo(float).max


def quaternion_xyzw(rotation: np.ndarray) -> Tuple[float, float, float, float]:
    """
    Return the unit quaternion (x y z w) of a rotation matrix.

    Eigen's method (what ``pinocchio.Quaternion`` does, so the signs are the same): from the
    trace when it is positive (then w > 0), else from the largest diagonal entry. In plain
    floats: the estimator converts every contact frame, every frame.
    """
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = np.asarray(rotation, dtype=float).tolist()
    trace = xx + yy + zz
    if trace > 0.0:
        root = math.sqrt(trace + 1.0)
        scale = 0.5 / root
        quaternion = ((zy - yz) * scale, (xz - zx) * scale, (yx - xy) * scale, 0.5 * root)
    elif xx >= yy and xx >= zz:
        root = math.sqrt(xx - yy - zz + 1.0)
        scale = 0.5 / root
        quaternion = (0.5 * root, (xy + yx) * scale, (zx + xz) * scale, (zy - yz) * scale)
    elif yy >= zz:
        root = math.sqrt(yy - zz - xx + 1.0)
        scale = 0.5 / root
        quaternion = ((xy + yx) * scale, 0.5 * root, (yz + zy) * scale, (xz - zx) * scale)
    else:
        root = math.sqrt(zz - xx - yy + 1.0)
        scale = 0.5 / root
        quaternion = ((zx + xz) * scale, (yz + zy) * scale, 0.5 * root, (yx - xy) * scale)
    norm = math.sqrt(sum(value * value for value in quaternion))
    return tuple(value / norm for value in quaternion)


class RobotModelError(BalanceMonitorError, ValueError):
    """The URDF or an input to the model is invalid; the message says what and where."""


@dataclass(frozen=True)
class FramePlacement:
    """
    A frame's pose in the world frame (or in the base frame: :meth:`RobotModel.placement_in_base`).

    :ivar position_m: origin [m].
    :ivar rotation: 3x3 rotation, world (or base) from frame.
    """

    position_m: np.ndarray
    rotation: np.ndarray


# The namespace of xacro's elements (<xacro:macro>, <xacro:property> ...).
_XACRO_NAMESPACE = '{http://www.ros.org/wiki/xacro}'


def urdf_root(urdf_xml: str) -> ElementTree.Element:
    """
    Return a URDF document's <robot> element, once it is known to be a URDF.

    urdfdom says only "The XML stream does not contain a valid URDF model." of what is not
    one: a xacro file, an SRDF, another XML document. Here each is named.

    :raises RobotModelError: not XML (where), a xacro file, or no <robot> with <link>s.
    """
    try:
        root = ElementTree.fromstring(urdf_xml)
    except ElementTree.ParseError as error:
        raise RobotModelError(f'the URDF does not parse: {error}') from None
    if any(element.tag.startswith(_XACRO_NAMESPACE) for element in root.iter()):
        raise RobotModelError('the URDF is a xacro file: expand it first (xacro FILE > '
                              'robot.urdf), as a robot_state_publisher launch file does')
    if root.tag != 'robot':
        raise RobotModelError(f'the URDF is not one: its root element is <{root.tag}>, not '
                              '<robot>')
    if root.find('link') is None:
        what = ' (an SRDF? it names groups of the URDF)' if root.find('group') is not None \
            or root.find('disable_collisions') is not None else ''
        raise RobotModelError(f'the URDF has no <link>{what}')
    return root


def mimic_joints(root: ElementTree.Element) -> Dict[str, Tuple[str, float, float]]:
    """
    Return a URDF's mimic joints: name -> (the joint it follows, multiplier, offset).

    Its position is ``multiplier * position of the followed joint + offset`` [rad or m].

    :param root: the URDF's <robot> element (see :func:`urdf_root`).
    :raises RobotModelError: a multiplier or offset that is not a number.
    """
    mimics = {}
    for joint in root.iter('joint'):
        mimic = joint.find('mimic')
        if mimic is None or not mimic.get('joint'):
            continue
        try:
            mimics[joint.get('name')] = (mimic.get('joint'),
                                         float(mimic.get('multiplier', 1.0)),
                                         float(mimic.get('offset', 0.0)))
        except ValueError:
            raise RobotModelError(f"the URDF's mimic of joint {joint.get('name')!r} has a "
                                  'multiplier or offset that is not a number') from None
    return mimics


class RobotModel:
    """
    A URDF model with its current configuration.

    :param urdf_xml: the URDF document.
    :param fixed_base: True when the root link is the world frame (no floating base).
    :param ignore_unknown_joints: joint names the model lacks are skipped (a robot that
        publishes joints its URDF leaves out); False: they make a joint state an error.
    :ivar root_link: the URDF's root link: the base (the world frame with a fixed base).
    :ivar never_set_joints: the joints no joint state has named yet (mimic joints aside), in
        model order: they sit at their zero position, which is not where the robot has them.
    """

    def __init__(self, urdf_xml: str, fixed_base: bool = False,
                 ignore_unknown_joints: bool = False):
        """Parse the URDF; raise :class:`RobotModelError` with pinocchio's reason if it fails."""
        if not isinstance(urdf_xml, str) or not urdf_xml.strip():
            raise RobotModelError('the URDF is empty')
        # XML first: its error says where (line, column), where urdfdom's goes to stderr.
        mimics = mimic_joints(urdf_root(urdf_xml))
        try:
            if fixed_base:
                self._model = pin.buildModelFromXML(urdf_xml)
            else:
                self._model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as error:
            first_line = str(error).strip().splitlines()[0] if str(error).strip() else 'error'
            raise RobotModelError(f'the URDF does not parse: {first_line}') from None
        self.fixed_base = fixed_base
        self.ignore_unknown_joints = ignore_unknown_joints
        self.root_link = next(frame.name for frame in self._model.frames
                              if frame.type == pin.FrameType.BODY)
        # Frames fixed in the world (pinocchio's `universe`): with a floating base they stay
        # where they are while the base pose moves the robot, world from frame.
        self._world_frames: Dict[str, FramePlacement] = {} if fixed_base else {
            frame.name: FramePlacement(frame.placement.translation.copy(),
                                       frame.placement.rotation.copy())
            for frame in self._model.frames if frame.parentJoint == 0}
        self._data = self._model.createData()
        self._q = pin.neutral(self._model)
        # Joints with one degree of freedom, by name: where their coordinate lies in q. A
        # continuous joint (URDF "continuous", pinocchio's unbounded revolute) has two there,
        # cos and sin of its angle.
        self._joint_index: Dict[str, int] = {}
        self._continuous_index: Dict[str, int] = {}
        for joint_id in range(1, self._model.njoints):
            joint = self._model.joints[joint_id]
            if joint.nv == 1:
                index = self._joint_index if joint.nq == 1 else self._continuous_index
                index[self._model.names[joint_id]] = joint.idx_q
        self._joint_names = [name for name in self._model.names
                             if name in self._joint_index or name in self._continuous_index]
        # Mimic joints between one-coordinate joints (a fixed "mimic" joint moves nothing).
        self._mimics = {name: rule for name, rule in mimics.items()
                        if name in self._joint_index and rule[0] in self._joint_index}
        self.never_set_joints: Tuple[str, ...] = tuple(
            name for name in self._joint_names if name not in self._mimics)
        # For the joint names of the last joint state: which of its positions go where in q.
        self._indexed_names: tuple = ()
        self._q_indices = np.zeros(0, dtype=int)
        self._rows: object = slice(None)
        self._continuous_rows = self._continuous_q_indices = np.zeros(0, dtype=int)
        # The mimic joints the last joint state left to their rule: q[mimic] = m q[followed] + c.
        self._mimic_q = self._followed_q = np.zeros(0, dtype=int)
        self._mimic_multipliers = self._mimic_offsets = np.zeros(0)
        self.mass_kg = float(sum(inertia.mass for inertia in self._model.inertias))
        # World from base; the kinematics run with the base at the origin (see the module).
        self._base_position_m = np.zeros(3)
        self._base_rotation = np.eye(3)
        self._kinematics_stale = True
        self._base_placements: Dict[str, FramePlacement] = {}
        self._placements: Dict[str, FramePlacement] = {}
        self._frame_ids: Dict[str, int] = {}

    @property
    def joint_names(self) -> Sequence[str]:
        """
        Return the names of the one-degree-of-freedom joints (continuous too), model order.

        Mimic joints are among them: a joint state may name them, or leave them to follow.
        """
        return list(self._joint_names)

    def position_limits(self, joint: str) -> Tuple[float, float, str]:
        """
        Return a joint's position limits from the URDF and their unit, ``rad`` or ``m``.

        A continuous joint's are infinite; so are those of a joint whose URDF gives none.

        :raises RobotModelError: not one of :attr:`joint_names`.
        """
        if joint in self._continuous_index:
            return -math.inf, math.inf, 'rad'
        index = self._joint_index.get(joint)
        if index is None:
            raise RobotModelError(f'unknown joint name: {joint}')
        joint_model = self._model.joints[self._model.getJointId(joint)]
        # pinocchio's joint models: JointModelRX … RevoluteUnaligned, JointModelPX … Prismatic….
        unit = 'm' if joint_model.shortname().startswith('JointModelP') else 'rad'
        lower = float(self._model.lowerPositionLimit[index])
        upper = float(self._model.upperPositionLimit[index])
        return (-math.inf if lower <= -_NO_LIMIT else lower,
                math.inf if upper >= _NO_LIMIT else upper, unit)

    def has_frame(self, frame: str) -> bool:
        """Whether the model has a frame (link, joint or sensor) of this name."""
        return frame in self._frame_ids or bool(self._model.existFrame(frame))

    def set_joint_positions(self, names: Sequence[str], positions_rad) -> None:
        """
        Set joint positions by name; joints not named keep their value.

        A mimic joint not named follows the joint it mimics.

        :param names: joint names (continuous joints included: their angle, unwrapped or not).
        :param positions_rad: positions [rad or m], same length as ``names``.
        :raises RobotModelError: no name, unequal lengths, NaN/Inf (but in a joint skipped as
            unknown), a repeated joint name or (unless ``ignore_unknown_joints``) an unknown
            one; nothing is changed then.
        """
        if not len(names):
            raise RobotModelError('no joint named')
        positions = np.asarray(positions_rad, dtype=float)
        if len(names) != len(positions):
            raise RobotModelError(f'{len(names)} joint names but {len(positions)} positions')
        finite = np.isfinite(positions)
        if not finite.all():
            # A joint the model skips may hold anything (a driver's NaN for a gripper the
            # reduced URDF lacks): it would reject every joint state.
            bad = [name for name, ok in zip(names, finite.tolist()) if not ok and (
                not self.ignore_unknown_joints or name in self._joint_index
                or name in self._continuous_index)]
            if bad:
                raise RobotModelError(f'joint positions contain NaN or Inf: {", ".join(bad)}')
        names = tuple(names)
        if names != self._indexed_names:   # joint_states name the same joints every time
            self._index_joints(names)
        self._q[self._q_indices] = positions[self._rows]
        if len(self._continuous_rows):
            angles = positions[self._continuous_rows]
            self._q[self._continuous_q_indices] = np.cos(angles)
            self._q[self._continuous_q_indices + 1] = np.sin(angles)
        if len(self._mimic_q):
            self._q[self._mimic_q] = self._mimic_multipliers * self._q[self._followed_q] + \
                self._mimic_offsets
        self._kinematics_stale = True

    def _index_joints(self, names: tuple) -> None:
        unknown = [name for name in names
                   if name not in self._joint_index and name not in self._continuous_index]
        if unknown and not self.ignore_unknown_joints:
            raise RobotModelError(f'unknown joint names: {", ".join(unknown)}')
        if len(set(names)) != len(names):
            repeated = sorted({name for name in names if names.count(name) > 1})
            raise RobotModelError(f'joint names repeat: {", ".join(repeated)}')
        rows = [row for row, name in enumerate(names) if name in self._joint_index]
        continuous = [row for row, name in enumerate(names) if name in self._continuous_index]
        self._indexed_names = names
        self._q_indices = np.array([self._joint_index[names[row]] for row in rows], dtype=int)
        self._rows = np.array(rows, dtype=int) if continuous or unknown else slice(None)
        self._continuous_rows = np.array(continuous, dtype=int)
        self._continuous_q_indices = np.array(
            [self._continuous_index[names[row]] for row in continuous], dtype=int)
        following = [name for name in self._mimics if name not in names]
        self._mimic_q = np.array([self._joint_index[name] for name in following], dtype=int)
        self._followed_q = np.array([self._joint_index[self._mimics[name][0]]
                                     for name in following], dtype=int)
        self._mimic_multipliers = np.array([self._mimics[name][1] for name in following])
        self._mimic_offsets = np.array([self._mimics[name][2] for name in following])
        if self.never_set_joints:
            named = set(names)
            self.never_set_joints = tuple(name for name in self.never_set_joints
                                          if name not in named)

    def set_base_pose(self, position_m, orientation_xyzw) -> None:
        """
        Set the floating base's pose in the world frame.

        :param position_m: base origin [m].
        :param orientation_xyzw: unit quaternion, world from base, x y z w.
        :raises RobotModelError: fixed-base model, NaN/Inf or a quaternion that is not unit.
        """
        if self.fixed_base:
            raise RobotModelError('the model has a fixed base: it takes no base pose')
        pose = [*np.asarray(position_m, dtype=float).ravel().tolist(),
                *np.asarray(orientation_xyzw, dtype=float).ravel().tolist()]
        if len(pose) != 7 or not all(map(math.isfinite, pose)):
            raise RobotModelError(f'base pose must be 7 finite numbers, got {pose}')
        norm = math.sqrt(sum(value * value for value in pose[3:]))
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise RobotModelError(f'base orientation quaternion has norm {norm:.6g}, '
                                  'expected a unit quaternion')
        self._base_position_m = np.array(pose[:3])
        self._base_rotation = rotation_from_quaternion([value / norm for value in pose[3:]])
        self._placements.clear()

    def _update(self) -> None:
        if self._kinematics_stale:
            # The CoM's pass computes the joint placements too (forwardKinematics would
            # repeat it).
            pin.centerOfMass(self._model, self._data, self._q, False)
            self._base_placements.clear()
            self._placements.clear()
            self._kinematics_stale = False

    def placement_in_base(self, frame: str) -> FramePlacement:
        """
        Return a frame's pose in the base frame (the world frame with a fixed base).

        It depends on the joint positions only: a new base pose leaves it as it is, but for a
        frame fixed in the world (pinocchio's ``universe``), which the base pose moves.

        :raises RobotModelError: unknown frame.
        """
        in_world = self._world_frames.get(frame)
        if in_world is not None:   # base from world, then world from frame
            to_base = self._base_rotation.T
            return FramePlacement(to_base @ (in_world.position_m - self._base_position_m),
                                  to_base @ in_world.rotation)
        self._update()
        cached = self._base_placements.get(frame)
        if cached is None:
            frame_id = self._frame_ids.get(frame)
            if frame_id is None:
                if not self._model.existFrame(frame):
                    raise RobotModelError(f'unknown frame {frame!r}')
                frame_id = self._frame_ids[frame] = self._model.getFrameId(frame)
            placement = pin.updateFramePlacement(self._model, self._data, frame_id)
            cached = self._base_placements[frame] = FramePlacement(
                placement.translation.copy(), placement.rotation.copy())
        return cached

    def rigid_rotation(self, frame: str, other: str) -> Optional[np.ndarray]:
        """
        Return ``other``'s rotation in ``frame`` when both ride on one joint, else None.

        Frames on one joint (a force sensor and the sole under it) keep their relative pose
        whatever the configuration: the rotation is read from the URDF once, not from the
        kinematics.

        :raises RobotModelError: unknown frame.
        """
        frames = []
        for name in (frame, other):
            if not self.has_frame(name):
                raise RobotModelError(f'unknown frame {name!r}')
            frames.append(self._model.frames[self._model.getFrameId(name)])
        if frames[0].parentJoint != frames[1].parentJoint:
            return None
        return frames[0].placement.rotation.T @ frames[1].placement.rotation

    def frame_placement(self, frame: str) -> FramePlacement:
        """
        Return a frame's pose in the world frame for the current configuration.

        :raises RobotModelError: unknown frame.
        """
        in_world = self._world_frames.get(frame)
        if in_world is not None:
            return in_world
        self._update()
        cached = self._placements.get(frame)
        if cached is None:
            relative = self.placement_in_base(frame)
            cached = self._placements[frame] = relative if self.fixed_base else FramePlacement(
                self._base_rotation @ relative.position_m + self._base_position_m,
                self._base_rotation @ relative.rotation)
        return cached

    def com_m(self) -> np.ndarray:
        """Return the centre of mass in the world frame [m]."""
        self._update()
        com_in_base = self._data.com[0]
        if self.fixed_base:
            return com_in_base.copy()
        return self._base_rotation @ com_in_base + self._base_position_m
