# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The stages without ROS: what each makes of its inputs, edge cases included.

The estimator at start-up, on a new robot_description, and on inputs that are unstamped,
name no joint, carry another frame name or come faster than ``max_rate``; the solver and the
region without a mass; the solver's contacts faster than ``max_solve_rate``; the region's
health with the CoM outside; the region's markers.
"""

import math
import re

from balance_monitor.core.contact import Contact, ContactError
from balance_monitor.core.errors import InputError
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.pipeline.estimator_stage import build_estimator_stage
from balance_monitor.pipeline.health import ERROR, OK, STALE, WARN
from balance_monitor.pipeline.region_stage import build_region_stage
from balance_monitor.pipeline.solver_stage import build_solver_stage
from balance_monitor.robot.robot_model import RobotModelError
from balance_monitor.robot.robots import talos_urdf
from helpers import make_daqp_fail
from msg_conversions.common import header, Stamp
from msg_conversions.contacts import contacts_to_cloud, read_contacts
from msg_conversions.factory import RosbagsFactory
from msg_conversions.serialized import point_stamped_cdr, read_float64, read_point_stamped
import numpy as np
import pytest
from ros_harness import TALOS_CONFIG
from rosbags.typesys import get_typestore, Stores

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FACTORY = RosbagsFactory(TYPESTORE)
SENSORS = {'left_foot': 'leg_left_6_link', 'right_foot': 'leg_right_6_link',
           'left_hand': 'wrist_left_ft_link', 'right_hand': 'wrist_right_ft_link'}


def estimator(**changes):
    """
    Return the Talos estimator stage with its model loaded (parameters changed by name).

    Its base is fixed at the origin (it needs no base pose) unless ``fixed_base=False``.
    """
    values = {**read_parameter_file(TALOS_CONFIG, 'x'), 'fixed_base': True, **changes}
    stage = build_estimator_stage(FACTORY, values.__getitem__)
    stage.load_model(talos_urdf())
    return stage


def joint_state(stage, seconds: float, names=None) -> bytes:
    """Return a neutral joint state at a time (every joint unless named), serialized."""
    names = list(stage.estimator.model.joint_names if names is None else names)
    message = FACTORY.make('sensor_msgs/msg/JointState',
                           header=header(FACTORY, Stamp.from_seconds(seconds), ''), name=names,
                           position=np.zeros(len(names)))
    return bytes(TYPESTORE.serialize_cdr(message, 'sensor_msgs/msg/JointState'))


def wrench(contact: str, seconds: float, force_z_n: float, frame_id: str = '') -> bytes:
    """Return a sensor reading along the sensor's z axis, serialized (in its sensor's frame)."""
    vector = FACTORY.make('geometry_msgs/msg/Vector3', x=0.0, y=0.0, z=force_z_n)
    message = FACTORY.make('geometry_msgs/msg/WrenchStamped',
                           header=header(FACTORY, Stamp.from_seconds(seconds),
                                         frame_id or SENSORS[contact]),
                           wrench=FACTORY.make('geometry_msgs/msg/Wrench', force=vector))
    return bytes(TYPESTORE.serialize_cdr(message, 'geometry_msgs/msg/WrenchStamped'))


def base_pose(message_type: str, position_m, child_frame_id: str = '') -> bytes:
    """Return the base at a position, rotated 0.3 rad about z, as a PoseStamped or Odometry."""
    pose = FACTORY.make('geometry_msgs/msg/Pose',
                        position=FACTORY.make('geometry_msgs/msg/Point', x=position_m[0],
                                              y=position_m[1], z=position_m[2]),
                        orientation=FACTORY.make('geometry_msgs/msg/Quaternion', x=0.0, y=0.0,
                                                 z=np.sin(0.15), w=np.cos(0.15)))
    stamped = header(FACTORY, Stamp.from_seconds(1.0), 'world')
    if message_type == 'geometry_msgs/msg/PoseStamped':
        message = FACTORY.make(message_type, header=stamped, pose=pose)
    else:
        message = FACTORY.make(message_type, header=stamped, child_frame_id=child_frame_id,
                               pose=FACTORY.make('geometry_msgs/msg/PoseWithCovariance',
                                                 pose=pose, covariance=np.zeros(36)),
                               twist=FACTORY.make('geometry_msgs/msg/TwistWithCovariance',
                                                  covariance=np.zeros(36)))
    return bytes(TYPESTORE.serialize_cdr(message, message_type))


@pytest.mark.parametrize('child_frame_id', ['', 'base_link', '/base_link'])
def test_an_odometry_base_pose_moves_the_robot_as_the_same_pose_stamped(child_frame_id):
    outputs = []
    for base_pose_type, message_type in (('pose_stamped', 'geometry_msgs/msg/PoseStamped'),
                                         ('odometry', 'nav_msgs/msg/Odometry')):
        stage = estimator(base_pose_type=base_pose_type, fixed_base=False)
        stage.on_base_pose(base_pose(message_type, (0.5, -0.2, 1.1), child_frame_id))
        for contact in SENSORS:
            stage.on_wrench(contact, wrench(contact, 1.0, 400.0 if 'foot' in contact else 0.0))
        outputs.append(dict(stage.on_joint_state(joint_state(stage, 1.0))))
    pose_stamped, odometry = outputs
    assert odometry == pose_stamped
    assert read_contacts(odometry['contacts']).contacts[0].position_m[0] > 0.3   # it moved


def test_an_odometry_of_another_frame_than_the_root_link_is_rejected():
    stage = estimator(base_pose_type='odometry', fixed_base=False)
    with pytest.raises(InputError, match="base_pose: child_frame_id 'imu_link' is not the "
                                         "model's root link 'base_link': the pose must be the "
                                         "base's"):
        stage.on_base_pose(base_pose('nav_msgs/msg/Odometry', (0.0, 0.0, 1.0), 'imu_link'))
    with pytest.raises(InputError, match='base_pose: truncated message'):   # not an Odometry
        stage.on_base_pose(base_pose('geometry_msgs/msg/PoseStamped', (0.0, 0.0, 1.0)))


def test_silent_sensors_hold_the_first_outputs_for_input_timeout():
    stage = estimator(fixed_base=False)
    assert stage.on_joint_state(joint_state(stage, 10.0)) == []
    assert stage.health.level == STALE
    assert stage.health.message == ('waiting for base_pose and the wrenches of left_foot, '
                                    'right_foot, left_hand, right_hand')
    outputs = stage.on_joint_state(joint_state(stage, 10.0 + stage.input_timeout_s))
    assert [topic for topic, _ in outputs] == ['contacts', 'contacts/frames', 'com']
    assert all(isinstance(data, bytes) for _, data in outputs)   # what the replay sends on
    assert 'no base_pose yet (base at the origin)' in stage.health.message
    assert 'no wrench for left_foot yet' in stage.health.message


def test_the_first_outputs_wait_for_the_base_pose():
    # Before its first base pose the robot would be placed with its base at the origin.
    stage = estimator(fixed_base=False)
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 10.0, 400.0 if 'foot' in contact else 0.0))
    assert stage.on_joint_state(joint_state(stage, 10.0)) == []
    assert (stage.health.level, stage.health.message) == (STALE, 'waiting for base_pose')
    stage.on_base_pose(base_pose('geometry_msgs/msg/PoseStamped', (0.5, -0.2, 1.1)))
    outputs = dict(stage.on_joint_state(joint_state(stage, 10.01)))
    assert read_contacts(outputs['contacts']).contacts[0].position_m[0] > 0.3   # placed
    fixed = estimator()   # a fixed base: nothing to wait for
    for contact in SENSORS:
        fixed.on_wrench(contact, wrench(contact, 10.0, 400.0 if 'foot' in contact else 0.0))
    assert fixed.on_joint_state(joint_state(fixed, 10.0)) != []


def test_readings_before_the_first_joint_state_count():
    stage = estimator()
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 5.0, 400.0 if 'foot' in contact else 0.0))
    outputs = dict(stage.on_joint_state(joint_state(stage, 5.0)))
    # Both feet on at the very first joint state.
    assert read_contacts(outputs['contacts']).indices == (0, 1)


def region_on_two_feet():
    """Return the region stage (talos.yaml, 90 kg) after a double-support contact set."""
    lookup = read_parameter_file(TALOS_CONFIG, 'balance_region')
    stage = build_region_stage(FACTORY, {**lookup, 'mass': 90.0}.__getitem__)
    feet = (Contact('left', (0.0, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0),
            Contact('right', (0.0, -0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0))
    stage.on_contacts(contacts_to_cloud(Stamp(0, 0), 'world', feet, (0, 1)))
    return stage


def test_the_region_warns_while_the_measured_com_is_outside_and_says_by_how_much():
    stage = region_on_two_feet()   # the hull of the feet: |x| <= 0.1 m, |y| <= 0.15 m

    def health_at(x_m: float) -> tuple:
        stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', (x_m, 0.0, 0.9)))
        return stage.health.level, stage.health.message

    inside = (OK, 'region of 2 contacts, 0.0600 m^2')
    assert health_at(0.0) == inside
    assert health_at(0.13) == (WARN, 'the measured CoM is 30.0 mm outside the region: '
                                     'statically unbalanced')
    assert health_at(0.05) == inside   # back inside: no new contact set needed


def test_markers_are_built_only_while_wanted():
    stage = region_on_two_feet()
    wanted = [False]
    stage.wanted = lambda topic: topic == 'region/markers' and wanted[0]
    topics = []
    for step in range(4):
        wanted[0] = step >= 2
        com = point_stamped_cdr(Stamp(step, 0), 'world', (0.0, 0.0, 0.9))
        topics.append([topic for topic, _ in stage.on_com(com)])
    # A margin every time; markers from the first message once wanted (1 s apart: each one).
    assert topics == [['region/margin']] * 2 + [['region/margin', 'region/markers']] * 2


def stand(stage, seconds: float) -> dict:
    """Feed both feet loaded, then a joint state; return the estimator's outputs."""
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, seconds, 400.0 if 'foot' in contact else 0.0))
    return dict(stage.on_joint_state(joint_state(stage, seconds)))


