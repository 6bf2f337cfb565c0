# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The simulated robot: one URDF built twice, as a pinocchio model and as a MuJoCo model.

MuJoCo's URDF importer, left to itself, fuses the links of fixed joints (``fusestatic``),
welds the root link to the world (no free joint), computes inertias from the meshes
(``inertiafromgeom``) and collides every mesh; and the ``package://`` mesh paths of
example-robot-data do not resolve. Here the URDF is stripped of every ``<visual>``,
``<collision>`` and ``<gazebo>`` element, told ``fusestatic="false"`` and
``inertiafromgeom="false"`` (the URDF's inertials are kept as written), and the root body is
given a free joint with :class:`mujoco.MjSpec`. The result has pinocchio's bodies, masses and
inertias one for one: same total mass and CoM (checked by the tests to 0.1 % and 1 mm).

The only collision geometry is added afterwards: one box per contact candidate of the
monitor's configuration, the configured rectangle (``2 half_length x 2 half_width``) at the
contact frame, its face on the frame's xy plane and the body on the frame's +z side (the
frame's z axis is the surface normal into the robot). Robot geoms collide with the
environment only (``contype=1, conaffinity=0``; environment ``contype=0, conaffinity=1``), and
take the environment's friction (``priority``).
"""

from dataclasses import dataclass
import math
import re
from typing import Dict, List, Sequence, Tuple

from balance_monitor.robot.candidates import ContactCandidate
import mujoco
import numpy as np
import pinocchio as pin

# Half thickness of a contact box [m]: thin, so that its lateral faces never touch a surface.
CONTACT_HALF_THICKNESS_M = 0.005
# Rotor inertia added to every actuated joint [kg m^2] (Talos' reflected inertias are of this
# order); it also keeps stiff position servos stable at a 1 ms step.
ARMATURE_KG_M2 = 0.05
# Position servo gains by joint name prefix: stiffness [N m / rad], damping [N m s / rad].
SERVO_GAINS = (
    ('leg_', 4000.0, 60.0),
    ('torso_', 4000.0, 60.0),
    ('arm_', 1000.0, 20.0),
    ('head_', 100.0, 4.0),
    ('gripper_', 100.0, 4.0),
)
# The root link's free joint in the MuJoCo model.
FREE_JOINT = 'root_joint'
# Contact parameters of robot-environment contacts, set on the environment geoms (which have
# the priority). solref (time constant 5 ms, critically damped): 5 time steps at 1 ms, stiff
# enough that Talos sinks ~1 mm, soft enough to stay stable; solimp: impedance 0.95..0.99
# reached within 1 mm of penetration.
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class SurfaceGeometry:
    """
    A static geom of the environment.

    :ivar name: its name.
    :ivar shape: ``plane`` or ``box``; the contact face is the +z face (a plane's surface).
    :ivar position_m: centre, world frame [m] (a box's +z face is ``size[2]`` above it).
    :ivar rpy_rad: orientation, world frame, roll pitch yaw [rad].
    :ivar size_m: half sizes x y z [m] (a plane's z is ignored).
    :ivar friction: Coulomb friction coefficient.
    """

    name: str
    shape: str
    position_m: Tuple[float, float, float]
    rpy_rad: Tuple[float, float, float]
    size_m: Tuple[float, float, float]
    friction: float


def rotation_rpy(rpy_rad) -> np.ndarray:
    """
    Return R = Rz(yaw) Ry(pitch) Rx(roll) (URDF convention) of roll pitch yaw [rad].

    Pinocchio's, as the controller's model: the estimator's closed form differs from it in the
    last bit, and the simulated instant of a fall (slope_wall's foot slips and tips within a
    few ms) moves with such bits.
    """
    return pin.rpy.rpyToMatrix(*[float(value) for value in rpy_rad])


def quaternion_wxyz(rotation: np.ndarray) -> np.ndarray:
    """Return the MuJoCo quaternion (w x y z) of a rotation matrix."""
    quaternion = np.zeros(4)
    mujoco.mju_mat2Quat(quaternion, np.ascontiguousarray(rotation).reshape(9))
    return quaternion


def mujoco_ready_urdf(urdf_xml: str) -> str:
    """
    Return the URDF without visual, collision and gazebo elements, with MuJoCo's options.

    :param urdf_xml: the URDF text.
    """
    stripped = re.sub(r'<(visual|collision|gazebo)\b.*?</\1>', '', urdf_xml, flags=re.S)
    stripped = re.sub(r'<(visual|collision|gazebo)\b[^>]*/>', '', stripped)
    options = ('<mujoco><compiler discardvisual="true" fusestatic="false" '
               'inertiafromgeom="false" angle="radian"/></mujoco>')
    return stripped.replace('</robot>', options + '</robot>', 1)


def servo_gains(joint: str) -> Tuple[float, float]:
    """Return a joint's position-servo stiffness [N m/rad] and damping [N m s/rad]."""
    for prefix, stiffness, damping in SERVO_GAINS:
        if joint.startswith(prefix):
            return stiffness, damping
    return SERVO_GAINS[-1][1:]


def build_mujoco_spec(urdf_xml: str, contacts: Sequence[ContactCandidate],
                      surfaces: Sequence[SurfaceGeometry], timestep_s: float) -> mujoco.MjSpec:
    """
    Return the MuJoCo specification of the robot, its contact boxes and the environment.

    Every hinge joint gets a position actuator (gains :data:`SERVO_GAINS`, force limited to
    the URDF's effort) and armature; each contact candidate a box geom (``contact_<name>``)
    and a site at its contact frame (``contact_<name>``); each environment surface a static
    geom. Physics: elliptic friction cones (Coulomb), ``implicitfast`` integration.

    :param urdf_xml: the robot's URDF.
    :param contacts: the contact candidates.
    :param surfaces: the environment.
    :param timestep_s: physics step [s].
    """
    spec = mujoco.MjSpec.from_string(mujoco_ready_urdf(urdf_xml))
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    roots = list(spec.worldbody.bodies)
    if len(roots) != 1:
        raise ValueError(f'the URDF has {len(roots)} root links, expected 1')
    roots[0].add_freejoint().name = FREE_JOINT
    spec.option.timestep = timestep_s
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.impratio = 10.0      # stiffer friction than normal: no creep under static load
    spec.option.iterations = 50
    for joint in list(spec.joints):
        if joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        joint.armature = ARMATURE_KG_M2
        stiffness, damping = servo_gains(joint.name)
        actuator = spec.add_actuator()
        actuator.name = joint.name
        actuator.target = joint.name
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_position(kp=stiffness, kv=damping)
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        effort = float(joint.actfrcrange[1]) if joint.actfrclimited else 0.0
        if effort > 0.0:
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-effort, effort]
    for contact in contacts:
        body = spec.body(contact.frame)
        if body is None:
            raise ValueError(f'contact {contact.name}: frame {contact.frame!r} is not a link')
        rotation = rotation_rpy(contact.offset_rpy_rad)
        offset = np.asarray(contact.offset_xyz_m, dtype=float)
        geom = body.add_geom()
        geom.name = f'contact_{contact.name}'
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [contact.half_length_m, contact.half_width_m, CONTACT_HALF_THICKNESS_M]
        geom.pos = offset + rotation[:, 2] * CONTACT_HALF_THICKNESS_M
        geom.quat = quaternion_wxyz(rotation)
        geom.contype, geom.conaffinity, geom.condim = 1, 0, 3
        geom.mass = 0.0
        geom.rgba = [0.9, 0.4, 0.1, 1.0]
        site = body.add_site()
        site.name = f'contact_{contact.name}'
        site.pos = offset
        site.quat = quaternion_wxyz(rotation)
    for surface in surfaces:
        geom = spec.worldbody.add_geom()
        geom.name = surface.name
        geom.type = mujoco.mjtGeom.mjGEOM_PLANE if surface.shape == 'plane' else \
            mujoco.mjtGeom.mjGEOM_BOX
        geom.size = list(surface.size_m)
        geom.pos = list(surface.position_m)
        geom.quat = quaternion_wxyz(rotation_rpy(surface.rpy_rad))
        geom.contype, geom.conaffinity, geom.condim = 0, 1, 3
        geom.priority = 1
        geom.friction = [surface.friction, 0.0, 0.0]
        geom.solref = list(CONTACT_SOLREF)
        geom.solimp = list(CONTACT_SOLIMP)
        geom.rgba = [0.6, 0.6, 0.65, 1.0]
    return spec


def surface_frame(surface: SurfaceGeometry) -> Tuple[np.ndarray, np.ndarray]:
    """Return a surface's contact face: a point on it [m] and its rotation (z: the normal)."""
    rotation = rotation_rpy(surface.rpy_rad)
    point = np.asarray(surface.position_m, dtype=float)
    if surface.shape == 'box':
        point = point + rotation[:, 2] * surface.size_m[2]
    return point, rotation


class PinocchioRobot:
    """
    The pinocchio model (free flyer) of the URDF, with one frame per contact candidate.

    Configurations are pinocchio's: ``q = [base position (world) [m], base quaternion x y z w,
    joints [rad]]``, velocities ``[base linear, base angular (base frame), joints]``.

    :param urdf_xml: the URDF.
    :param contacts: the candidates; frame ``contact_<name>`` is added for each.
    """

    def __init__(self, urdf_xml: str, contacts: Sequence[ContactCandidate]):
        """Build the model and the contact frames."""
        self.model = pin.buildModelFromXML(urdf_xml, pin.JointModelFreeFlyer())
        for contact in contacts:
            parent = self.model.getFrameId(contact.frame)
            if parent >= self.model.nframes:
                raise ValueError(f'contact {contact.name}: frame {contact.frame!r} is not in '
                                 'the URDF')
            frame = self.model.frames[parent]
            offset = pin.SE3(rotation_rpy(contact.offset_rpy_rad),
                             np.asarray(contact.offset_xyz_m, dtype=float))
            self.model.addFrame(pin.Frame(f'contact_{contact.name}', frame.parentJoint, parent,
                                          frame.placement * offset, pin.FrameType.OP_FRAME))
        self.data = self.model.createData()
        self.mass_kg = float(sum(inertia.mass for inertia in self.model.inertias))
        # Actuated joints: every joint but the free flyer, by name, and their q / v indices.
        self.joint_names: List[str] = list(self.model.names)[2:]
        self.q_index: Dict[str, int] = {
            name: self.model.joints[self.model.getJointId(name)].idx_q
            for name in self.joint_names}
        self.v_index: Dict[str, int] = {
            name: self.model.joints[self.model.getJointId(name)].idx_v
            for name in self.joint_names}

    def frame_id(self, name: str) -> int:
        """Return a frame's index."""
        return self.model.getFrameId(name)

    def com_m(self, q: np.ndarray) -> np.ndarray:
        """Return the CoM of a configuration, world frame [m]."""
        return pin.centerOfMass(self.model, self.data, q).copy()


def rotation_angle_rad(first: np.ndarray, second: np.ndarray) -> float:
    """Return the angle of the rotation between two orientations (3x3) [rad]."""
    cosine = (np.trace(first.T @ second) - 1.0) / 2.0
    return math.acos(min(1.0, max(-1.0, cosine)))
