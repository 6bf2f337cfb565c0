# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor sim``: the monitor's stages in the loop of the MuJoCo simulation.

The monitor's verdicts are checked against the simulator's own ground truth: the fall
(decided from MuJoCo's state alone) and the true CoM. Each scene is simulated once per
module (MuJoCo is deterministic) and the assertions share the runs.
"""

from dataclasses import replace
import json
import math
from pathlib import Path

from balance_monitor.bag.files import open_rosbag2
from balance_monitor.bag.replay import Replay
from balance_monitor.bag.sim_bag import jazzy_typestore
from balance_monitor.cli.main import main
from balance_monitor.core.contact import Contact
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.params.specs import contact_candidates
from balance_monitor.robot.robots import TALOS_SENSOR_FRAMES
from balance_monitor.sim import load_scene
from balance_monitor.sim.messages import FrameEncoder
from balance_monitor.sim.simulation import SensorFrame, SensorWrench
from balance_monitor.tools.sim_plots import snapshot_indices
from balance_monitor.tools.simulate import simulate
import numpy as np
import pytest
from rosbags.interfaces import QosDurability
import yaml

REPOSITORY = Path(__file__).resolve().parents[1]
SCENES = REPOSITORY / 'config' / 'sim'
FALLING = ('flat_tip', 'slope_wall', 'low_friction_wall')
# The scenes whose region friction limits where the CoM leaves it (the others' may be too).
FRICTION_LIMITED = ('low_friction_wall',)
# Where the region's geometry limits it, the CoM at the first negative margin is this close
# to the CoM at the fall [m]; where friction does, the gap between the monitor's region and
# the surfaces' mu region plus this.
GEOMETRY_TOLERANCE_M = 0.02
FRICTION_TOLERANCE_M = 0.01
# No margin above SAFE_MARGIN_M is followed by a fall within SAFE_WARNING_S.
SAFE_MARGIN_M = 0.005
SAFE_WARNING_S = 0.2


def _horizontal(a, b) -> float:
    return float(math.hypot(a[0] - b[0], a[1] - b[1]))


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """Return a folder for the bags of the module."""
    return tmp_path_factory.mktemp('sim_bags')


@pytest.fixture(scope='module')
def flat_tip(bags):
    """Return flat_tip's whole run, with its bag."""
    return simulate(SCENES / 'flat_tip.yaml', out=bags / 'flat_tip'), bags / 'flat_tip'


@pytest.fixture(scope='module', params=FALLING)
def falling(request):
    """Return a falling scene's name and its whole run."""
    name = request.param
    if name == 'flat_tip':
        return name, request.getfixturevalue('flat_tip')[0]
    return name, simulate(SCENES / f'{name}.yaml')


@pytest.fixture(scope='module')
def tracking():
    """Return the whole run of slope_wall_track."""
    return simulate(SCENES / 'slope_wall_track.yaml')


def _first_negative(outcome) -> int:
    negative = np.flatnonzero(outcome.trace.margin_m < 0.0)
    assert len(negative), 'the measured margin never went negative'
    return int(negative[0])


def _fall_index(outcome) -> int:
    times = outcome.result.times_s
    return min(int(np.searchsorted(times, outcome.result.fall.time_s - 1e-9)), len(times) - 1)


def _friction_gap_m(outcome, index: int) -> float:
    """Return how far the surfaces' mu region reaches past the monitor's, at a frame's CoM."""
    scene, region = outcome.result.scene, outcome.trace.region_at(index)
    surfaces = {surface.name: surface.friction for surface in scene.surfaces}
    mu = {placement.name: surfaces[placement.surface] for placement in scene.contacts}
    contacts = [Contact(contact.name, contact.position_m, contact.orientation_xyzw,
                        mu[contact.name], contact.half_length_m, contact.half_width_m,
                        contact.max_normal_force_n) for contact in region.contacts]
    computer = PolygonComputer(precision_m=1e-4)
    polygon = computer.compute(contacts, region.mass_kg, region.gravity_mps2)
    monitor = computer.compute(region.contacts, region.mass_kg, region.gravity_mps2)
    com = outcome.trace.com_m[index, :2]
    return signed_distance_m(polygon, com) - signed_distance_m(monitor, com)


@pytest.mark.slow
def test_margin_goes_negative_before_the_physical_fall(falling):
    name, outcome = falling
    fall = outcome.result.fall
    assert fall is not None, f'{name}: no fall'
    first = _first_negative(outcome)
    times = outcome.trace.times_s
    assert times[first] <= fall.time_s
    assert outcome.report['lead_time_s'] == pytest.approx(fall.time_s - times[first], abs=1e-4)
    truth = outcome.result.measured_com_m
    travel = _horizontal(truth[first], truth[_fall_index(outcome)])
    gap = max(_friction_gap_m(outcome, first), 0.0)
    assert outcome.report['friction']['gap_m'] == pytest.approx(gap, abs=1e-6)
    # Friction limits the region where mu's reaches beyond the monitor's (the polygons are
    # computed to 0.1 mm).
    limited = gap > 0.001
    assert outcome.report['friction']['limited'] == limited
    assert limited or name not in FRICTION_LIMITED
    tolerance = gap + FRICTION_TOLERANCE_M if limited else GEOMETRY_TOLERANCE_M
    assert travel <= tolerance, (f'{name}: the CoM moved {travel * 1e3:.1f} mm from the first '
                                 f'negative margin to the fall (at most {tolerance * 1e3:.1f})')
    assert outcome.report['com_travel_to_fall_m'] == pytest.approx(travel, abs=1e-6)


@pytest.mark.slow
def test_the_plots_snapshots_are_the_reports_frames(falling):
    # Fig. 2's views: the first frame with a region, the first negative margin the report
    # gives, and the last frame with a region up to the fall.
    name, outcome = falling
    indices = snapshot_indices(outcome.result, outcome.trace)
    trace = outcome.trace
    with_region = [index for index in range(len(trace)) if trace.region_at(index) is not None]
    assert indices['start'] == with_region[0]
    assert trace.times_s[indices['first negative']] == pytest.approx(
        outcome.report['margin']['first_negative_s'], abs=1e-4)
    assert indices['fall'] == max(index for index in with_region
                                  if index <= _fall_index(outcome)), name


@pytest.mark.slow
def test_the_fall_is_of_the_expected_kind(falling):
    name, outcome = falling
    fall = outcome.result.fall
    assert fall is not None
    if name == 'low_friction_wall':
        # Friction limits the region: the hand slides along the wall first.
        assert (fall.cause.value, fall.contact) == ('slip', 'left_hand')
    elif name == 'flat_tip':
        # Over the left sole's outer edge: the soles rotate past the tip angle.
        assert fall.cause.value == 'tip'
    else:
        # Geometry: the robot turns about a sole's edge: a sole tips within 0.1 s of the first
        # loss; a slide first is that sole's, as it lifts (not a hand's: a loss of friction).
        tips = [event for event in outcome.result.events if event.cause.value == 'tip'
                and event.time_s <= fall.time_s + 0.1]
        assert tips
        if fall.cause.value == 'slip':
            assert fall.contact in {event.contact for event in tips}
    report = outcome.report['fall']
    assert (report['cause'], report['contact']) == (fall.cause.value, fall.contact)


@pytest.mark.slow
def test_no_safe_margin_shortly_before_a_fall(falling):
    name, outcome = falling
    fall_s = outcome.result.fall.time_s
    times, margins = outcome.trace.times_s, outcome.trace.margin_m
    safe = times[(margins > SAFE_MARGIN_M) & (times <= fall_s)]
    late = safe[safe > fall_s - SAFE_WARNING_S]
    assert not len(late), (f'{name}: margin above {SAFE_MARGIN_M * 1e3:.0f} mm at t = '
                           f'{late[-1]:.3f} s, {fall_s - late[-1]:.3f} s before the fall')


@pytest.mark.slow
def test_tracking_the_target_keeps_the_robot_standing(tracking):
    result, trace = tracking.result, tracking.trace
    assert result.fall is None and result.events == []
    assert result.simulated_s == pytest.approx(result.scene.duration_s, abs=1e-3)
    # The simulation follows what the monitor answered (10 frames later).
    followed = ~np.isnan(result.target_m[:, 0])
    assert followed.any()
    answered = trace.target_m[:-10]
    assert np.array_equal(result.target_m[10:][followed[10:]], answered[followed[10:]])
    distance = np.hypot(*(result.measured_com_m[:, :2] - trace.target_m[:, :2]).T)
    converged = np.flatnonzero(distance <= 0.01)
    assert len(converged)
    start = int(converged[0])
    radius = trace.com_radius_m[start:]
    assert np.all(radius > 0.0)
    assert np.all(distance[start:] <= radius), 'the CoM left the r_com circle'
    margins = trace.margin_m
    assert not np.isnan(margins[start:]).any()
    assert np.all(margins[start:] > 0.0) and np.nanmin(margins) > 0.0
    assert tracking.report['target']['max_distance_m'] == pytest.approx(
        float(distance[start:].max()), abs=1e-6)
    assert tracking.report['target']['frames_outside_com_radius'] == 0


@pytest.mark.slow
def test_the_bag_is_replayed_to_the_same_margins(flat_tip, tmp_path):
    outcome, bag = flat_tip
    typestore = jazzy_typestore()
    reader = open_rosbag2(bag, typestore)
    try:
        connections = {connection.topic: connection for connection in reader.connections}
        frames = len(outcome.result.times_s)
        for topic in ('/clock', '/joint_states', '/base_pose', '/left_ankle_ft',
                      '/com_commanded', '/region/margin'):
            assert connections[topic].msgcount == frames, topic
        for topic in ('/robot_description', '/sim/fall'):
            assert connections[topic].msgcount == 1
            qos = connections[topic].ext.offered_qos_profiles[0]
            assert qos.durability == QosDurability.TRANSIENT_LOCAL
        fall = [json.loads(typestore.deserialize_cdr(data, connection.msgtype).data)
                for connection, _, data in reader.messages([connections['/sim/fall']])]
    finally:
        reader.close()
    truth = outcome.result.fall
    assert fall == [{'time_s': round(truth.time_s, 6), 'cause': truth.cause.value,
                     'contact': truth.contact, 'value': truth.value}]
    replay = Replay(bag, tmp_path / 'replayed', outcome.result.scene.monitor_config)
    replay.run()
    replayed = replay.timeline.margin
    # The replay's times are from the bag's first message: robot_description, at t = 0.
    assert np.allclose(replayed.times_s, outcome.trace.times_s, atol=1e-9)
    assert np.array_equal(replayed.values, outcome.trace.margin_m)


def test_the_physics_process_gives_the_same_run(tmp_path):
    # slope_wall_track: the target goes back to the physics (the other process's answers).
    scene = SCENES / 'slope_wall_track.yaml'
    forked = simulate(scene, duration_s=0.3, parallel=True)
    alone = simulate(scene, duration_s=0.3, parallel=False)
    assert len(forked.result.times_s) == 150
    assert np.array_equal(forked.result.measured_com_m, alone.result.measured_com_m)
    assert np.array_equal(forked.result.target_m, alone.result.target_m, equal_nan=True)
    assert not np.isnan(forked.result.target_m[-1]).any()
    assert np.array_equal(forked.trace.margin_m, alone.trace.margin_m, equal_nan=True)


def test_cli_writes_report_plots_and_bag(tmp_path, capsys):
    out, report, plots = tmp_path / 'bag', tmp_path / 'report.json', tmp_path / 'plots'
    assert main(['sim', str(SCENES / 'flat_tip.yaml'), '--duration', '0.2', '-o', str(out),
                 '--report', str(report), '--plot', str(plots)]) == 0
    printed = capsys.readouterr().out
    assert 'scene flat_tip: 0.20 s simulated' in printed and 'fall (ground truth): none' in printed
    document = json.loads(report.read_text())
    for field in ('scene', 'fall', 'margin', 'lead_time_s', 'com_at_first_negative',
                  'com_at_fall', 'target', 'friction', 'friction_gap_m', 'speed_x_realtime',
                  'timings_s'):
        assert field in document
    assert document['fall']['detected'] is False and document['lead_time_s'] is None
    assert document['margin']['frames'] == 100 and document['margin']['min'] > 0.0
    assert sorted(path.name for path in plots.iterdir()) == ['margin.png', 'top_view_start.png']
    # The replay reads the bag, its plots too.
    assert main(['replay', str(out), '-o', str(tmp_path / 'replayed'), '--plot',
                 str(tmp_path / 'replay_plots')]) == 0
    assert 'margin never below zero' in capsys.readouterr().out


def _scene(tmp_path, change) -> Path:
    document = yaml.safe_load((SCENES / 'flat_tip.yaml').read_text())
    change(document)
    document['monitor_config'] = str(REPOSITORY / 'config' / 'talos.yaml')
    path = tmp_path / 'scene.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


def test_cli_bad_scene_exits_2_naming_the_field(tmp_path, capsys):
    path = _scene(tmp_path, lambda document: document['motion'].update(speed='fast'))
    assert main(['sim', str(path), '-o', str(tmp_path / 'bag')]) == 2
    error = capsys.readouterr().err
    assert error.startswith('balance-monitor sim: scene.yaml: motion.speed')
    assert error.count('\n') == 1
    assert not (tmp_path / 'bag').exists()


def test_the_scene_reads_its_contacts_as_the_contact_estimator_does(tmp_path, capsys):
    # The same parameters, defaults and checks: a contact the nodes would refuse, the scene
    # refuses, naming the parameter; one without a friction gets the nodes' default.
    talos = (REPOSITORY / 'config' / 'talos.yaml').read_text()
    config = tmp_path / 'bad_talos.yaml'
    config.write_text(talos.replace('half_length: 0.1', 'half_length: -0.1', 1))
    path = _scene(tmp_path, lambda document: None)
    path.write_text(path.read_text().replace(str(REPOSITORY / 'config' / 'talos.yaml'),
                                             str(config)))
    assert main(['sim', str(path), '-o', str(tmp_path / 'bag')]) == 2
    assert capsys.readouterr().err == (
        'balance-monitor sim: scene.yaml: monitor_config: bad_talos.yaml: parameter '
        "'contacts.left_foot.half_length': -0.1 is outside [0.0, 2.0] m\n")
    defaults = tmp_path / 'defaults_talos.yaml'   # left_foot's friction and ceiling left out
    defaults.write_text(talos.replace('        friction: 0.7\n', '', 1).replace(
        '        max_normal_force: 2000.0\n', '', 1))
    path.write_text(path.read_text().replace(str(config), str(defaults)))
    expected = contact_candidates(read_parameter_file(defaults, 'contact_estimator').__getitem__)
    assert (expected[0].name, expected[0].friction, expected[0].max_normal_force_n) == (
        'left_foot', 0.7, 2000.0)
    # Only the force-torque sensors' frames added, from the scene's table.
    assert load_scene(path).contact_geometries == tuple(
        replace(candidate, sensor_frame=TALOS_SENSOR_FRAMES[candidate.wrench_topic])
        for candidate in expected)


def test_cli_robot_that_does_not_settle_exits_2_and_writes_no_bag(tmp_path, capsys):
    # The CoM past the left sole's outer edge: the robot cannot stand there.
    path = _scene(tmp_path, lambda document: document.update(com=[0.0, 0.2, 0.87]))
    assert main(['sim', str(path), '-o', str(tmp_path / 'bag')]) == 2
    error = capsys.readouterr().err
    assert 'does not settle' in error and error.count('\n') == 1
    assert list(tmp_path.iterdir()) == [path]


def test_frames_are_serialized_as_rosbags_serializes_them():
    typestore = jazzy_typestore()
    frame = SensorFrame(
        stamp_s=1.234, joint_names=('a_joint', 'b_joint'),
        joint_positions_rad=np.array([0.1, -0.2]), base_position_m=np.array([0.1, 0.2, 1.0]),
        base_orientation_xyzw=np.array([0.0, 0.0, 0.6, 0.8]),
        wrenches={'left_ankle_ft': SensorWrench('leg_left_6_link', np.array([1.0, 2.0, 900.0]),
                                                np.array([0.5, -0.5, 0.1]))})
    for base_pose_type in ('pose_stamped', 'odometry'):
        encoded = FrameEncoder('world', base_pose_type).encode(frame, np.array([0.0, 0.1, 0.8]))
        assert encoded.time_ns == 1_234_000_000
        topics = [topic for topic, _, _ in encoded.messages]
        assert topics == ['/clock', 'left_ankle_ft', 'base_pose', 'com_commanded',
                          'joint_states']
        decoded = {topic: typestore.deserialize_cdr(data, msgtype)
                   for topic, msgtype, data in encoded.messages}
        for topic, msgtype, data in encoded.messages:
            assert bytes(typestore.serialize_cdr(decoded[topic], msgtype)) == data, topic
        assert decoded['/clock'].clock.nanosec == 234_000_000
        wrench = decoded['left_ankle_ft']
        assert wrench.header.frame_id == 'leg_left_6_link'
        assert (wrench.wrench.force.z, wrench.wrench.torque.y) == (900.0, -0.5)
        joints = decoded['joint_states']
        assert joints.name == ['a_joint', 'b_joint']
        assert joints.position.tolist() == [0.1, -0.2]
        assert len(joints.velocity) == len(joints.effort) == 0
        pose = decoded['base_pose'].pose
        pose = pose.pose if base_pose_type == 'odometry' else pose
        assert (pose.position.z, pose.orientation.w) == (1.0, 0.8)
        assert decoded['com_commanded'].header.frame_id == 'world'
        assert decoded['com_commanded'].point.y == 0.1


@pytest.mark.parametrize('option', [['--external-nodes'], ['--ros-args', '-r', '__ns:=/a']])
def test_cli_ros_options_without_ros_exit_2(option, tmp_path, capsys):
    assert main(['sim', str(SCENES / 'flat_tip.yaml'), *option]) == 2
    assert capsys.readouterr().err == (f'balance-monitor sim: {option[0]}: the nodes run over '
                                       'DDS only with --ros\n')