def test_a_sensor_that_reads_a_pull_is_said_to_be_maybe_the_other_way_round():
    # Feet reading the robot's wrench on the floor: no contact, and nothing said why.
    stage = estimator()
    for contact in SENSORS:   # the hands' -5 N: noise, within their 20 N threshold
        stage.on_wrench(contact, wrench(contact, 1.0, -400.0 if 'foot' in contact else -5.0))
    stage.on_joint_state(joint_state(stage, 1.0))
    hint = ('{} reads -400.0 N along its normal: is its wrench the other way round? '
            '(contacts.{}.wrench_on_robot: {})')
    assert stage.health.message == '; '.join([
        'no active contact: every sensor reads below its force_on_n',
        hint.format('left_foot', 'left_foot', 'false'),
        hint.format('right_foot', 'right_foot', 'false')])
    # Told the sensor gives the robot's wrench, a reading of +400 N is that pull.
    stage = estimator(**{'contacts.left_foot.wrench_on_robot': False})
    stand(stage, 1.0)
    assert hint.format('left_foot', 'left_foot', 'true') in stage.health.message
    assert 'right_foot reads' not in stage.health.message


def test_no_candidate_contact_is_a_warning_that_says_so():
    stage = estimator(**{'contacts.names': []})
    assert [topic for topic, _ in stage.on_joint_state(joint_state(stage, 1.0))] == \
        ['contacts', 'contacts/frames', 'com']
    assert stage.health.level == WARN
    assert stage.health.message == 'no candidate contacts: contacts.names is empty'


