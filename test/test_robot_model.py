# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Contact frames and CoM from the robot model, against pinocchio's own placements."""

import dataclasses
import math
import re
from xml.etree import ElementTree

from balance_monitor.robot.candidates import ALWAYS, ContactCandidate, FORCE
from balance_monitor.robot.contact_estimator import ContactEstimator, EstimatorInputError
from balance_monitor.robot.robot_model import quaternion_xyzw, RobotModel, RobotModelError
from balance_monitor.robot.robots import robots_directory, TALOS_URDF, talos_urdf
import numpy as np
import pinocchio as pin
import pytest


def test_quaternions_are_pinocchios_in_every_branch():
    rng = np.random.default_rng(3)
    rotations = [pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
                 for _ in range(2000)]
    # Half turns: a trace of -1, where each of the three diagonal branches is taken.
    rotations += [np.diag(signs) for signs in ([1.0, -1.0, -1.0], [-1.0, 1.0, -1.0],
                                               [-1.0, -1.0, 1.0], [1.0, 1.0, 1.0])]
    for rotation in rotations:
        expected = pin.Quaternion(rotation).normalized().coeffs()
        assert np.allclose(quaternion_xyzw(rotation), expected, atol=1e-15, rtol=0.0)


def candidate(name: str, offset_xyz_m, offset_rpy_rad, activation: str = ALWAYS):
    return ContactCandidate(name, 'left_sole_link', offset_xyz_m, offset_rpy_rad, 0.6, 0.1,
                            0.05, 1000.0, activation, 'left_ankle_ft', 50.0, 20.0, 0.0)


