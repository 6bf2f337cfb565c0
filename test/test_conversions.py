# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""msg_conversions against rclpy and rosbags messages, and the parameter checks they rely on."""

import math
import re

from balance_monitor.core.contact import Contact
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.params.parameter_file import ParameterFile, read_parameter_file
from balance_monitor.params.specs import (bundled_config, ConfigError, contact_candidates,
                                          ESTIMATOR_PARAMETERS, ParameterFileError,
                                          SOLVER_PARAMETERS, stage_values)
from balance_monitor.params.topic_names import namespace_name, resolve_topic
from balance_monitor.pipeline.health import DroppedInputs, ERROR, Health, OK, STALE, WARN
from balance_monitor.pipeline.region_tracker import RegionTracker
from balance_monitor.robot.contact_estimator import ContactSwitch
from geometry_msgs.msg import PoseArray
from helpers import quaternion
from msg_conversions.common import MessageError, Stamp
from msg_conversions.contacts import (contact_frames, contacts_from_cloud, contacts_to_cloud,
                                      FLOAT_FIELDS, INDEX_FIELD, read_contacts)
from msg_conversions.diagnostics import diagnostic_array, handler_cpu_values, read_handler_cpu_us
from msg_conversions.factory import RclpyFactory
from msg_conversions.region import MarkerBuilder, MarkerScene
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.serialization import deserialize_message, serialize_message
from ros_harness import TALOS_CONFIG
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import PointCloud2, PointField
from visualization_msgs.msg import MarkerArray

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
CONTACTS = (
    Contact('left', (0.1, 0.2, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0),
    Contact('hand', (0.5, 0.0, 1.0), tuple(quaternion((0.0, 1.0, 0.0), -math.pi / 2)), 0.5,
            0.0, 0.0, 300.0),
)
NAMES = ['left', 'a', 'b', 'hand']
CLOUD = 'sensor_msgs/msg/PointCloud2'
MARKERS = 'visualization_msgs/msg/MarkerArray'


def test_the_contacts_cloud_is_the_message_rclpy_and_rosbags_read():
    data = contacts_to_cloud(Stamp(12, 345), 'world', CONTACTS, (0, 3))
    message = deserialize_message(data, PointCloud2)
    assert message.point_step == 92 and message.header.stamp.nanosec == 345
    assert [field.name for field in message.fields] == [*FLOAT_FIELDS, INDEX_FIELD]
    assert contacts_from_cloud(message, NAMES) == (CONTACTS, (0, 3))
    message = TYPESTORE.deserialize_cdr(data, CLOUD)
    # Byte for byte what rosbags writes (rclpy leaves the padding bytes unset).
    assert bytes(TYPESTORE.serialize_cdr(message, CLOUD)) == data
    assert contacts_from_cloud(message, NAMES) == (CONTACTS, (0, 3))
    reading = read_contacts(data, tuple(NAMES))
    assert (reading.stamp, reading.frame_id) == (Stamp(12, 345), 'world')
    assert (reading.contacts, reading.indices) == (CONTACTS, (0, 3))


def test_the_contact_frames_are_the_pose_array_rosbags_writes():
    data = contact_frames(Stamp(3, 4), 'world', CONTACTS)
    message = TYPESTORE.deserialize_cdr(data, 'geometry_msgs/msg/PoseArray')
    assert bytes(TYPESTORE.serialize_cdr(message, 'geometry_msgs/msg/PoseArray')) == data
    assert message.header.frame_id == 'world' and message.header.stamp.nanosec == 4
    for pose, contact in zip(deserialize_message(data, PoseArray).poses, CONTACTS, strict=True):
        assert (pose.position.x, pose.position.y, pose.position.z) == contact.position_m
        assert (pose.orientation.x, pose.orientation.y, pose.orientation.z,
                pose.orientation.w) == contact.orientation_xyzw
    assert deserialize_message(contact_frames(Stamp(0, 0), 'w', ()), PoseArray).poses == []


def other_writers_cloud() -> PointCloud2:
    """Return the contacts as another tool may write them: fields reordered, points padded."""
    names = [INDEX_FIELD] + list(reversed(FLOAT_FIELDS))
    dtype = np.dtype({'names': names, 'formats': ['<u4'] + ['<f8'] * len(FLOAT_FIELDS),
                      'offsets': [0] + [8 + 8 * i for i in range(len(FLOAT_FIELDS))],
                      'itemsize': 112})
    points = np.zeros(len(CONTACTS), dtype=dtype)
    for row, (contact, index) in enumerate(zip(CONTACTS, (0, 3))):
        values = (*contact.position_m, *contact.orientation_xyzw, contact.friction,
                  contact.half_length_m, contact.half_width_m, contact.max_normal_force_n)
        points[row][INDEX_FIELD] = index
        for name, value in zip(FLOAT_FIELDS, values):
            points[row][name] = value
    message = PointCloud2(height=1, width=len(CONTACTS), point_step=112,
                          row_step=112 * len(CONTACTS), data=points.tobytes(), is_dense=True)
    message.header.frame_id = 'world'
    message.fields = [PointField(name=name, offset=dtype.fields[name][1],
                                 datatype=6 if name == INDEX_FIELD else 8, count=1)
                      for name in names]
    return message


def test_a_cloud_laid_out_by_another_writer_reads_the_same():
    # The readers must go by the field descriptions, not by this package's own layout.
    message = other_writers_cloud()
    assert contacts_from_cloud(message, NAMES) == (CONTACTS, (0, 3))
    reading = read_contacts(serialize_message(message), tuple(NAMES))
    assert (reading.contacts, reading.indices) == (CONTACTS, (0, 3))


def rejected(message: PointCloud2, reason: str) -> None:
    """Check that both readers reject a cloud, the message object and its bytes, for reason."""
    with pytest.raises(MessageError, match=reason):
        contacts_from_cloud(message)
    with pytest.raises(MessageError, match=reason):
        read_contacts(serialize_message(message))


def test_a_cloud_without_a_field_with_nan_or_too_short_is_rejected():
    message = other_writers_cloud()
    message.fields = [field for field in message.fields if field.name != 'friction']
    rejected(message, 'contacts: missing fields friction')
    message = other_writers_cloud()
    data = bytearray(message.data)
    friction = next(field.offset for field in message.fields if field.name == 'friction')
    data[friction:friction + 8] = np.float64(math.nan).tobytes()   # the first contact's
    message.data = bytes(data)
    rejected(message, 'contacts: contact_0: NaN or Inf in friction')
    message.data = bytes(data[:-4])
    rejected(message, 'contacts: 220 data bytes for 2 points')
    data = contacts_to_cloud(Stamp(0, 0), 'world', CONTACTS, (0, 1))
    for size in (3, 20, len(data) - 1):
        with pytest.raises(MessageError, match=rf'contacts: truncated message \({size} bytes'):
            read_contacts(data[:size])


@pytest.mark.parametrize('offset, step', [
    (2**31 - 1, 112), (2**31, 112), (2**32 - 8, 112), (108, 112), (0, 2**31), (0, 2**32 - 1)])
def test_a_field_past_the_point_or_a_wild_point_step_is_rejected_not_read(offset, step):
    # A field offset past the point made numpy read outside the data: the process crashed
    # (a segmentation fault, found by fuzzing the bytes); a wild point_step raised ValueError.
    message = other_writers_cloud()
    friction = next(field for field in message.fields if field.name == 'friction')
    friction.offset = offset
    message.point_step = step
    reason = (f'contacts: fields friction end past point_step {step}' if step == 112 else
              f'contacts: point_step {step} is not between the 92 bytes of the fields and '
              f'{2**31 - 1}')
    rejected(message, re.escape(reason))


def test_markers_are_what_rosbags_writes_and_carry_no_nan():
    polygon = PolygonComputer().compute(CONTACTS[:1], 60.0, 9.81)
    builder = MarkerBuilder('wörld')
    scene = MarkerScene(polygon, CONTACTS, np.array([0.1, 0.2, 0.9]),
                        np.array([0.1, 0.2, 0.9]), None, 0.02)
    first = builder.build(Stamp(1, 500), scene)
    second = builder.build(Stamp(2, 0), scene)
    message = TYPESTORE.deserialize_cdr(first, MARKERS)
    assert bytes(TYPESTORE.serialize_cdr(message, MARKERS)) == first   # byte for byte
    assert deserialize_message(first, MarkerArray).markers[3].points[4].y == \
        message.markers[3].points[4].y
    assert [m.action for m in message.markers if m.ns == 'contacts'][0] == 3   # DELETEALL
    assert all(m.action != 3 for m in deserialize_message(second, MarkerArray).markers)
    assert {(m.ns, m.id, m.type) for m in message.markers} == {
        ('contacts', 0, 4), ('region', 0, 4), ('chebyshev_circle', 0, 4), ('contacts', 1, 2),
        ('com', 0, 2), ('com', 1, 2), ('com', 2, 2)}
    assert all(m.header.frame_id == 'wörld' and m.header.stamp.nanosec == 500 and
               m.lifetime.sec == 1 for m in message.markers)
    assert next(m for m in message.markers if m.ns == 'com' and m.id == 1).action == 2   # none
    for marker in message.markers:
        values = [v for p in marker.points for v in (p.x, p.y, p.z)]
        assert all(math.isfinite(v) for v in values)
    circle = next(m for m in message.markers if m.ns == 'chebyshev_circle')
    radii = [math.hypot(p.x - 0.1, p.y - 0.2) for p in circle.points]
    assert radii == pytest.approx([0.02] * len(radii))
    region = next(m for m in message.markers if m.ns == 'region')
    assert len(region.points) == len(polygon.vertices_m) + 1   # closed
    assert (region.points[0].x, region.points[0].y) == tuple(polygon.vertices_m[0])


def test_hysteresis_needs_both_thresholds_and_the_hold_time():
    candidate = contact_candidates(read_parameter_file(TALOS_CONFIG, 'x').__getitem__)[2]
    switch = ContactSwitch(candidate)
    on, off, hold = candidate.force_on_n, candidate.force_off_n, candidate.min_hold_s
    assert switch.update(on, 0.0) and switch.active
    assert not switch.update(0.0, hold / 2)            # held
    assert not switch.update((on + off) / 2, hold * 2)  # inside the band
    assert switch.update(off - 0.1, hold * 2) and not switch.active


def test_hysteresis_does_not_hold_a_contact_when_time_goes_back():
    # A looping `balance-monitor play`, or a simulation reset: the stamps start again.
    candidate = contact_candidates(read_parameter_file(TALOS_CONFIG, 'x').__getitem__)[2]
    switch = ContactSwitch(candidate)
    assert switch.update(candidate.force_on_n, 8.0) and switch.active
    assert switch.update(0.0, 0.01) and not switch.active   # not held until 8.05 s
    assert not switch.update(candidate.force_on_n, 0.02)   # the hold counts from 0.01 s


def test_region_is_recomputed_only_beyond_the_tolerance():
    tracker = RegionTracker(PolygonComputer(), contact_tolerance=1e-3)
    assert tracker.update(CONTACTS[:1], 60.0, 9.81)
    moved = Contact('left', (0.1005, 0.2, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
    assert not tracker.update((moved,), 60.0, 9.81)
    far = Contact('left', (0.102, 0.2, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
    assert tracker.update((far,), 60.0, 9.81)
    assert tracker.update((far,), 61.0, 9.81)           # the weight changed


@pytest.mark.parametrize('angle_rad, recomputed', [(0.9e-3, False), (1.1e-3, True)])
def test_region_is_recomputed_when_a_contact_turns_beyond_the_tolerance(angle_rad, recomputed):
    tracker = RegionTracker(PolygonComputer(), contact_tolerance=1e-3)
    assert tracker.update(CONTACTS[:1], 60.0, 9.81)
    turned = Contact('left', (0.1, 0.2, 0.0), quaternion((1.0, 1.0, 0.0), angle_rad), 0.7, 0.1,
                     0.05, 1500.0)
    assert tracker.update((turned,), 60.0, 9.81) == recomputed
    # -q is the same rotation as q.
    same = Contact('left', (0.1, 0.2, 0.0), tuple(-value for value in turned.orientation_xyzw),
                   0.7, 0.1, 0.05, 1500.0)
    assert not tracker.update((same,), 60.0, 9.81)


@pytest.mark.parametrize('changes, message', [
    ({'contacts.left_foot.frame': ''}, "'contacts.left_foot.frame': required"),
    ({'contacts.left_foot.half_width': 0.0}, 'both 0'),
    ({'contacts.left_foot.activation': 'sometimes'}, "expected 'always' or 'force'"),
    ({'contacts.left_foot.wrench_topic': ''}, "required when activation is 'force'"),
    ({'contacts.left_foot.wrench_topic': 'left ankle'}, "'left ankle' is not a ROS topic name"),
    ({'contacts.left_foot.wrench_topic': 'ft/6_axis'}, 'not a ROS topic name'),
    ({'contacts.left_foot.wrench_topic': 'ft//left'}, 'not a ROS topic name'),
    ({'contacts.left_foot.wrench_topic': '/joint_states'}, 'a topic of balance_monitor itself'),
    ({'contacts.left_foot.wrench_topic': 'region/margin'}, 'a topic of balance_monitor itself'),
    ({'contacts.left_foot.friction': math.nan}, 'must be finite'),
    ({'contacts.left_foot.friction': 'high'}, 'expected a number'),
    ({'contacts.left_foot.surface_normal': [0.0, 1e-9, 0.0]},
     r"'contacts.left_foot.surface_normal': \[0.0, 1e-09, 0.0\] is too short"),
    ({'contacts.left_foot.surface_normal': [0.0, 1.0]}, 'expected 3 finite numbers'),
    ({'contacts.names': ['left_foot', 'left_foot']}, 'names repeat'),
    ({'contacts.names': ['left.foot']}, 'not a valid name'),
])
def test_invalid_contact_parameters_name_the_parameter(changes, message):
    values = read_parameter_file(TALOS_CONFIG, 'x')
    values.update(changes)
    with pytest.raises(ConfigError, match=message):
        contact_candidates(values.__getitem__)


def test_solver_name_and_base_pose_type_are_checked():
    with pytest.raises(ConfigError, match="expected 'daqp', 'highs' or 'osqp'"):
        stage_values(SOLVER_PARAMETERS, {'solver': 'cplex'}.__getitem__)
    with pytest.raises(ConfigError, match="parameter 'base_pose_type': expected 'pose_stamped' "
                                          "or 'odometry', got 'tf'"):
        stage_values(ESTIMATOR_PARAMETERS, {'base_pose_type': 'tf'}.__getitem__)


@pytest.mark.parametrize('depth, message', [
    (0, r"'input_queue_depth': 0 is outside \[1, 10000\]"),
    (2.0, "'input_queue_depth': expected an integer, got 2.0"),
    (True, "'input_queue_depth': expected an integer, got True"),
])
def test_the_input_queue_depth_is_a_positive_integer(depth, message):
    with pytest.raises(ConfigError, match=message):
        stage_values(SOLVER_PARAMETERS, {'input_queue_depth': depth}.__getitem__)
    assert stage_values(SOLVER_PARAMETERS, {'input_queue_depth': 7}.__getitem__)[
        'input_queue_depth'] == 7


def test_wrench_topics_of_every_ros_form_are_taken():
    for topic in ('left_ankle_ft', '/robot/ft/left_ankle', '~/ft', 'ft_6'):
        values = {**read_parameter_file(TALOS_CONFIG, 'x'),
                  'contacts.left_foot.wrench_topic': topic}
        assert contact_candidates(values.__getitem__)[0].wrench_topic == topic


@pytest.mark.parametrize('name, namespace, full', [
    ('joint_states', '/', '/joint_states'),
    ('joint_states', '/talos', '/talos/joint_states'),
    ('/sensors/left_ankle', '/talos', '/sensors/left_ankle'),
    ('~/ft', '/talos', '/talos/contact_estimator/ft'),
    ('~/ft', '/', '/contact_estimator/ft'),
])
def test_topics_resolve_as_ros_resolves_them(name, namespace, full):
    assert resolve_topic(name, namespace, 'contact_estimator') == full


def test_namespaces_take_every_form_and_nothing_else():
    assert [namespace_name(text) for text in ('', '/', 'talos', '/talos/', '/a/b')] == \
        ['/', '/', '/talos', '/talos', '/a/b']
    for bad in ('ta los', '//talos', '/9a', 'a//b'):
        with pytest.raises(ValueError, match='is not a ROS namespace'):
            namespace_name(bad)


def test_world_frame_is_required():
    with pytest.raises(ConfigError, match="'world_frame': required"):
        stage_values(SOLVER_PARAMETERS, {'world_frame': ''}.__getitem__)


@pytest.mark.parametrize('content, reason', [
    ('/**:\n  parameters: {}\n', "section '/**' has no ros__parameters mapping"),
    ('- a list\n', 'not a ROS 2 parameter file (expected a mapping)'),
    # PyYAML's own text spans four lines: one line, with where.
    ('/**:\n  ros__parameters: [\n', 'not valid YAML: expected the node content, but found '
     "'<stream end>' (line 3, column 1)"),
    ('a: b: c\n', 'not valid YAML: mapping values are not allowed here (line 1, column 5)'),
    (b'\xff\xfe', 'cannot read the parameter file: not UTF-8 text'),
    (None, 'cannot read the parameter file: No such file or directory'),
])
def test_parameter_file_errors_are_one_line_naming_the_file(tmp_path, content, reason):
    path = tmp_path / 'params.yaml'
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    with pytest.raises(ParameterFileError) as error:
        read_parameter_file(path, 'x')
    assert str(error.value) == f'{path}: {reason}'
    assert isinstance(error.value, ConfigError)   # what the replay and the nodes catch


def test_parameters_the_nodes_do_not_declare_are_named_with_the_likely_fix(tmp_path):
    # rclpy drops them without a word: the default stays in place.
    path = tmp_path / 'params.yaml'
    path.write_text(
        '/**:\n  ros__parameters:\n    use_sim_time: false\n    precison: 0.002\n'
        '    qos_overrides: {/joint_states: {subscription: {depth: 10}}}\n'
        '    contacts:\n      names: [left_foot]\n'
        '      left_foot: {frame: sole, frition: 0.5, friction: 0.5}\n'
        '      left_fot: {friction: 0.5}\n'
        '      right_hand: {frame: palm, friction: 0.5}\n'
        'contact_estimator:\n  ros__parameters:\n    mass: 90.0\n    max_rate: 250.0\n'
        '/balance_region:\n  ros__parameters:\n    markers_hz: 10.0\n'
        'robot_state_publisher:\n  ros__parameters:\n    publish_frequency: 10.0\n')
    assert ParameterFile(path).undeclared() == [
        '/**: precison: no balance_monitor node has this parameter (did you mean precision?)',
        '/**: contacts.left_foot.frition: no balance_monitor node has this parameter (did you '
        'mean contacts.left_foot.friction?)',
        '/**: contacts.left_fot.friction: left_fot is not in contacts.names (did you mean '
        'left_foot?)',
        # A whole contact left out of the list: once, and no name to suggest.
        '/**: contacts.right_hand.* (2 parameters): right_hand is not in contacts.names',
        'contact_estimator: mass: contact_estimator has no such parameter (chebyshev_solver '
        'and balance_region have it: set it in /** or in their sections)',
        '/balance_region: markers_hz: balance_region has no such parameter (did you mean '
        'markers_rate?)']
    assert ParameterFile(bundled_config('talos.yaml')).undeclared() == []


def test_parameters_the_nodes_must_agree_on_are_named_where_a_file_sets_them_apart(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text(bundled_config('talos.yaml').read_text() + (
        'chebyshev_solver:\n  ros__parameters:\n    mass: 80.0\n    world_frame: odom\n'
        'balance_region:\n  ros__parameters:\n    mass: 90.0\n    gravity: -1.0\n'))
    assert ParameterFile(path).disagreeing() == [
        "world_frame differs between the nodes (contact_estimator: 'world', chebyshev_solver: "
        "'odom', balance_region: 'world'): each node refuses the contacts and points the "
        'others publish',
        'mass differs between the nodes (chebyshev_solver: 80.0, balance_region: 90.0): the '
        "solver's radius and the region's polygon are then of different robots"]
    # The invalid gravity is the region's own check's to name (read_config, then the node).
    assert ParameterFile(path).warnings() == ParameterFile(path).disagreeing()
    assert ParameterFile(bundled_config('talos.yaml')).disagreeing() == []


SECTION_FORMS = [
    '/robot1/contact_estimator', '/**/contact_estimator', '/*/contact_estimator',
    'robot1/contact_estimator', 'contact_estimator', '/contact_estimator', '/**', '/*',
    '/robot1/*', '/robot1/**', '/robot2/contact_estimator', '/**/chebyshev_solver']


@pytest.mark.parametrize('namespace', ['/', '/robot1'])
@pytest.mark.parametrize('form', SECTION_FORMS + ['nested'])
def test_the_sections_a_node_gets_from_a_file_are_those_rclpy_gives_it(tmp_path, namespace,
                                                                       form):
    # The replay and check-config read the file themselves: they took /** and the bare node
    # name whatever the namespace, the node's own section last whatever the order.
    path = tmp_path / 'params.yaml'
    section = '\n'.join(['robot1:', '  contact_estimator:', '    ros__parameters:',
                         '      friction_x: 1.0']) if form == 'nested' else \
        f'{form}:\n  ros__parameters:\n    friction_x: 1.0'
    # A later section wins: one for every node first, then the section tried.
    path.write_text('/**:\n  ros__parameters:\n    friction_x: 0.5\n' + section + '\n')
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(path)])
    try:
        node = rclpy.create_node('contact_estimator', namespace=namespace, context=context)
        given = node.declare_parameter('friction_x', 0.0).value
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert read_parameter_file(path, 'contact_estimator', namespace)['friction_x'] == given


RCL_SCALARS = [
    '1e-3', '1.0e-3', '1E3', '.5', '+1.5', '5.', '1_000.0', '0x10', '-0x10', '0X1F', '010', '08',
    '+5', '9223372036854775808', '-9223372036854775809', '1e400', '1e-400', '1e-310', '0e5',
    '-0.0', '0x1p3', '-0x1.8p-2', '0x1p-1080', 'inf', '-inf', 'Infinity', 'nan', 'NaN', '.inf',
    '-.inf', '+.inf', '.Inf', '.nan', '.NAN', 'true', 'True', 'TRUE', 'tRue', 'yes', 'on', 'y',
    'N', 'off', 'NO', "'1.0'", '"true"', '~', 'abc', 'deadbeef', '0x', '0b101', '0o17', '1,5']


def test_a_parameter_files_scalars_are_typed_as_rcl_types_them(tmp_path):
    # PyYAML read 1e-3 as the string '1e-3' (YAML 1.1 wants a dot): precision: 1e-3, valid for
    # the node, was refused by the replay and check-config.
    path = tmp_path / 'params.yaml'
    path.write_text('/**:\n  ros__parameters:\n' + ''.join(
        f'    v{index}: {text}\n' for index, text in enumerate(RCL_SCALARS)))
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(path)])
    try:
        node = rclpy.create_node('reader', context=context,
                                 automatically_declare_parameters_from_overrides=True)
        given = [node.get_parameter(f'v{index}').value for index in range(len(RCL_SCALARS))]
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    read = read_parameter_file(path, 'reader')
    for index, text in enumerate(RCL_SCALARS):
        value = read[f'v{index}']
        assert type(value) is type(given[index]), (text, value, given[index])
        assert value == given[index] or math.isnan(value) and math.isnan(given[index]), text


def test_a_later_section_wins_as_with_rclpy(tmp_path):
    path = tmp_path / 'params.yaml'
    path.write_text('contact_estimator:\n  ros__parameters:\n    max_rate: 100.0\n'
                    '/**:\n  ros__parameters:\n    max_rate: 200.0\n')
    assert read_parameter_file(path, 'contact_estimator')['max_rate'] == 200.0
    assert read_parameter_file(path, 'contact_estimator', '/robot1')['max_rate'] == 200.0


def test_handler_cpu_times_are_written_in_us_a_message_by_topic_and_read_back():
    values = handler_cpu_values({'joint_states': [4, 100_000], 'chebyshev/com_radius': [1, 5_550]})
    assert values == {'handler_cpu_us.chebyshev/com_radius': '5.5',
                      'handler_cpu_us.joint_states': '25.0'}
    factory = RclpyFactory()
    array = diagnostic_array(factory, Stamp(1, 0), 'contact_estimator', '',
                             Health(OK, 'fine', {'com_m': '0 0 1', **values}))
    assert read_handler_cpu_us(array.status[0]) == {'chebyshev/com_radius': 5.5,
                                                    'joint_states': 25.0}
    assert read_handler_cpu_us(diagnostic_array(factory, Stamp(1, 0), 'x', '',
                                                Health(OK, 'fine')).status[0]) == {}


def test_dropped_inputs_are_reported_once_and_never_hide_a_worse_state():
    dropped = DroppedInputs()
    dropped.reject('joint_states: bad')
    dropped.reject('base_pose: worse')
    # An OK stage becomes WARN with the count and the last reason, once.
    report = dropped.report(Health(OK, '2 active contacts', {'com_m': '0 0 1'}))
    assert (report.level, report.message) == (
        WARN, '2 input(s) rejected since the last report; the last: base_pose: worse')
    assert report.values == {'com_m': '0 0 1', 'rejected_inputs': '2', 'internal_errors': '0'}
    assert dropped.report(Health(OK, 'fine')).message == 'fine'
    # A stage that says something more pressing keeps its words.
    dropped.reject('joint_states: bad')
    stale = dropped.report(Health(STALE, 'waiting for robot_description'))
    assert (stale.level, stale.message) == (STALE, 'waiting for robot_description')
    assert stale.values['rejected_inputs'] == '3'
    # A failure is an ERROR, whatever the stage says.
    dropped.fail('com: ZeroDivisionError: x')
    failed = dropped.report(Health(WARN, 'old base_pose'))
    assert failed.level == ERROR and failed.message.endswith('com: ZeroDivisionError: x')
    assert failed.values['internal_errors'] == '1'