def test_the_diagnostics_show_each_sensors_normal_force():
    stage = estimator()
    stand(stage, 1.0)
    assert stage.health.values['left_foot_normal_force_n'] == '400.0'
    assert stage.health.values['left_hand_normal_force_n'] == '0.0'


def test_joints_no_joint_state_named_are_listed_and_an_empty_state_is_rejected():
    # A driver that leaves the head out: it sits at zero, which moves the CoM if it is not.
    stage = estimator()
    names = list(stage.estimator.model.joint_names)
    head = [name for name in names if name.startswith('head_')]
    assert len(head) == 2
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 1.0, 400.0 if 'foot' in contact else 0.0))
    stage.on_joint_state(joint_state(stage, 1.0, [name for name in names if name not in head]))
    assert stage.health.values['joints_never_received'] == ', '.join(head)
    stage.on_joint_state(joint_state(stage, 1.01, head))
    assert 'joints_never_received' not in stage.health.values
    with pytest.raises(InputError, match='^joint_states: no joint named$'):
        stage.on_joint_state(joint_state(stage, 1.02, []))


def test_unstamped_inputs_are_a_warning():
    # A driver that leaves its stamps at 0: ages and the hold time mean nothing then.
    stage = estimator()
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 0.0 if contact == 'left_hand' else 2.0,
                                        400.0 if 'foot' in contact else 0.0))
    stage.on_joint_state(joint_state(stage, 2.0))
    assert stage.health.level == WARN
    assert 'wrench of left_hand is not stamped (0)' in stage.health.message
    assert 'left_hand is 2 s old' not in stage.health.message
    stage.on_joint_state(joint_state(stage, 0.0))
    assert stage.health.message.startswith('joint_states are not stamped (0); ')


