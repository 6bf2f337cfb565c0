# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The three nodes, live over rclpy and Fast DDS, checked by subscribing to their outputs."""

import contextlib
import math
import time

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.nodes.monitor import NODE_CLASSES
from geometry_msgs.msg import PointStamped, PoseArray
from msg_conversions.contacts import contacts_from_cloud
from msg_conversions.diagnostics import read_handler_cpu_us
from msg_conversions.sensor_inputs import JointStateReader
import numpy as np
import pinocchio as pin
import pytest
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from rclpy.time import Time
from ros_harness import Harness, STANDING_BASE_HEIGHT_M, talos_parameters
from std_msgs.msg import String

pytestmark = [pytest.mark.ros, pytest.mark.slow]

GRAVITY = 9.81
STANDING_LOAD_N = {'left_foot': 440.0, 'right_foot': 440.0, 'left_hand': 0.0,
                   'right_hand': 0.0}


@pytest.fixture
def harness():
    """Run the three nodes (monitor's classes) with talos.yaml, and a harness node."""
    overrides = talos_parameters()
    live = Harness([lambda context, cls=cls: cls(context=context, parameter_overrides=overrides)
                    for cls in NODE_CLASSES])
    live.publish_description()
    assert live.spin_until(lambda: live.nodes[0].stage.estimator is not None
                           and live.nodes[1].stage.mass_kg is not None
                           and live.nodes[2].stage.mass_kg is not None)
    yield live
    live.close()