@pytest.mark.parametrize('offset_xyz_m, offset_rpy_rad', [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    ((0.03, -0.01, 0.002), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.1, -0.2, 0.3)),
    ((0.03, -0.01, 0.002), (0.1, -0.2, 0.3)),
])
def test_a_contact_frame_is_the_model_frame_times_its_offset(offset_xyz_m, offset_rpy_rad):
    model = RobotModel(talos_urdf())
    estimator = ContactEstimator(model, [candidate('foot', offset_xyz_m, offset_rpy_rad)], 1.0)
    rng = np.random.default_rng(4)
    names = model.joint_names
    positions = rng.uniform(-0.3, 0.3, size=len(names))
    estimator.set_joint_state(names, positions)
    estimator.set_base_pose((0.2, -0.1, 1.0), (0.1, 0.0, 0.2, 0.97467943), 0.0)
    estimate = estimator.estimate(0.0)
    contact, = estimate.contacts

    reference = pin.buildModelFromXML(talos_urdf(), pin.JointModelFreeFlyer())
    data = reference.createData()
    q = pin.neutral(reference)
    q[:7] = [0.2, -0.1, 1.0, *(np.array([0.1, 0.0, 0.2, 0.97467943]) /
                               np.linalg.norm([0.1, 0.0, 0.2, 0.97467943]))]
    for name, value in zip(names, positions):
        q[reference.joints[reference.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(reference, data, q)
    frame = data.oMf[reference.getFrameId('left_sole_link')]
    expected = frame * pin.SE3(pin.rpy.rpyToMatrix(*offset_rpy_rad), np.array(offset_xyz_m))
    assert np.allclose(contact.position_m, expected.translation, atol=1e-12)
    assert np.allclose(contact.rotation, expected.rotation, atol=1e-12)
    assert np.allclose(estimate.com_m, pin.centerOfMass(reference, data, q), atol=1e-12)


def test_the_normal_force_is_taken_along_the_offset_contact_normal():
    model = RobotModel(talos_urdf())
    tilted = candidate('foot', (0.0, 0.0, 0.0), (np.pi / 2, 0.0, 0.0), FORCE)
    estimator = ContactEstimator(model, [tilted], 1.0)
    estimator.set_joint_state(model.joint_names, np.zeros(len(model.joint_names)))
    estimator.set_base_pose((1.0, 2.0, 0.5), (0.38268343, 0.0, 0.0, 0.92387953), 0.0)
    # Rolled by 90 degrees, the contact's normal is the sole's -y: 60 N along -y switch it on,
    # 60 N along the sole's own normal (z) does not, wherever the base is.
    assert not estimator.add_wrench('foot', 'left_sole_link', (0.0, 0.0, 60.0), 0.0)
    assert estimator.add_wrench('foot', 'left_sole_link', (0.0, -60.0, 0.0), 0.1)
    assert estimator.is_active('foot')


def _world_rotations(model: RobotModel, positions: np.ndarray, frames) -> dict:
    """Return frames' world rotations by pinocchio's own kinematics, the base at the origin."""
    reference = pin.buildModelFromXML(talos_urdf(), pin.JointModelFreeFlyer())
    data = reference.createData()
    q = pin.neutral(reference)
    for name, value in zip(model.joint_names, positions):
        q[reference.joints[reference.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(reference, data, q)
    return {frame: data.oMf[reference.getFrameId(frame)].rotation for frame in frames}


def test_frames_on_one_joint_have_the_rotation_the_kinematics_give_them_and_others_none():
    model = RobotModel(talos_urdf())
    positions = np.random.default_rng(8).uniform(-0.5, 0.5, size=len(model.joint_names))
    model.set_joint_positions(model.joint_names, positions)
    rotations = _world_rotations(model, positions, ('leg_left_6_link', 'left_sole_link',
                                                    'wrist_left_ft_link',
                                                    'gripper_left_base_link'))
    for sensor, contact in (('leg_left_6_link', 'left_sole_link'),
                            ('wrist_left_ft_link', 'gripper_left_base_link')):
        np.testing.assert_allclose(model.rigid_rotation(sensor, contact),
                                   rotations[sensor].T @ rotations[contact], atol=1e-12)
    assert model.rigid_rotation('leg_left_5_link', 'left_sole_link') is None
    assert model.rigid_rotation('universe', 'left_sole_link') is None
    with pytest.raises(RobotModelError, match="unknown frame 'left_sole'"):
        model.rigid_rotation('leg_left_6_link', 'left_sole')


@pytest.mark.parametrize('sensor_frame', ['leg_left_6_link', 'left_sole_link', 'leg_left_5_link',
                                          'torso_2_link'])
def test_the_normal_force_is_the_readings_component_along_the_normal_in_any_sensor_frame(
        sensor_frame):
    # A sensor on the sole's joint reads the normal from the URDF once, one elsewhere from the
    # kinematics each time: both are the component of the world force along the normal.
    model = RobotModel(talos_urdf())
    offset_rpy_rad = (0.2, -0.3, 0.1)
    estimator = ContactEstimator(model, [candidate('foot', (0.0, 0.0, 0.0), offset_rpy_rad,
                                                   FORCE)], 1.0)
    rng = np.random.default_rng(9)
    for step in range(3):
        positions = rng.uniform(-0.5, 0.5, size=len(model.joint_names))
        estimator.set_joint_state(model.joint_names, positions)
        estimator.set_base_pose(rng.uniform(-1.0, 1.0, size=3),
                                pin.Quaternion(pin.utils.rpyToMatrix(
                                    *rng.uniform(-0.5, 0.5, size=3))).coeffs(), 0.0)
        rotations = _world_rotations(model, positions, (sensor_frame, 'left_sole_link'))
        normal = (rotations['left_sole_link'] @ pin.rpy.rpyToMatrix(*offset_rpy_rad))[:, 2]
        force = rng.normal(scale=100.0, size=3)
        estimator.add_wrench('foot', sensor_frame, force, float(step))
        assert estimator.normal_forces_n['foot'] == pytest.approx(
            normal @ (rotations[sensor_frame] @ force), abs=1e-9)


def test_new_offsets_turn_the_normal_a_sensor_reads_along():
    model = RobotModel(talos_urdf())
    estimator = ContactEstimator(model, [candidate('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                                   FORCE)], 1.0)
    estimator.set_joint_state(model.joint_names, np.zeros(len(model.joint_names)))
    estimator.add_wrench('foot', 'left_sole_link', (0.0, -60.0, 0.0), 0.0)
    assert estimator.normal_forces_n['foot'] == pytest.approx(0.0, abs=1e-12)
    # Rolled by 90 degrees, the normal is the sole's -y.
    estimator.update_candidates([candidate('foot', (0.0, 0.0, 0.0), (np.pi / 2, 0.0, 0.0),
                                           FORCE)], 1.0)
    estimator.add_wrench('foot', 'left_sole_link', (0.0, -60.0, 0.0), 0.1)
    assert estimator.normal_forces_n['foot'] == pytest.approx(60.0, abs=1e-9)


def test_a_surface_normal_replaces_the_frames_z_axis_for_pose_and_normal_force():
    # The robot pitched by 0.5 rad with its feet (a point foot's frame turned with its leg):
    # on level ground, the contact's z axis is the world's z and its x the sole's x made level;
    # the normal force is the reading's world-z component, wherever the base is.
    model = RobotModel(talos_urdf())
    level = dataclasses.replace(candidate('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), FORCE),
                                surface_normal=(0.0, 0.0, 1.0))
    estimator = ContactEstimator(model, [level], 1.0)
    estimator.set_joint_state(model.joint_names, np.zeros(len(model.joint_names)))
    pitch = pin.utils.rpyToMatrix(0.0, 0.5, 0.2)
    estimator.set_base_pose((1.0, 2.0, 0.5), pin.Quaternion(pitch).coeffs(), 0.0)
    sole = model.frame_placement('left_sole_link').rotation
    sensor = model.frame_placement('leg_left_6_link').rotation
    # 60 N straight up, in the sensor's frame: its component along the tilted sole is 53 N.
    reading = sensor.T @ np.array([0.0, 0.0, 60.0])
    assert (sole[:, 2] @ (sensor @ reading)) < 55.0
    assert estimator.add_wrench('foot', 'leg_left_6_link', reading, 0.0)
    assert estimator.normal_forces_n['foot'] == pytest.approx(60.0, abs=1e-9)
    contact, = estimator.estimate(0.0).contacts
    np.testing.assert_allclose(contact.rotation[:, 2], (0.0, 0.0, 1.0), atol=1e-12)
    heading = sole[:, 0] - sole[2, 0] * np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(contact.rotation[:, 0], heading / np.linalg.norm(heading),
                               atol=1e-12)
    np.testing.assert_allclose(contact.position_m,
                               model.frame_placement('left_sole_link').position_m, atol=1e-12)


def test_pinocchios_universe_is_the_world_frame_wherever_the_base_is():
    # pinocchio names the world `universe`. The model runs its kinematics with the base at the
    # origin, which placed `universe` at the base pose, so a wrench given in it (a
    # simulator's world-frame force) was read in the base frame.
    model = RobotModel(talos_urdf())
    estimator = ContactEstimator(model, [candidate('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                                   FORCE)], 1.0)
    rng = np.random.default_rng(6)
    estimator.set_joint_state(model.joint_names,
                              rng.uniform(-0.3, 0.3, size=len(model.joint_names)))
    for roll_pitch_yaw in ((0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.4, -0.6, 1.0)):
        position_m = rng.uniform(-1.0, 1.0, size=3)
        rotation = pin.utils.rpyToMatrix(*roll_pitch_yaw)
        estimator.set_base_pose(position_m, pin.Quaternion(rotation).coeffs(), 0.0)
        world = model.frame_placement('universe')
        np.testing.assert_array_equal(world.position_m, np.zeros(3))
        np.testing.assert_array_equal(world.rotation, np.eye(3))
        in_base = model.placement_in_base('universe')
        np.testing.assert_allclose(in_base.rotation, rotation.T, atol=1e-15)
        np.testing.assert_allclose(in_base.position_m, -rotation.T @ position_m, atol=1e-15)
        # 600 N straight up in the world: along the sole's normal, its z component in the world.
        estimator.add_wrench('foot', 'universe', (0.0, 0.0, 600.0), 0.0)
        sole_normal = model.frame_placement('left_sole_link').rotation[:, 2]
        assert estimator.normal_forces_n['foot'] == pytest.approx(600.0 * sole_normal[2],
                                                                  abs=1e-9)
    # Read in the base frame, as before, the last reading would have been tens of N off.
    assert abs((rotation.T @ sole_normal)[2] - sole_normal[2]) * 600.0 > 50.0


def test_a_fixed_base_model_is_placed_as_pinocchio_places_it_and_takes_no_base_pose():
    model = RobotModel(talos_urdf(), fixed_base=True)
    estimator = ContactEstimator(model, [candidate('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))],
                                 1.0)
    names = model.joint_names
    positions = np.random.default_rng(5).uniform(-0.3, 0.3, size=len(names))
    estimator.set_joint_state(names, positions)
    estimate = estimator.estimate(1.0)
    assert estimate.warnings == ()   # no base pose is waited for

    reference = pin.buildModelFromXML(talos_urdf())
    data = reference.createData()
    q = pin.neutral(reference)
    for name, value in zip(names, positions):
        q[reference.joints[reference.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(reference, data, q)
    frame = data.oMf[reference.getFrameId('left_sole_link')]
    contact, = estimate.contacts
    assert np.allclose(contact.position_m, frame.translation, atol=1e-12)
    assert np.allclose(contact.rotation, frame.rotation, atol=1e-12)
    assert np.allclose(estimate.com_m, pin.centerOfMass(reference, data, q), atol=1e-12)
    with pytest.raises(EstimatorInputError, match='base_pose: the model has a fixed base'):
        estimator.set_base_pose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0), 0.0)


def test_position_limits_are_the_urdfs_with_their_unit():
    # TIAGo has the three kinds: a revolute arm, a prismatic torso and continuous wheels.
    urdf = (robots_directory() / 'tiago_description/robots/tiago.urdf').read_text()
    model = RobotModel(urdf)
    root = ElementTree.fromstring(urdf)
    for joint, unit in (('arm_1_joint', 'rad'), ('torso_lift_joint', 'm')):
        limit = root.find(f"joint[@name='{joint}']/limit")
        assert root.find(f"joint[@name='{joint}']").get('type') == {
            'rad': 'revolute', 'm': 'prismatic'}[unit]
        assert model.position_limits(joint) == (float(limit.get('lower')),
                                                float(limit.get('upper')), unit)
    assert root.find("joint[@name='wheel_left_joint']").get('type') == 'continuous'
    assert model.position_limits('wheel_left_joint') == (-math.inf, math.inf, 'rad')
    with pytest.raises(RobotModelError, match='unknown joint name: base_joint'):
        model.position_limits('base_joint')


def test_a_continuous_joint_is_set_by_its_angle():
    # TIAGo's wheels are URDF "continuous" joints: pinocchio holds the cosine and sine of
    # their angle in q, where a one-coordinate joint holds the angle.
    urdf = (robots_directory() / 'tiago_description/robots/tiago.urdf').read_text()
    model = RobotModel(urdf)
    assert {'wheel_left_joint', 'torso_lift_joint'} <= set(model.joint_names)
    angle_rad = 2.0
    model.set_joint_positions(['wheel_left_joint', 'torso_lift_joint'], [angle_rad, 0.2])
    reference = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    q = pin.neutral(reference)
    q[reference.joints[reference.getJointId('torso_lift_joint')].idx_q] = 0.2
    wheel = reference.joints[reference.getJointId('wheel_left_joint')].idx_q
    q[wheel:wheel + 2] = math.cos(angle_rad), math.sin(angle_rad)
    data = reference.createData()
    pin.framesForwardKinematics(reference, data, q)
    for frame in ('wheel_left_link', 'arm_1_link'):
        expected = data.oMf[reference.getFrameId(frame)]
        np.testing.assert_allclose(model.frame_placement(frame).rotation, expected.rotation,
                                   atol=1e-12)
        np.testing.assert_allclose(model.frame_placement(frame).position_m,
                                   expected.translation, atol=1e-12)
    np.testing.assert_allclose(model.com_m(), pin.centerOfMass(reference, data, q), atol=1e-12)
    with pytest.raises(RobotModelError, match='unknown joint names: wheel_joint'):
        model.set_joint_positions(['wheel_left_joint', 'wheel_joint'], [0.0, 0.0])
    np.testing.assert_allclose(model.frame_placement('wheel_left_link').rotation,
                               data.oMf[reference.getFrameId('wheel_left_link')].rotation,
                               atol=1e-12)   # the rejected state changed nothing


def test_mimic_joints_follow_the_joint_they_mimic_unless_named():
    # Romeo's fingers mimic LHand (URDF <mimic>): a joint state that names LHand only moves
    # them as robot_state_publisher would; one that names a finger sets it.
    urdf = (robots_directory() / 'romeo_description/urdf/romeo.urdf').read_text()
    model = RobotModel(urdf)
    reference = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    data = reference.createData()

    def placement(q, frame):
        pin.framesForwardKinematics(reference, data, q)
        return data.oMf[reference.getFrameId(frame)].copy()

    def index(joint):
        return reference.joints[reference.getJointId(joint)].idx_q

    fingers = ('LFinger12', 'LFinger23', 'LThumb1')
    assert set(fingers) <= set(model.joint_names)
    hand_rad = 0.6
    model.set_joint_positions(['LHand', 'LElbowRoll'], [hand_rad, -0.5])
    q = pin.neutral(reference)
    q[index('LElbowRoll')] = -0.5
    q[index('LHand')] = hand_rad
    unmoved_fingers = q.copy()
    for joint in ElementTree.fromstring(urdf).iter('joint'):
        mimic = joint.find('mimic')
        if mimic is not None and mimic.get('joint') == 'LHand':
            q[index(joint.get('name'))] = float(mimic.get('multiplier', 1.0)) * hand_rad + \
                float(mimic.get('offset', 0.0))
    for frame in ('LFinger12Link', 'LFinger23Link', 'LThumb1Link'):
        expected = placement(q, frame)
        np.testing.assert_allclose(model.frame_placement(frame).position_m, expected.translation,
                                   atol=1e-12)
    assert np.linalg.norm(placement(q, 'LFinger23Link').translation - placement(
        unmoved_fingers, 'LFinger23Link').translation) > 0.005   # the fingers did move
    np.testing.assert_allclose(model.com_m(), pin.centerOfMass(reference, data, q), atol=1e-12)
    # Named, a mimic joint takes the value given.
    model.set_joint_positions(['LHand', 'LFinger23'], [hand_rad, 0.1])
    q[index('LFinger23')] = 0.1
    np.testing.assert_allclose(model.frame_placement('LFinger23Link').position_m,
                               placement(q, 'LFinger23Link').translation, atol=1e-12)


def test_unknown_joints_are_skipped_only_when_asked():
    # A robot that publishes joints its URDF leaves out (a reduced model, a gripper).
    names, positions = ['leg_left_4_joint', 'finger_joint'], [0.3, 1.0]
    strict = RobotModel(talos_urdf())
    with pytest.raises(RobotModelError, match='unknown joint names: finger_joint'):
        strict.set_joint_positions(names, positions)
    lenient = RobotModel(talos_urdf(), ignore_unknown_joints=True)
    lenient.set_joint_positions(names, positions)
    strict.set_joint_positions(names[:1], positions[:1])
    np.testing.assert_allclose(lenient.com_m(), strict.com_m(), atol=0.0)
    assert not np.allclose(lenient.com_m(), RobotModel(talos_urdf()).com_m())


def test_a_nan_in_a_skipped_joint_does_not_reject_the_joint_state():
    # A driver's NaN for a gripper the reduced URDF lacks rejected every joint state.
    lenient = RobotModel(talos_urdf(), ignore_unknown_joints=True)
    lenient.set_joint_positions(['leg_left_4_joint', 'finger_joint'], [0.3, math.nan])
    reference = RobotModel(talos_urdf())
    reference.set_joint_positions(['leg_left_4_joint'], [0.3])
    np.testing.assert_allclose(lenient.com_m(), reference.com_m(), atol=0.0)
    with pytest.raises(RobotModelError, match='^joint positions contain NaN or Inf: '
                                              'leg_left_4_joint$'):
        lenient.set_joint_positions(['leg_left_4_joint', 'finger_joint'], [math.inf, math.nan])
    with pytest.raises(RobotModelError, match='^joint positions contain NaN or Inf: '
                                              'finger_joint$'):
        RobotModel(talos_urdf()).set_joint_positions(['leg_left_4_joint', 'finger_joint'],
                                                     [0.3, math.nan])
    np.testing.assert_allclose(lenient.com_m(), reference.com_m(), atol=0.0)   # unchanged


def test_a_urdf_that_is_not_xml_is_refused_saying_where_and_nothing_else(capfd):
    # pinocchio took it first: urdfdom printed its own lines on stderr, and the error said
    # only "The XML stream does not contain a valid URDF model."
    lines = talos_urdf().splitlines()
    lines[1171] = lines[1171].replace('>', '', 1)   # a tag left open on line 1172
    with pytest.raises(RobotModelError) as error:
        RobotModel('\n'.join(lines))
    assert re.fullmatch(r'the URDF does not parse: .*: line 1172, column \d+', str(error.value))
    assert capfd.readouterr().err == ''


@pytest.mark.parametrize('document, reason', [
    ('hector_description/robots/quadrotor_base.urdf.xacro',
     'the URDF is a xacro file: expand it first (xacro FILE > robot.urdf), as a '
     'robot_state_publisher launch file does'),
    ('go1_description/srdf/go1.srdf', 'the URDF has no <link> (an SRDF? it names groups of the '
                                      'URDF)'),
    ('<sdf version="1.6"><model name="x"/></sdf>',
     'the URDF is not one: its root element is <sdf>, not <robot>'),
    ('<robot name="empty"/>', 'the URDF has no <link>'),
])
def test_a_document_that_is_not_a_urdf_is_named(capfd, document, reason):
    # urdfdom said "The XML stream does not contain a valid URDF model." of each.
    if not document.startswith('<'):
        document = (robots_directory() / document).read_text()
    with pytest.raises(RobotModelError) as error:
        RobotModel(document)
    assert str(error.value) == reason
    assert capfd.readouterr().err == ''


@pytest.mark.parametrize('urdf, root_link', [
    (TALOS_URDF, 'base_link'), ('g1_description/urdf/g1_29dof_rev_1_0.urdf', 'pelvis'),
    ('go2_description/urdf/go2.urdf', 'base'),
    ('icub_description/robots/icub_reduced.urdf', 'base_link')])
def test_the_root_link_is_the_urdfs(urdf, root_link):
    # What an Odometry base pose must name as its child frame (as the README says).
    document = (robots_directory() / urdf).read_text()
    robot = ElementTree.fromstring(document)
    children = {joint.find('child').get('link') for joint in robot.findall('joint')}
    links = [link.get('name') for link in robot.findall('link')]
    assert [link for link in links if link not in children] == [root_link]
    assert RobotModel(document).root_link == root_link