def test_frame_ids_with_a_leading_slash_are_the_same_frames():
    # ROS 1 habits (and some drivers) write '/leg_left_6_link', '/world': tf2 drops the slash.
    stage = estimator(fixed_base=False)
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 1.0, 400.0 if 'foot' in contact else 0.0,
                                        '/' + SENSORS[contact]))
    pose = FACTORY.make('geometry_msgs/msg/PoseStamped',
                        header=header(FACTORY, Stamp(1, 0), '/world'),
                        pose=FACTORY.make('geometry_msgs/msg/Pose',
                                          position=FACTORY.make('geometry_msgs/msg/Point',
                                                                x=0.0, y=0.0, z=1.0),
                                          orientation=FACTORY.make(
                                              'geometry_msgs/msg/Quaternion', x=0.0, y=0.0,
                                              z=0.0, w=1.0)))
    stage.on_base_pose(bytes(TYPESTORE.serialize_cdr(pose, 'geometry_msgs/msg/PoseStamped')))
    outputs = dict(stage.on_joint_state(joint_state(stage, 1.0)))
    assert read_contacts(outputs['contacts']).indices == (0, 1)
    assert stage.health.values['left_foot_normal_force_n'] == '400.0'


def test_max_rate_publishes_at_most_that_rate_by_stamps():
    # Joint states at 500 Hz, outputs at 100 Hz: every fifth, and again from a jump back.
    stage = estimator(max_rate=100.0)
    stand(stage, 1.0)
    published = []
    for step in range(1, 26):
        seconds = 1.0 + 0.002 * step
        if stage.on_joint_state(joint_state(stage, seconds)):
            published.append(round((seconds - 1.0) * 1e3))
    assert published == [10, 20, 30, 40, 50]
    assert stage.on_joint_state(joint_state(stage, 0.5))   # time went back (a loop)
    # Stamps with jitter (up to 0.2 ms) at 250 Hz: still every other one (a plain period test
    # gave 20 of 25 here: an output due a little early went to the next joint state).
    stage.output_rate.max_rate_hz = 250.0
    jitter_s = np.random.default_rng(1).uniform(-0.0002, 0.0002, size=50)
    outputs = sum(bool(stage.on_joint_state(joint_state(stage, 2.0 + 0.002 * step + jitter)))
                  for step, jitter in enumerate(jitter_s))
    assert outputs == 25
    stage.output_rate.max_rate_hz = 0.0
    assert stage.on_joint_state(joint_state(stage, 2.1))
    assert stage.on_joint_state(joint_state(stage, 2.1005))


def test_a_sensor_frame_replaces_a_drivers_own_frame_name():
    # A driver that stamps its wrenches 'left_ft_link', a frame the URDF does not have.
    stage = estimator(**{'contacts.left_foot.sensor_frame': SENSORS['left_foot']})
    for contact in SENSORS:
        stage.on_wrench(contact, wrench(contact, 1.0, 400.0 if 'foot' in contact else 0.0,
                                        'left_ft_link' if contact == 'left_foot' else ''))
    outputs = dict(stage.on_joint_state(joint_state(stage, 1.0)))
    assert read_contacts(outputs['contacts']).indices == (0, 1)
    assert stage.health.values['left_foot_normal_force_n'] == '400.0'
    with pytest.raises(RobotModelError, match='not in the model: left_foot: left_ft_link'):
        estimator(**{'contacts.left_foot.sensor_frame': 'left_ft_link'})