def publish_until(live: Harness, publish, condition, timeout_s: float = 5.0) -> bool:
    """Publish repeatedly (discovery may lose the first messages) until ``condition()``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        publish()
        if live.spin_until(condition, 0.05):
            return True
    return False


def stand(live: Harness, q=None, loads=None, topic='region/margin') -> None:
    """
    Publish a state until the nodes answer it, then once more on a settled graph.

    After the second round every output in ``received`` comes from the same, last stamp.
    """
    q = live.configuration() if q is None else q
    loads = loads or STANDING_LOAD_N
    active = len([1 for value in loads.values() if value > 0])
    live.clear()
    # Generous: at start-up a sensor that does not publish (a hand that ``loads`` leaves out)
    # holds the first contact set back for input_timeout_s of stamps, 50 rounds of this loop:
    # seconds on a loaded machine.
    assert publish_until(live, lambda: live.publish_state(q, loads),
                         lambda: live.last(topic) is not None and
                         live.last('contacts') is not None and
                         live.last('contacts').width == active, timeout_s=30.0)
    live.spin_for(0.05)
    live.clear()
    stamp = live.stamp()
    live.publish_state(q, loads, stamp)
    assert live.spin_until(lambda: live.last(topic) is not None and
                           live.last('contacts') is not None and
                           live.last('contacts').header.stamp == stamp)
    live.spin_for(0.05)


def test_contacts_match_model_frames(harness):
    q = harness.configuration(joints={'leg_left_4_joint': 0.3, 'arm_left_2_joint': 0.4})
    stand(harness, q)
    message = harness.last('contacts')
    contacts, indices = contacts_from_cloud(message)
    assert indices == (0, 1)
    assert message.header.frame_id == 'world'
    for contact, frame in zip(contacts, ('left_sole_link', 'right_sole_link')):
        placement = harness.frame_pose(q, frame)
        np.testing.assert_allclose(contact.position_m, placement.translation, atol=1e-9)
        np.testing.assert_allclose(contact.rotation, placement.rotation, atol=1e-9)
    data = harness.model.createData()
    com = pin.centerOfMass(harness.model, data, q)
    received = harness.last('com').point
    np.testing.assert_allclose([received.x, received.y, received.z], com, atol=1e-9)
    frames = harness.last('contacts/frames')
    assert len(frames.poses) == 2
    assert frames.header.stamp == message.header.stamp == harness.last('com').header.stamp


def test_target_and_radius_equal_the_core(harness):
    stand(harness, topic='chebyshev/com_radius')
    assert harness.spin_until(lambda: harness.last('com_target') is not None)
    contacts, _ = contacts_from_cloud(harness.last('contacts'))
    com = harness.last('com').point
    core = ChebyshevSolver().solve(contacts, harness.nodes[1].stage.mass_kg, GRAVITY,
                                   (com.x, com.y, com.z))
    target = harness.last('com_target')
    assert target.header.stamp == harness.last('contacts').header.stamp
    np.testing.assert_allclose([target.point.x, target.point.y, target.point.z],
                               core.com_target_m, atol=1e-6)
    assert harness.last('chebyshev/radius').data == pytest.approx(core.radius_n, rel=1e-6)
    assert harness.last('chebyshev/com_radius').data == pytest.approx(core.r_com_m, rel=1e-6)
    assert core.r_com_m > 0.03


def test_polygon_and_margin_equal_the_core(harness):
    stand(harness)
    contacts, _ = contacts_from_cloud(harness.last('contacts'))
    core = PolygonComputer().compute(contacts, harness.nodes[2].stage.mass_kg, GRAVITY)
    assert harness.spin_until(lambda: harness.last('region/polygon') is not None)
    published = np.array([(p.x, p.y) for p in harness.last('region/polygon').polygon.points])
    np.testing.assert_allclose(published, core.vertices_m, atol=1e-6)  # float32 on the wire
    com = harness.last('com').point
    assert harness.last('region/margin').data == pytest.approx(
        signed_distance_m(core, (com.x, com.y)), abs=1e-9)
    # A whole-body controller's commanded CoM, 4 cm ahead: its margin too.
    command = PointStamped()
    command.header.frame_id, command.point.x, command.point.y = 'world', com.x + 0.04, com.y
    assert publish_until(harness, lambda: harness.commanded.publish(command),
                         lambda: harness.last('region/commanded_margin') is not None)
    assert harness.last('region/commanded_margin').data == pytest.approx(
        signed_distance_m(core, (com.x + 0.04, com.y)), abs=1e-9)


def test_margin_changes_sign_when_the_base_tilts(harness):
    stand(harness)
    assert harness.last('region/margin').data > 0.05
    region = harness.nodes[2].stage
    area_m2 = region.tracker.polygon.area_m2
    assert (region.health.level, region.health.message) == (
        0, f'region of 2 contacts, {area_m2:.4f} m^2')
    # Pitching the whole robot about its base moves the soles (1.08 m below) much more than
    # the CoM (0.16 m below), so the CoM leaves the feet's region.
    tilted = harness.configuration(base_xyzw=(0.0, math.sin(0.1), 0.0, math.cos(0.1)))
    stand(harness, tilted)
    assert harness.spin_until(lambda: harness.last('region/margin').data < 0.0)
    contacts, _ = contacts_from_cloud(harness.last('contacts'))
    core = PolygonComputer().compute(contacts, harness.nodes[2].stage.mass_kg, GRAVITY)
    com = harness.last('com').point
    assert signed_distance_m(core, (com.x, com.y)) == pytest.approx(
        harness.last('region/margin').data, abs=1e-9)
    # A balance monitor's health says so: WARN, by how much (its last margin).
    assert region.health.level == 1
    assert region.health.message == (f'the measured CoM is {-region.margin.distance_m * 1e3:.1f}'
                                     ' mm outside the region: statically unbalanced')


def test_hand_contact_switches_with_hysteresis(harness):
    q = harness.configuration()
    stand(harness, q)
    candidate = next(c for c in harness.nodes[0].stage.candidates if c.name == 'left_hand')
    on, off = candidate.force_on_n, candidate.force_off_n
    hold_ns = int(candidate.min_hold_s * 1e9)
    readings = [  # (normal force [N], ms since previous reading, left hand active after it)
        (on - 1.0, 10, False),           # below the on-threshold
        (on + 1.0, 10, True),            # switches on
        (off - 1.0, 10, True),           # below off, but within min_hold_s
        (on - 1.0, hold_ns // 1_000_000 + 10, True),  # inside the band: stays on
        (off + 1.0, 10, True),           # still inside the band
        (off - 1.0, 10, False),          # switches off
        (on + 5.0, 10, False),           # held off for min_hold_s
    ]
    for normal_n, step_ms, active in readings:
        harness.time_ns += step_ms * 1_000_000
        reading = Time(nanoseconds=harness.time_ns).to_msg()
        harness.clear()
        harness.publish_state(q, {**STANDING_LOAD_N, 'left_hand': normal_n}, reading)
        assert harness.spin_until(lambda: any(message.header.stamp == reading
                                              for message in harness.received['contacts']))
        # Wrenches and joint states travel on different topics: a joint state published
        # after the reading has been handled shows the state the reading left.
        harness.spin_for(0.02)
        after = Time(nanoseconds=harness.time_ns + 1).to_msg()
        harness.publish_state(q, {}, after)
        assert harness.spin_until(lambda: any(message.header.stamp == after
                                              for message in harness.received['contacts']))
        width = harness.last('contacts').width
        assert (width == 3) == active, (normal_n, width)


@pytest.mark.parametrize('bad_input, expected', [
    ('nan_joint', 'joint_states: joint positions contain NaN or Inf: leg_left_1_joint'),
    ('unequal_lengths', 'joint_states: 32 joint names but 31 positions'),
    ('unknown_joint', 'unknown joint names: no_such_joint'),
    ('repeated_joint', 'joint_states: joint names repeat: leg_left_1_joint'),
    ('zero_quaternion', 'quaternion of zero norm'),
    ('wrench_unknown_frame', "wrench of left_foot: frame 'no_such_frame' is not in the model "
                             '(a name of the driver? set contacts.left_foot.sensor_frame to the '
                             'URDF frame it stands for, or to universe, the world frame, for a '
                             'force given in the world)'),
    ('nan_wrench', 'left_foot wrench: wrench contains NaN or Inf'),
])
def test_bad_input_is_dropped_with_a_diagnostic(harness, bad_input, expected):
    q = harness.configuration()
    stand(harness, q)
    names = list(harness.joint_names)
    harness.clear()
    bad_stamp = harness.stamp()
    if bad_input == 'nan_joint':
        positions = [math.nan] + [0.0] * (len(names) - 1)
        harness.publish_state(q, STANDING_LOAD_N, bad_stamp, positions=positions)
    elif bad_input == 'unequal_lengths':
        harness.publish_state(q, STANDING_LOAD_N, bad_stamp, positions=[0.0] * (len(names) - 1))
    elif bad_input == 'unknown_joint':
        harness.publish_state(q, STANDING_LOAD_N, bad_stamp,
                              joint_names=names[:-1] + ['no_such_joint'])
    elif bad_input == 'repeated_joint':
        harness.publish_state(q, STANDING_LOAD_N, bad_stamp, joint_names=names[:-1] + names[:1])
    elif bad_input == 'zero_quaternion':
        zero = q.copy()
        zero[3:7] = 0.0
        harness.publish_state(zero, STANDING_LOAD_N, bad_stamp)
    elif bad_input == 'wrench_unknown_frame':
        harness.publish_state(q, STANDING_LOAD_N, bad_stamp,
                              wrench_frames={'left_foot': 'no_such_frame'})
    else:
        harness.publish_state(q, {'left_foot': math.nan, 'right_foot': 440.0}, bad_stamp)
    estimator = harness.nodes[0]
    assert harness.spin_until(lambda: expected in estimator.health.message), \
        estimator.health.message
    if bad_input in ('nan_joint', 'unequal_lengths', 'unknown_joint', 'repeated_joint'):
        # A rejected joint state produces no output: nothing carries its stamp.
        assert not any(message.header.stamp == bad_stamp
                       for message in harness.received['contacts'])
    harness.received['/diagnostics'].clear()
    estimator.publish_health()
    assert harness.spin_until(lambda: any(
        status.name == 'contact_estimator' and expected in status.message
        and status.level == b'\x01'
        for array in harness.received['/diagnostics'] for status in array.status))
    stand(harness, q)   # the node still works
    assert expected not in estimator.health.message


def estimator_reports(live: Harness) -> list:
    """Return the estimator's statuses received on /diagnostics, after one more report."""
    live.nodes[0].publish_health()
    count = len(live.received['/diagnostics'])
    assert live.spin_until(lambda: len(live.received['/diagnostics']) > count)
    return [status for array in live.received['/diagnostics'] for status in array.status
            if status.name == 'contact_estimator']