def test_a_sensor_that_gives_the_robots_wrench_on_the_environment_is_negated():
    stage = estimator(**{'contacts.left_foot.wrench_on_robot': False})
    for contact in SENSORS:
        load = {'left_foot': -400.0, 'right_foot': 400.0}.get(contact, 0.0)
        stage.on_wrench(contact, wrench(contact, 1.0, load))
    outputs = dict(stage.on_joint_state(joint_state(stage, 1.0)))
    assert read_contacts(outputs['contacts']).indices == (0, 1)
    assert stage.health.values['left_foot_normal_force_n'] == '400.0'


def test_the_same_robot_description_again_changes_nothing():
    # `balance-monitor play --loop` publishes it at every start.
    description = FACTORY.make('std_msgs/msg/String', data=talos_urdf())
    stage = estimator()
    assert read_contacts(stand(stage, 1.0)['contacts']).indices == (0, 1)
    model = stage.estimator
    stage.drain_events()
    stage.on_robot_description(description)
    assert stage.estimator is model and stage.drain_events() == []
    solver = build_solver_stage(FACTORY, read_parameter_file(TALOS_CONFIG, 'x').__getitem__)
    solver.on_robot_description(description)
    assert solver.drain_events() == [f'mass from robot_description: {model.model.mass_kg:.3f} kg']
    solver.on_robot_description(description)
    assert solver.drain_events() == []


def test_a_new_robot_description_keeps_the_contacts_from_its_first_frame():
    stage = estimator()
    stand(stage, 1.0)
    stage.on_robot_description(FACTORY.make('std_msgs/msg/String', data=talos_urdf() + '\n'))
    assert stage.drain_events()[-1].startswith('robot model')
    # The readings of the frame before the new model's first joint state count.
    assert read_contacts(stand(stage, 1.002)['contacts']).indices == (0, 1)


def commanded(x_m: float, y_m: float):
    """Return a commanded CoM, as a controller publishes it (a PointStamped object)."""
    return FACTORY.make('geometry_msgs/msg/PointStamped',
                        header=header(FACTORY, Stamp(1, 0), 'world'),
                        point=FACTORY.make('geometry_msgs/msg/Point', x=x_m, y=y_m, z=0.9))


def test_the_commanded_com_gets_its_margin():
    # The region of the feet is their hull, |x| <= 0.1 m and |y| <= 0.15 m.
    stage = region_on_two_feet()
    for (x_m, y_m), expected_m in (((0.03, 0.05), 0.07), ((0.13, 0.0), -0.03)):
        (topic, data), = stage.on_commanded(commanded(x_m, y_m))
        assert topic == 'region/commanded_margin'
        assert read_float64(data, topic) == pytest.approx(expected_m, abs=1e-9)
    lookup = read_parameter_file(TALOS_CONFIG, 'balance_region')
    no_region = build_region_stage(FACTORY, {**lookup, 'mass': 90.0}.__getitem__)
    assert no_region.on_commanded(commanded(0.0, 0.0)) == []   # no contact set yet


def com_marker_action(stage, seconds: float, marker_id: int) -> int:
    """Feed a measured CoM at ``seconds``; return the action of its ``com`` marker (0 drawn)."""
    outputs = dict(stage.on_com(point_stamped_cdr(Stamp.from_seconds(seconds), 'world',
                                                  (0.0, 0.0, 0.9))))
    markers = TYPESTORE.deserialize_cdr(outputs['region/markers'],
                                        'visualization_msgs/msg/MarkerArray').markers
    return next(m.action for m in markers if (m.ns, m.id) == ('com', marker_id))


def test_a_commanded_com_that_stops_coming_is_no_longer_drawn():
    stage = region_on_two_feet()
    # A controller that leaves its stamps unset: its CoM's age counts by the measured CoM's.
    stage.on_commanded(FACTORY.make('geometry_msgs/msg/PointStamped',
                                    header=header(FACTORY, Stamp(0, 0), 'world'),
                                    point=FACTORY.make('geometry_msgs/msg/Point', x=0.01,
                                                       y=0.0, z=0.9)))
    assert stage.input_timeout_s == 0.5
    assert com_marker_action(stage, 100.0, 1) == 0   # drawn
    assert com_marker_action(stage, 100.5, 1) == 0   # drawn: none for 0.5 s, not more
    assert com_marker_action(stage, 101.01, 1) == 2   # none for 1.01 s: deleted