def test_a_rejection_between_good_inputs_is_reported_on_diagnostics(harness):
    # The good joint state after a bad one makes the stage OK again within milliseconds; the
    # report of that second (from the timer or the one asked for here) says what was dropped.
    q = harness.configuration()
    stand(harness, q)
    estimator = harness.nodes[0]
    harness.received['/diagnostics'].clear()
    harness.publish_state(q, STANDING_LOAD_N, positions=[math.nan] * len(harness.joint_names))
    assert harness.spin_until(lambda: estimator.dropped.rejected_total == 1)
    stand(harness, q)
    assert estimator.health.level == 0
    reports = [status for status in estimator_reports(harness) if status.level == b'\x01']
    assert len(reports) == 1
    # Said by the period's count, or (a report due in the few ms before the next good input)
    # by the stage itself.
    assert reports[0].message.startswith((
        '1 input(s) rejected since the last report; the last: joint_states: joint positions '
        'contain NaN', 'rejected input: joint_states: joint positions contain NaN'))
    assert {value.key: value.value for value in reports[0].values}['rejected_inputs'] == '1'


def test_an_internal_error_drops_the_input_and_the_node_goes_on(harness, monkeypatch):
    q = harness.configuration()
    stand(harness, q)
    read = JointStateReader.read
    failures = []

    def fail_once(reader, data):
        if not failures:
            failures.append(data)
            raise ZeroDivisionError('a defect')
        return read(reader, data)

    monkeypatch.setattr(JointStateReader, 'read', fail_once)
    estimator = harness.nodes[0]
    harness.received['/diagnostics'].clear()
    harness.publish_state(q, STANDING_LOAD_N)
    assert harness.spin_until(lambda: estimator.dropped.failed_total == 1)
    stand(harness, q)   # the node still works
    reports = estimator_reports(harness)
    errors = [index for index, status in enumerate(reports) if status.level == b'\x02']
    assert len(errors) == 1
    failed = reports[errors[0]]
    assert 'internal error' in failed.message
    assert failed.message.endswith('the last: joint_states: ZeroDivisionError: a defect')
    assert {value.key: value.value for value in failed.values}['internal_errors'] == '1'
    # The next period, without a failure, is the stage's own health again.
    later = reports[errors[0] + 1:] or estimator_reports(harness)[errors[0] + 1:]
    assert later and later[-1].level == b'\x00'


def test_a_display_output_is_built_only_while_someone_subscribes(harness):
    estimator = harness.nodes[0]
    stand(harness)
    assert harness.received['contacts/frames']
    frames, = [subscription for subscription in harness.node.subscriptions
               if subscription.topic_name == '/contacts/frames']
    harness.node.destroy_subscription(frames)
    assert harness.spin_until(lambda: not estimator.stage.wanted('contacts/frames'))
    received = []
    harness.node.create_subscription(PoseArray, 'contacts/frames', received.append, 10)
    assert harness.spin_until(lambda: estimator.stage.wanted('contacts/frames'))
    stand(harness)
    assert received and len(received[-1].poses) == 2


def test_a_urdf_that_does_not_parse_is_an_error_and_the_model_stays(harness):
    harness.publish_description('<robot name="broken"><link></robot>')
    estimator = harness.nodes[0]
    assert harness.spin_until(lambda: 'robot_description rejected' in estimator.health.message)
    assert estimator.health.level == 2
    stand(harness)


def test_contacts_in_another_frame_are_rejected(harness):
    stand(harness)
    message = harness.last('contacts')
    message.header.frame_id = 'odom'
    solver = harness.nodes[1]
    solver.feed(solver.stage.on_contacts, serialize_message(message))   # as DDS delivers it
    assert "contacts: frame_id 'odom', expected 'world'" in solver.health.message


def test_an_infeasible_contact_set_publishes_zero_radii(harness):
    # Only the left hand loaded: a 400 N ceiling cannot carry 886 N.
    stand(harness, loads={'left_foot': 0.0, 'right_foot': 0.0, 'left_hand': 100.0},
          topic='chebyshev/com_radius')
    solver = harness.nodes[1]
    assert harness.spin_until(lambda: solver.health.level == 2)
    assert 'infeasible' in solver.health.message
    assert harness.last('chebyshev/com_radius').data == 0.0