def test_a_target_the_solver_no_longer_finds_is_no_longer_drawn():
    # The solver publishes no target while it fails (radii 0): the last one is not current.
    stage = region_on_two_feet()
    com_marker_action(stage, 100.0, 0)
    stage.on_target(point_stamped_cdr(Stamp.from_seconds(100.0), 'world', (0.02, 0.0, 0.9)))
    assert com_marker_action(stage, 100.1, 0) == 0   # drawn (markers at 30 Hz at most)
    assert com_marker_action(stage, 100.5, 0) == 0
    assert com_marker_action(stage, 100.55, 0) == 2   # none for 0.55 s: deleted
    assert stage.target_m is None and stage.margin.target_distance_m is None
    stage.on_target(point_stamped_cdr(Stamp.from_seconds(100.6), 'world', (0.02, 0.0, 0.9)))
    assert com_marker_action(stage, 100.6, 0) == 0   # found again


def test_a_solve_the_fallback_solver_did_is_a_warning_that_says_so(monkeypatch):
    make_daqp_fail(monkeypatch, 'status')
    stage = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'chebyshev_solver'),
                                         'mass': 90.0}.__getitem__)
    feet = [Contact(name, (0.0, y_m, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
            for name, y_m in (('left', 0.1), ('right', -0.1))]
    stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', (0.0, 0.0, 0.9)))
    outputs = dict(stage.on_contacts(contacts_to_cloud(Stamp(1, 0), 'world', feet, range(2))))
    assert stage.health.level == WARN
    assert stage.health.message.startswith('feasible: ')
    assert 'computed with highs: daqp failed' in stage.health.message
    assert 'daqp made to fail' in stage.health.message
    assert read_float64(outputs['chebyshev/radius'], 'radius') > 0.0
    assert 'com_target' in outputs


def test_before_the_first_com_the_solver_publishes_radii_and_no_target():
    # The target's height is the measured CoM's: the first frame's was the floor's.
    stage = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'chebyshev_solver'),
                                         'mass': 90.0}.__getitem__)
    feet = [Contact(name, (0.0, y_m, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
            for name, y_m in (('left', 0.1), ('right', -0.1))]
    cloud = contacts_to_cloud(Stamp(1, 0), 'world', feet, range(2))
    first = dict(stage.on_contacts(cloud))
    assert sorted(first) == ['chebyshev/com_radius', 'chebyshev/radius']
    assert read_float64(first['chebyshev/radius'], 'radius') > 0.0
    assert stage.health.level == STALE and stage.health.message.startswith('waiting for com')
    stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', (0.01, 0.02, 0.87)))
    second = dict(stage.on_contacts(cloud))
    assert read_float64(second['chebyshev/radius'], 'radius') == pytest.approx(
        read_float64(first['chebyshev/radius'], 'radius'), rel=1e-4)   # radius_tolerance
    target_m = read_point_stamped(second['com_target'], 'com_target').point_m
    # The optimal CoMs of two feet side by side lie between them, along x.
    np.testing.assert_allclose(target_m, (0.01, 0.0, 0.87), atol=1e-4)
    assert stage.health.level == OK


def test_max_solve_rate_solves_at_most_that_rate_but_a_new_contact_set_at_once():
    stage = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'chebyshev_solver'),
                                         'mass': 90.0, 'max_solve_rate': 100.0}.__getitem__)
    feet = [Contact(name, (0.0, y_m, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
            for name, y_m in (('left', 0.1), ('right', -0.1))]
    stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', (0.01, 0.0, 0.87)))

    def solved(seconds: float, contacts=feet) -> bool:
        outputs = dict(stage.on_contacts(contacts_to_cloud(Stamp.from_seconds(seconds), 'world',
                                                           contacts, range(len(contacts)))))
        assert sorted(outputs) in ([], ['chebyshev/com_radius', 'chebyshev/radius',
                                        'com_target'])
        return bool(outputs)
    # Contacts at 500 Hz, solves at 100 Hz: every fifth.
    assert [step for step in range(26) if solved(1.0 + 0.002 * step)] == [0, 5, 10, 15, 20, 25]
    # A foot lifted, then put down again: each new set is solved at once, then every fifth.
    left_only = feet[:1]
    assert solved(1.052, left_only) and not solved(1.054, left_only)
    assert solved(1.056) and not solved(1.058)
    assert solved(0.5)   # time went back (a recording played again)
    stage.solve_rate.max_rate_hz = 0.0
    assert solved(0.502) and solved(0.504)


def test_max_solve_rate_gives_the_first_target_at_once():
    # Before the first com only the radii come; the contacts after it must not wait a period
    # for the target.
    stage = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'chebyshev_solver'),
                                         'mass': 90.0, 'max_solve_rate': 100.0}.__getitem__)
    feet = [Contact(name, (0.0, y_m, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
            for name, y_m in (('left', 0.1), ('right', -0.1))]

    def outputs(seconds: float) -> list:
        return sorted(dict(stage.on_contacts(contacts_to_cloud(
            Stamp.from_seconds(seconds), 'world', feet, range(len(feet))))))
    radii = ['chebyshev/com_radius', 'chebyshev/radius']
    assert outputs(1.0) == radii and outputs(1.002) == []
    stage.on_com(point_stamped_cdr(Stamp.from_seconds(1.002), 'world', (0.01, 0.0, 0.87)))
    assert outputs(1.004) == [*radii, 'com_target']
    assert outputs(1.006) == [] and outputs(1.014) == [*radii, 'com_target']


def test_max_solve_rate_solves_contacts_that_moved_more_than_the_tolerance_at_once():
    # The last solve's target and r_com are its contacts': a hand sliding on a wall, or a
    # base estimate that drifts, moves them.
    stage = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'chebyshev_solver'),
                                         'mass': 90.0, 'max_solve_rate': 100.0,
                                         'contact_tolerance': 1e-3}.__getitem__)
    stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', (0.01, 0.0, 0.87)))

    def solved(seconds: float, left_x_m: float = 0.0, left_yaw_rad: float = 0.0) -> bool:
        feet = [Contact('left', (left_x_m, 0.1, 0.0),
                        (0.0, 0.0, np.sin(left_yaw_rad / 2.0), np.cos(left_yaw_rad / 2.0)),
                        0.7, 0.1, 0.05, 1500.0),
                Contact('right', (0.0, -0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)]
        return bool(stage.on_contacts(contacts_to_cloud(Stamp.from_seconds(seconds), 'world',
                                                        feet, range(2))))
    assert solved(1.0)
    # Within the tolerance of the last solve's contacts, not once the drift passes it.
    assert not solved(1.002, 0.0006) and not solved(1.004, -0.0009)
    assert solved(1.006, 0.0011) and not solved(1.008, 0.0015)
    assert solved(1.010, 0.0011, 0.0015) and not solved(1.012, 0.0011, 0.0015)
    assert solved(1.020, 0.0011, 0.0015)   # the period, as before
    stage.set_weight(91.0, 9.81)   # so is a new m g
    assert solved(1.022, 0.0011, 0.0015) and not solved(1.024, 0.0011, 0.0015)


def test_absurd_but_finite_contacts_are_answered_never_raised_on():
    """
    Fuzzed contacts (sizes of 1e-300 m, frictions of 1e300, poses 1e12 m away) and CoMs.

    Any publisher may send them. They found a DAQP model left unusable (RuntimeError on every
    later frame) and a HiGHS QP that ran for minutes.
    """
    rng = np.random.default_rng(5)
    feet = (Contact('left', (0.0, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0),
            Contact('right', (0.0, -0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0),
            Contact('hand', (0.5, 0.25, 1.0), (0.0, -0.7071, 0.0, 0.7071), 0.5, 0.03, 0.03,
                    150.0))
    extremes = (0.0, 1e-300, 1e300, 1e-12, 1e12, 5e-324, 1.7e308, 1e6)
    lookups = {name: {**read_parameter_file(TALOS_CONFIG, name), 'mass': 90.0}.__getitem__
               for name in ('chebyshev_solver', 'balance_region')}
    stages = (build_solver_stage(FACTORY, lookups['chebyshev_solver']),
              build_region_stage(FACTORY, lookups['balance_region']))
    answered = 0
    for _ in range(150):
        fields = [[*foot.position_m, foot.friction, foot.half_length_m, foot.half_width_m,
                   foot.max_normal_force_n] for foot in feet]
        for values in fields:
            for _ in range(int(rng.integers(0, 3))):
                values[int(rng.integers(0, len(values)))] = float(rng.choice(extremes)) * \
                    float(rng.choice((1.0, -1.0)))
        contacts = []
        for foot, values in zip(feet, fields):
            try:
                contacts.append(Contact(foot.name, values[:3], foot.orientation_xyzw,
                                        *values[3:]))
            except ContactError:
                pass
        cloud = contacts_to_cloud(Stamp(1, 0), 'world', contacts, range(len(contacts)))
        com = (float(rng.choice(extremes)) * float(rng.choice((1.0, -1.0))), 0.0, 0.9)
        for stage in stages:
            try:
                outputs = stage.on_com(point_stamped_cdr(Stamp(1, 0), 'world', com)) + \
                    stage.on_contacts(cloud)
            except InputError:
                continue
            answered += 1
            assert stage.health.message
            for topic, data in outputs:   # a NaN radius was published as feasible
                if topic == 'com_target':
                    assert np.isfinite(read_point_stamped(data, topic).point_m).all()
                elif topic != 'region/polygon':
                    assert math.isfinite(read_float64(data, topic)), topic
    assert answered >= 200
    # And the next sane frame gets the answer a fresh stage gives.
    for stage, name in zip(stages, ('chebyshev_solver', 'balance_region')):
        fresh = (build_solver_stage if name == 'chebyshev_solver' else build_region_stage)(
            FACTORY, lookups[name])
        for each in (stage, fresh):
            each.on_com(point_stamped_cdr(Stamp(2, 0), 'world', (0.02, 0.0, 0.9)))
        cloud = contacts_to_cloud(Stamp(2, 0), 'world', feet, range(3))
        assert stage.on_contacts(cloud) == fresh.on_contacts(cloud)
        assert stage.health.message == fresh.health.message


def test_mass_set_back_to_zero_is_the_urdfs_again():
    solver = build_solver_stage(FACTORY, {**read_parameter_file(TALOS_CONFIG, 'x'),
                                          'mass': 60.0}.__getitem__)
    solver.on_robot_description(FACTORY.make('std_msgs/msg/String', data=talos_urdf()))
    assert solver.weight() == (60.0, 9.81)   # the parameter wins while it is set
    solver.set_weight(0.0, 9.81)
    assert solver.weight()[0] == pytest.approx(estimator().estimator.model.mass_kg)
    solver.set_weight(75.0, 9.81)
    assert solver.weight() == (75.0, 9.81)


def test_a_urdf_without_mass_is_refused_by_the_estimator_and_asks_the_others_for_a_mass():
    # A kinematics-only description: no link has an <inertial>, so there is no CoM.
    massless = re.sub(r'<inertial>.*?</inertial>', '', talos_urdf(), flags=re.DOTALL)
    description = FACTORY.make('std_msgs/msg/String', data=massless)
    stage = estimator()
    stage.on_robot_description(description)
    assert stage.health.level == ERROR
    assert stage.health.message == 'robot_description rejected: the URDF has no mass (no ' \
        'link has an <inertial>): the CoM is undefined'
    assert stage.estimator.model.mass_kg > 80.0   # the previous model stays
    lookup = read_parameter_file(TALOS_CONFIG, 'x')
    solver = build_solver_stage(FACTORY, {**lookup, 'mass': 0.0}.__getitem__)
    solver.on_robot_description(description)
    feet = contacts_to_cloud(Stamp(0, 0), 'world', (
        Contact('left', (0.0, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0),), (0,))
    assert solver.on_contacts(feet) == []
    assert (solver.health.level, solver.health.message) == (
        ERROR, 'robot_description has no mass (no link has an <inertial>): set the mass '
        'parameter')
    solver.set_weight(90.0, 9.81)
    assert 'chebyshev/com_radius' in dict(solver.on_contacts(feet))