def test_lifted_off_the_ground_the_region_is_empty_and_the_margin_stops(harness):
    stand(harness)
    assert len(harness.last('region/polygon').polygon.points) >= 3
    assert harness.received['region/target_margin']
    q, lifted = harness.configuration(), dict.fromkeys(STANDING_LOAD_N, 0.0)
    harness.time_ns += 10**9   # past min_hold_s
    stand(harness, q, lifted, topic='chebyshev/com_radius')
    region = harness.nodes[2]
    # The latched polygon is the empty region now, not the last stance's.
    assert harness.last('region/polygon').polygon.points == []
    assert region.health.level == 2 and 'contact set is empty' in region.health.message
    assert harness.nodes[1].health.level == 2
    assert harness.nodes[0].health.level == 1 and \
        harness.nodes[0].health.message == 'no active contact: every sensor reads below its ' \
        'force_on_n'
    assert harness.received['region/margin'] == []
    assert harness.received['region/target_margin'] == []
    harness.time_ns += 10**9   # past the markers period
    assert publish_until(harness, lambda: harness.publish_state(q, lifted),
                         lambda: harness.received['region/markers'])
    shown = {(m.ns, m.id): m.action for m in harness.received['region/markers'][-1].markers}
    # No region, no circle, no target (the last stance's is not shown as if current).
    assert shown[('region', 0)] == shown[('chebyshev_circle', 0)] == shown[('com', 0)] == 2
    assert shown[('com', 2)] == 0   # the measured CoM is still drawn
    harness.time_ns += 10**9
    stand(harness)   # back on the ground: a margin again (stand waits for it)
    assert len(harness.last('region/polygon').polygon.points) >= 3


@contextlib.contextmanager
def lone_estimator(base_pose_type: str = 'pose_stamped', **changes):
    """Run the estimator alone, with talos.yaml and changes, once its model is loaded."""
    overrides = talos_parameters(base_pose_type=base_pose_type, **changes)
    live = Harness([lambda context: NODE_CLASSES[0](context=context,
                                                    parameter_overrides=overrides)],
                   base_pose_type=base_pose_type)
    try:
        live.publish_description()
        assert live.spin_until(lambda: live.nodes[0].stage.estimator is not None)
        yield live
    finally:
        live.close()


def test_a_joint_the_urdf_lacks_is_skipped_when_asked():
    with lone_estimator(ignore_unknown_joints=True) as live:
        names = list(live.joint_names) + ['gripper_finger_joint']
        positions = [0.0] * len(names)
        assert publish_until(live, lambda: live.publish_state(
            live.configuration(), STANDING_LOAD_N, joint_names=names, positions=positions),
            lambda: live.last('contacts') is not None and live.last('contacts').width == 2)


@pytest.mark.parametrize('depth', [5, 20])
def test_a_busy_estimator_keeps_the_newest_input_queue_depth_joint_states(depth):
    # 12 joint states come while the node is not spun (held up): it then estimates the newest
    # `depth` of them, in order; a queue deep enough loses none.
    with lone_estimator(input_queue_depth=depth) as live:
        q = live.configuration()
        assert publish_until(live, lambda: live.publish_state(q, STANDING_LOAD_N),
                             lambda: live.last('com') is not None)
        live.spin_for(0.05)
        live.clear()
        stamps = [live.stamp() for _ in range(12)]
        for stamp in stamps:
            live.publish_state(q, STANDING_LOAD_N, stamp)
        live.spin_until(lambda: len(live.received['com']) >= 12, timeout_s=1.0)
        assert [message.header.stamp for message in live.received['com']] == stamps[-depth:]


def test_a_base_pose_that_is_an_odometry_moves_the_robot():
    with lone_estimator('odometry') as live:
        q = live.configuration(base_xyz=(0.4, -0.3, STANDING_BASE_HEIGHT_M),
                               base_xyzw=(0.0, 0.0, math.sin(0.2), math.cos(0.2)))
        assert publish_until(live, lambda: live.publish_state(q, STANDING_LOAD_N),
                             lambda: live.last('com') is not None)
        com = live.last('com').point
        expected = pin.centerOfMass(live.model, live.model.createData(), q)
        assert [com.x, com.y, com.z] == pytest.approx(expected, abs=1e-9)


def test_a_namespaced_node_names_its_namespace_in_diagnostics():
    # Two robots' nodes publish on the same /diagnostics.
    live = Harness([lambda context: NODE_CLASSES[1](
        context=context, namespace='robot1', parameter_overrides=talos_parameters())])
    try:
        live.nodes[0].publish_health()
        assert live.spin_until(lambda: any(
            (status.name, status.hardware_id) == ('robot1/chebyshev_solver', '/robot1')
            for array in live.received['/diagnostics'] for status in array.status))
    finally:
        live.close()


def test_a_volatile_robot_description_is_named_as_why_the_node_waits():
    # A robot_description published volatile (a script's default QoS) never reaches the
    # transient-local subscription; the node said only "waiting for robot_description".
    live = Harness([lambda context: NODE_CLASSES[0](
        context=context, parameter_overrides=talos_parameters())])
    try:
        volatile = live.node.create_publisher(String, 'robot_description', 10)
        estimator = live.nodes[0]

        def reports():
            estimator.publish_health()
            live.spin_for(0.05)
            return [status.message for array in live.received['/diagnostics']
                    for status in array.status if status.name == 'contact_estimator']

        expected = ('waiting for robot_description; a publisher of robot_description offers '
                    'incompatible QoS (DURABILITY), so nothing comes from it: publish it '
                    'reliable and transient-local, as robot_state_publisher does')
        assert live.spin_until(lambda: expected in reports())
        volatile.publish(String(data='<robot name="never received"/>'))
        live.publish_description()   # the latched publisher's comes: the note goes
        assert live.spin_until(lambda: estimator.stage.estimator is not None)
        live.received['/diagnostics'].clear()
        assert reports()[-1] == 'waiting for joint_states'
    finally:
        live.close()


def handler_times(live: Harness) -> dict:
    """Return each node's ``handler_cpu_us.<topic>`` values received on /diagnostics so far."""
    times = {}
    for array in live.received['/diagnostics']:
        for status in array.status:
            times.setdefault(status.name, {}).update(read_handler_cpu_us(status))
    return times


def test_handler_timing_reports_each_inputs_cpu_time_while_it_is_on(harness):
    stand(harness)
    for node in harness.nodes:
        node.publish_health()
    assert harness.spin_until(lambda: len(harness.received['/diagnostics']) >= 3)
    assert not any(handler_times(harness).values())   # off by default
    for node in harness.nodes:
        assert node.set_parameters([Parameter('handler_timing', value=True)])[0].successful
    expected = {'contact_estimator': {'joint_states', 'base_pose', 'left_ankle_ft'},
                'chebyshev_solver': {'contacts', 'com'},
                'balance_region': {'contacts', 'com', 'com_target', 'chebyshev/com_radius'}}
    harness.received['/diagnostics'].clear()
    # The timers report once a second: feed the nodes until each has reported its handlers.
    assert publish_until(harness, lambda: harness.publish_state(harness.configuration(),
                                                                STANDING_LOAD_N),
                         lambda: all(topics <= set(handler_times(harness).get(name, {}))
                                     for name, topics in expected.items()), timeout_s=10.0)
    for name, topics in expected.items():
        for topic in topics:
            assert 0.0 < handler_times(harness)[name][topic] < 1e6, (name, topic)

    def report_all() -> dict:
        harness.received['/diagnostics'].clear()
        for node in harness.nodes:
            node.publish_health()
        assert harness.spin_until(lambda: len(harness.received['/diagnostics']) >= 3)
        return handler_times(harness)
    harness.spin_for(0.2)   # the last inputs handled
    report_all()
    assert not any(report_all().values())   # a period without input times nothing
    for node in harness.nodes:
        assert node.set_parameters([Parameter('handler_timing', value=False)])[0].successful
    stand(harness)
    assert not any(report_all().values())


def test_invalid_parameter_update_is_rejected_and_changes_nothing(harness):
    estimator = harness.nodes[0]
    before = estimator.get_parameter('contacts.left_foot.force_off_n').value
    result = estimator.set_parameters([Parameter('contacts.left_foot.force_off_n',
                                                 value=100.0)])[0]
    assert not result.successful
    assert 'must be below force_on_n' in result.reason
    assert estimator.get_parameter('contacts.left_foot.force_off_n').value == before
    result = estimator.set_parameters([Parameter('contacts.left_foot.friction', value=-1.0)])[0]
    assert not result.successful
    assert 'friction' in result.reason
    result = estimator.set_parameters([Parameter('contacts.left_foot.friction', value=0.4)])[0]
    assert result.successful
    assert estimator.stage.candidates[0].friction == 0.4
    result = estimator.set_parameters([Parameter('world_frame', value='odom')])[0]
    assert not result.successful
    solver = harness.nodes[1]
    result = solver.set_parameters([Parameter('max_solve_rate', value=-1.0)])[0]
    assert not result.successful and 'max_solve_rate out of range' in result.reason
    assert solver.set_parameters([Parameter('max_solve_rate', value=100.0)])[0].successful
    assert solver.stage.solve_rate.max_rate_hz == 100.0
    assert solver.set_parameters([Parameter('contact_tolerance', value=0.004)])[0].successful
    assert solver.stage.contact_tolerance == 0.004


def test_parameters_have_descriptors_with_units_and_ranges(harness):
    region = harness.nodes[2]
    described: ParameterDescriptor = region.describe_parameter('precision')
    assert '[m]' in described.description
    assert described.floating_point_range[0].from_value > 0.0
    assert harness.nodes[0].describe_parameter('contacts.names').read_only
    depth: ParameterDescriptor = harness.nodes[1].describe_parameter('input_queue_depth')
    assert depth.read_only and depth.type == ParameterType.PARAMETER_INTEGER
    assert (depth.integer_range[0].from_value, depth.integer_range[0].to_value) == (1, 10000)


def test_markers_follow_fig_2_and_never_carry_nan(harness):
    stand(harness)
    q = harness.configuration()
    loads = {**STANDING_LOAD_N, 'left_hand': 100.0}
    harness.time_ns += 10**9   # past min_hold_s and the markers period
    assert publish_until(harness, lambda: harness.publish_state(q, loads),
                         lambda: any(m.ns == 'contacts' and m.action == 3
                                     for array in harness.received['region/markers']
                                     for m in array.markers))
    for array in harness.received['region/markers']:
        for marker in array.markers:
            values = [marker.pose.position.x, marker.pose.position.y, marker.pose.position.z,
                      marker.scale.x] + [v for p in marker.points for v in (p.x, p.y, p.z)]
            assert all(math.isfinite(v) for v in values)
            assert marker.pose.orientation.w == 1.0
            if marker.ns == 'region' and marker.action == 0:
                assert (marker.points[0].x, marker.points[0].y) == (marker.points[-1].x,
                                                                    marker.points[-1].y)
    last = {(m.ns, m.id): m for m in harness.received['region/markers'][-1].markers}
    colours = {marker_id: (last[('com', marker_id)].color.r, last[('com', marker_id)].color.g,
                           last[('com', marker_id)].color.b) for marker_id in (0, 2)}
    assert colours[0][1] > max(colours[0][0], colours[0][2])   # target green
    assert colours[2][2] > max(colours[2][0], colours[2][1])   # measured blue
    assert ('com', 1) in last and last[('com', 1)].action == 2  # no commanded CoM: deleted


def statuses(live: Harness, name: str) -> list:
    """Return the statuses of node ``name`` received on /diagnostics so far."""
    return [status for array in live.received['/diagnostics'] for status in array.status
            if status.name == name]


def test_a_rejected_robot_description_stays_reported_until_a_valid_one_comes(harness):
    # Its ERROR was the stage's health, which the next joint state made OK within
    # milliseconds; a latched input is not sent again, so nothing said it any more.
    q = harness.configuration()
    stand(harness, q)
    estimator, solver = harness.nodes[0], harness.nodes[1]
    harness.publish_description('<robot name="broken"><link></robot>')
    assert harness.spin_until(lambda: 'robot_description' in estimator.stage.rejected_latched
                              and 'robot_description' in solver.stage.rejected_latched)
    harness.received['/diagnostics'].clear()
    # Sensors at 500 Hz (as fast as this loop goes) across three of the nodes' 1 Hz reports:
    # more than 2 s after the rejection.
    deadline = time.monotonic() + 60.0
    while min(len(statuses(harness, name)) for name in ('contact_estimator', 'chebyshev_solver')
              ) < 3 and time.monotonic() < deadline:
        harness.publish_state(q, STANDING_LOAD_N)
        harness.spin_for(0.002)
    assert estimator.health.level == 0, estimator.health.message   # the stage is OK again
    for name in ('contact_estimator', 'chebyshev_solver'):
        reports = statuses(harness, name)
        assert len(reports) >= 3, name
        for status in reports:
            values = {value.key: value.value for value in status.values}
            assert status.level in (b'\x01', b'\x02'), (name, status.message)
            reason = values['rejected_robot_description']
            assert reason.startswith('the URDF does not parse'), reason
            assert 'robot_description' in status.message and reason in status.message
            assert values['rejected_inputs'] == '1', (name, values)
    harness.publish_description()   # the valid one again: the model in use
    assert harness.spin_until(lambda: 'robot_description' not in estimator.stage.rejected_latched)
    harness.received['/diagnostics'].clear()
    stand(harness, q)
    report = estimator_reports(harness)[-1]
    values = {value.key: value.value for value in report.values}
    assert report.level == b'\x00', report.message
    assert 'rejected_robot_description' not in values
    assert values['rejected_inputs'] == '1'
