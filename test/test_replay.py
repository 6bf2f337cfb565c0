# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The generated recording and the offline replay: round trips, ground truth, bad input."""

import json
import math
import multiprocessing
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from balance_monitor.bag.recording import make_recording, TalosScene
from balance_monitor.bag.replay import intervals_below, Replay, ReplayError, Series
from balance_monitor.cli.main import main
from balance_monitor.core.margin import margin
from balance_monitor.pipeline.estimator_stage import EstimatorStage
from helpers import REPOSITORY
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from scipy.spatial import ConvexHull
import yaml

pytestmark = pytest.mark.slow

CONFIG = REPOSITORY / 'config' / 'talos.yaml'
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
RATE_HZ = 250.0


@pytest.fixture(scope='module')
def single_support(tmp_path_factory):
    """Return (bag, ground truth) of the analytic single-support recording."""
    folder = tmp_path_factory.mktemp('single_support')
    bag = folder / 'bag'
    truth = make_recording(bag, CONFIG, 'single_support', seed=3, rate_hz=RATE_HZ)
    return bag, truth


def rectangle_margin_m(centre_xy, half_length, half_width, point_xy) -> float:
    """Return the signed distance of a point to an axis-aligned rectangle (positive inside)."""
    offset = np.abs(np.asarray(point_xy) - centre_xy) - (half_length, half_width)
    outside = np.linalg.norm(np.maximum(offset, 0.0))
    return -outside if outside > 0.0 else -float(np.max(offset))


def read_outputs(bag, topic):
    """Return [(log time ns, message)] of a topic of a bag."""
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        connections = [c for c in reader.connections
                       if c.topic.lstrip('/') == topic.lstrip('/')]
        assert connections, f'{bag} has no {topic}'   # none would read every topic
        return [(time_ns, reader.deserialize(raw, connection.msgtype))
                for connection, time_ns, raw in reader.messages(connections=connections)]


def copy_bag(source: Path, target: Path, rename=None, edit=None, msgtypes=None,
             storage=StoragePlugin.MCAP, compression=None, added=None) -> Path:
    """
    Copy a bag, topics renamed and messages edited on the way.

    :param rename: full topic name -> its new full name.
    :param edit: ``(full topic name, raw bytes) -> raw bytes``.
    :param msgtypes: full topic name -> its new message type, for the topics ``edit`` turns
        into another type.
    :param compression: a ``CompressionMode`` (zstd), as ``ros2 bag record`` may write.
    :param added: a topic to add: ``(full name, type, [(log time [ns], message object)])``.
    """
    writer = Writer(target, version=9, storage_plugin=storage)
    if compression is not None:
        writer.set_compression(compression, CompressionFormat.ZSTD)
    with AnyReader([source], default_typestore=TYPESTORE) as reader, writer:
        connections = {c.id: writer.add_connection(
            rename(c.topic) if rename else c.topic, (msgtypes or {}).get(c.topic, c.msgtype),
            typestore=TYPESTORE, offered_qos_profiles=c.ext.offered_qos_profiles)
            for c in reader.connections}
        rows = [(time_ns, connections[connection.id],
                 edit(connection.topic, raw) if edit else raw)
                for connection, time_ns, raw in reader.messages()]
        if added:
            topic, msgtype, messages = added
            connection = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            rows += [(time_ns, connection, TYPESTORE.serialize_cdr(message, msgtype))
                     for time_ns, message in messages]
        for time_ns, connection, raw in sorted(rows, key=lambda row: row[0]):
            writer.write(connection, time_ns, raw)
    return target


def test_single_support_margin_crosses_zero_where_the_foot_edge_is(single_support, tmp_path):
    bag, truth = single_support
    scene = TalosScene(CONFIG)
    foot = scene.contact(scene.q_reference, 'left_foot')
    # The sole is flat and level: its region is its rectangle (analytic, not the polygon).
    assert foot.rotation[:, 2] == pytest.approx([0.0, 0.0, 1.0], abs=1e-3)
    analytic = [rectangle_margin_m(np.asarray(foot.position_m[:2]), foot.half_length_m,
                                   foot.half_width_m, (x, y))
                for x, y in zip(truth['com_x_m'], truth['com_y_m'])]
    crossing = next(t for t, value in zip(truth['time_s'], analytic) if value < 0.0)
    assert truth['first_negative_s'] == pytest.approx(crossing, abs=2.0 / RATE_HZ)
    thin_m = 0.03
    thin = next(t for t, value in zip(truth['time_s'], analytic) if value < thin_m)
    report = Replay(bag, tmp_path / 'out', thin_margin_m=thin_m).run()
    replayed = report['margin']['negative_intervals']
    assert len(replayed) == 1
    assert replayed[0][0] == pytest.approx(crossing, abs=3.0 / RATE_HZ)   # sensor noise
    # Thin from where the analytic margin falls under 3 cm, to the end, as one interval.
    assert report['margin']['thin_m'] == thin_m
    thin_intervals = report['margin']['thin_intervals']
    assert len(thin_intervals) == 1 and thin < crossing - 0.1
    assert thin_intervals[0][0] == pytest.approx(thin, abs=3.0 / RATE_HZ)
    assert thin_intervals[0][1] == replayed[0][1]
    assert report['contact_switches'][-1][1:] == ['left_foot']


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_replay_round_trip_writes_every_output_with_input_stamps(single_support, tmp_path,
                                                                 storage):
    bag, _ = single_support
    source = bag
    if storage == 'sqlite3':   # the same recording in the other storage
        source = copy_bag(bag, tmp_path / 'sqlite_bag', storage=StoragePlugin.SQLITE3)
    out = tmp_path / 'out'
    report = Replay(source, out, storage=storage).run()
    # Named after the bag's folder (as rosbags names them; ros2 bag record adds _0).
    assert sorted(path.name for path in out.iterdir()) == [
        'metadata.yaml', 'out.mcap' if storage == 'mcap' else 'out.db3']
    assert not list(tmp_path.glob('.out.partial-*'))
    frames = int(4.0 * RATE_HZ)
    for topic in ('contacts', 'com'):
        assert report['topics'][topic] == frames
    assert report['topics']['region/markers'] < frames / 5   # throttled to 30 Hz
    joint_times = [t for t, _ in read_outputs(source, 'joint_states')]
    # The bundled max_solve_rate, 100 Hz: at 250 Hz a solve every second or third frame (the
    # period less half a frame's interval), but the first frame's (no com yet: radii only) and
    # the next (the first target) both.
    solves_ns = [t for t, _ in read_outputs(out, 'chebyshev/radius')]
    assert solves_ns[:2] == joint_times[:2] and set(solves_ns) <= set(joint_times)
    assert report['topics']['chebyshev/com_radius'] == len(solves_ns) == \
        report['topics']['com_target'] + 1
    gaps_s = np.diff(solves_ns[1:]) * 1e-9
    assert gaps_s.min() > 1.0 / 100.0 - 0.5 / RATE_HZ - 1e-6
    assert gaps_s.max() < 1.0 / 100.0 + 1.0 / RATE_HZ + 1e-6
    contacts = read_outputs(out, 'contacts')
    assert [t for t, _ in contacts] == joint_times
    for time_ns, message in contacts[::97]:
        assert message.header.stamp.sec * 10**9 + message.header.stamp.nanosec == time_ns
    polygons = read_outputs(out, 'region/polygon')
    assert polygons and all(len(m.polygon.points) >= 3 for _, m in polygons)
    diagnostics = read_outputs(out, '/diagnostics')
    assert {m.status[0].name for _, m in diagnostics} == {'contact_estimator',
                                                          'chebyshev_solver', 'balance_region'}
    assert report['solve_us']['p50'] > 0.0 and report['speed_x_realtime'] > 0.0


def test_a_recording_whose_base_pose_is_odometry_replays_as_with_pose_stamped(
        single_support, tmp_path, capsys):
    # A state estimator that publishes nav_msgs/Odometry (robot_localization, legged drivers).
    bag, _ = single_support
    types = TYPESTORE.types
    still = types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)

    def odometry(topic, raw):
        if topic != '/base_pose':
            return raw
        pose = TYPESTORE.deserialize_cdr(raw, 'geometry_msgs/msg/PoseStamped')
        message = types['nav_msgs/msg/Odometry'](
            header=pose.header, child_frame_id='base_link',
            pose=types['geometry_msgs/msg/PoseWithCovariance'](pose=pose.pose,
                                                               covariance=np.zeros(36)),
            twist=types['geometry_msgs/msg/TwistWithCovariance'](
                twist=types['geometry_msgs/msg/Twist'](linear=still, angular=still),
                covariance=np.zeros(36)))
        return TYPESTORE.serialize_cdr(message, 'nav_msgs/msg/Odometry')

    odometry_bag = copy_bag(bag, tmp_path / 'odometry_bag', edit=odometry,
                            msgtypes={'/base_pose': 'nav_msgs/msg/Odometry'})
    # The default file expects a PoseStamped, and says what to set.
    assert main(['replay', str(odometry_bag), '-o', str(tmp_path / 'refused')]) == 2
    assert capsys.readouterr().err.endswith(
        'topic /base_pose has type nav_msgs/msg/Odometry, expected '
        'geometry_msgs/msg/PoseStamped (or set base_pose_type: odometry)\n')
    document = yaml.safe_load(CONFIG.read_text())
    document['/**']['ros__parameters']['base_pose_type'] = 'odometry'
    config = tmp_path / 'odometry.yaml'
    config.write_text(yaml.safe_dump(document))
    Replay(odometry_bag, tmp_path / 'from_odometry', config=config).run()
    Replay(bag, tmp_path / 'from_pose_stamped').run()
    # Every output the same, byte for byte (the timings in /diagnostics aside).
    assert without_timings(tmp_path / 'from_odometry') == \
        without_timings(tmp_path / 'from_pose_stamped')


@pytest.mark.parametrize('storage, compression', [
    (StoragePlugin.MCAP, CompressionMode.FILE), (StoragePlugin.MCAP, CompressionMode.MESSAGE),
    (StoragePlugin.MCAP, CompressionMode.STORAGE),   # zstd chunks: --storage-preset-profile
    (StoragePlugin.SQLITE3, CompressionMode.MESSAGE)])
def test_a_compressed_recording_replays_as_the_plain_one(single_support, tmp_path, storage,
                                                         compression):
    # What ros2 bag record writes with --compression-mode, or MCAP's zstd presets.
    bag, _ = single_support
    compressed = copy_bag(bag, tmp_path / 'compressed', storage=storage,
                          compression=compression)
    Replay(compressed, tmp_path / 'from_compressed', end_s=1.0).run()
    Replay(bag, tmp_path / 'from_plain', end_s=1.0).run()
    assert without_timings(tmp_path / 'from_compressed') == \
        without_timings(tmp_path / 'from_plain')


def test_a_recorded_commanded_com_gets_its_margin_against_the_polygon_of_its_time(
        single_support, tmp_path):
    bag, _ = single_support
    types = TYPESTORE.types
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        first_ns = reader.start_time
    commands = []
    for index in range(1, 20):   # every 0.2 s, from 0.2 s: 2 cm off the foot's centre line
        time_ns = first_ns + index * 200_000_000 + 1
        stamp = types['builtin_interfaces/msg/Time'](sec=time_ns // 10**9,
                                                     nanosec=time_ns % 10**9)
        commands.append((time_ns, types['geometry_msgs/msg/PointStamped'](
            header=types['std_msgs/msg/Header'](stamp=stamp, frame_id='world'),
            point=types['geometry_msgs/msg/Point'](x=0.0, y=0.1 + 0.002 * index, z=0.9))))
    commanded = copy_bag(bag, tmp_path / 'commanded', added=(
        '/com_commanded', 'geometry_msgs/msg/PointStamped', commands))
    report = Replay(commanded, tmp_path / 'out').run()
    margins = read_outputs(tmp_path / 'out', 'region/commanded_margin')
    assert report['topics']['region/commanded_margin'] == len(margins) == len(commands)
    polygons = read_outputs(tmp_path / 'out', 'region/polygon')
    for (time_ns, margin_message), (_, command) in zip(margins, commands):
        polygon = [polygon for polygon_ns, polygon in polygons if polygon_ns <= time_ns][-1]
        hull = ConvexHull([(point.x, point.y) for point in polygon.polygon.points])
        # Inside (all of them are): the distance to the nearest edge's line. The published
        # vertices are float32: to within a few µm.
        inside_m = -np.max(hull.equations[:, :2] @ (command.point.x, command.point.y)
                           + hull.equations[:, 2])
        assert 0.0 < margin_message.data == pytest.approx(inside_m, abs=1e-5)


def test_a_ros1_bag_is_refused_with_the_command_that_converts_it(
        single_support, tmp_path, capsys):
    # Labs' older recordings: ROS 1 messages are not CDR. rosbags converts them.
    bag, _ = single_support
    ros1 = tmp_path / 'run.bag'
    ros1_types = get_typestore(Stores.ROS1_NOETIC)
    with AnyReader([bag], default_typestore=TYPESTORE) as reader, Writer1(ros1) as writer:
        connections = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=ros1_types)
                       for c in reader.connections}
        for connection, time_ns, raw in reader.messages():
            writer.write(connections[connection.id], time_ns,
                         TYPESTORE.cdr_to_ros1(raw, connection.msgtype))
    converted = tmp_path / 'run_ros2'
    for command in (['replay', str(ros1), '-o', str(tmp_path / 'out')], ['play', str(ros1)]):
        assert main(command) == 2
        assert capsys.readouterr().err == (
            f'balance-monitor {command[0]}: {ros1}: a ROS 1 bag: convert it to rosbag2 first '
            f'(rosbags-convert --src {ros1} --dst {converted}, installed with '
            'balance_monitor) and use that\n')
    assert not (tmp_path / 'out').exists()
    # What it says to run, run: the converted bag replays as the rosbag2 it came from.
    subprocess.run([str(Path(sys.executable).parent / 'rosbags-convert'), '--src', str(ros1),
                    '--dst', str(converted), '--dst-typestore', 'ros2_jazzy'], check=True,
                   capture_output=True, timeout=120)
    Replay(converted, tmp_path / 'from_ros1', end_s=1.0).run()
    Replay(bag, tmp_path / 'from_ros2', end_s=1.0).run()
    # A ROS 1 bag orders the messages of one instant its own way: the first joint state may
    # come before its wrenches and wait for them, and the polygon is then the next frame's.
    from_ros1 = {t: m.data for t, m in read_outputs(tmp_path / 'from_ros1', 'region/margin')}
    from_ros2 = {t: m.data for t, m in read_outputs(tmp_path / 'from_ros2', 'region/margin')}
    assert len(from_ros1) >= len(from_ros2) - 1 and set(from_ros1) <= set(from_ros2)
    differences = sorted(abs(value - from_ros2[t]) for t, value in from_ros1.items())
    # And the foot lifted one frame later, where its wrench came after its joint state.
    assert differences[-2] <= 1e-3 and differences[-1] < 0.05, differences[-3:]


def without_timings(bag):
    """Return [(topic, log time, bytes)] of a bag, the timings in /diagnostics blanked."""
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        messages = []
        for connection, time_ns, raw in reader.messages():
            if connection.topic == '/diagnostics':
                message = reader.deserialize(raw, connection.msgtype)
                for status in message.status:
                    for value in status.values:
                        value.value = '' if value.key.endswith(('_us', '_ms')) else value.value
                raw = TYPESTORE.serialize_cdr(message, connection.msgtype)
            messages.append((connection.topic, time_ns, bytes(raw)))
        return messages


def test_the_estimator_in_a_second_process_writes_the_same_bag(single_support, tmp_path):
    bag, _ = single_support
    alone = Replay(bag, tmp_path / 'one', parallel=False)
    report = alone.run()
    assert report == Replay(bag, tmp_path / 'same', parallel=False).run() | {
        'solve_us': report['solve_us'], 'speed_x_realtime': report['speed_x_realtime']}
    parallel = Replay(bag, tmp_path / 'two', parallel=True).run()
    for key in ('topics', 'margin', 'conservativeness', 'contact_switches', 'rejected_inputs'):
        assert parallel[key] == report[key]
    written = without_timings(tmp_path / 'one')
    assert {topic for topic, _, _ in written} >= {'/contacts', '/region/margin', '/diagnostics'}
    assert without_timings(tmp_path / 'two') == written


def test_intervals_below_a_threshold():
    times = np.arange(6) * 0.5
    margins = np.array([1, -1, -1, 1, -1, -1])
    assert intervals_below(times, margins, 0.0) == [[0.5, 1.0], [2.0, 2.5]]
    assert intervals_below(times, np.ones(6), 0.0) == []
    assert intervals_below(times, margins, 1.5) == [[0.0, 2.5]]
    assert intervals_below(times, margins, -1.0) == []   # strictly below


def run_cli(capsys, *arguments):
    """Run the command; return (status, stdout, stderr)."""
    status = main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def replay_edited(bag, tmp_path, capsys, edit):
    """
    Replay a copy of a bag with messages edited (``copy_bag``) into ``tmp_path / 'out'``.

    :return: (the edited bag, the report, what the command printed); it must exit 0.
    """
    edited = copy_bag(bag, tmp_path / 'edited', edit=edit)
    report_path = tmp_path / 'report.json'
    status, output, _ = run_cli(capsys, 'replay', str(edited), '-o', str(tmp_path / 'out'),
                                '--report', str(report_path))
    assert status == 0
    return edited, json.loads(report_path.read_text()), output


def test_frames_without_a_region_are_reported(single_support, tmp_path, capsys):
    # The robot lifted for half a second: every sensor reads nothing, the contact set is
    # empty, and so is the region; no margin is published. The report's margins leave those
    # frames out, and once said nothing about them.
    def lift(topic, raw):
        if topic.endswith('_ft'):
            message = TYPESTORE.deserialize_cdr(raw, 'geometry_msgs/msg/WrenchStamped')
            stamp_s = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
            if 1.0 <= stamp_s - first_stamp_s < 1.5:
                message.wrench.force.z = 0.0
                return TYPESTORE.serialize_cdr(message, 'geometry_msgs/msg/WrenchStamped')
        return raw

    stamp = read_outputs(single_support[0], '/joint_states')[0][1].header.stamp
    first_stamp_s = stamp.sec + stamp.nanosec * 1e-9
    lifted, report, output = replay_edited(single_support[0], tmp_path, capsys, lift)
    # Independently: the frames whose contact set came out empty.
    with AnyReader([lifted]) as reader:
        start_ns = reader.start_time
    clouds = read_outputs(tmp_path / 'out', '/contacts')
    empty = np.array([cloud.width == 0 for _, cloud in clouds])
    times_s = np.array([(time_ns - start_ns) * 1e-9 for time_ns, _ in clouds])
    indices = np.flatnonzero(empty)
    assert len(indices) and np.all(np.diff(indices) == 1)   # one run
    first_s, last_s = round(times_s[indices[0]], 4), round(times_s[indices[-1]], 4)
    assert 1.0 <= first_s < last_s < 1.6
    assert report['margin']['no_region_intervals'] == [[first_s, last_s]]
    assert report['topics']['region/margin'] == len(clouds) - len(indices)
    assert (f'no region (no contact set balances: no margin) in 1 interval(s), '
            f'{last_s - first_s:.2f} s in all, the first from t = {first_s:.3f} s' in output)


def test_replay_refuses_an_existing_output(single_support, tmp_path, capsys):
    out = tmp_path / 'exists'
    out.mkdir()
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o', str(out))
    assert status == 2
    assert error.strip().endswith('already exists (the replay never overwrites)')
    assert len(error.strip().splitlines()) == 1


def test_a_truncated_bag_exits_2_and_leaves_nothing(single_support, tmp_path, capsys):
    broken = tmp_path / 'broken'
    shutil.copytree(single_support[0], broken)
    mcap = next(broken.glob('*.mcap'))
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    status, _, error = run_cli(capsys, 'replay', str(broken), '-o', str(tmp_path / 'out'))
    assert status == 2
    assert 'broken' in error and ('corrupt' in error or 'not a readable' in error)
    assert not (tmp_path / 'out').exists()
    assert not list(tmp_path.glob('.out.partial-*'))


@pytest.mark.parametrize('parallel', [False, True])
def test_a_bag_corrupt_inside_is_reported_in_one_line(single_support, tmp_path, parallel):
    broken = tmp_path / 'broken'
    shutil.copytree(single_support[0], broken)
    mcap = next(broken.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3:len(data) // 2] = b'\xff' * (len(data) // 2 - len(data) // 3)
    mcap.write_bytes(bytes(data))   # the summary at the end is intact: it opens
    with pytest.raises(ReplayError) as raised:
        Replay(broken, tmp_path / 'out', parallel=parallel).run()
    assert str(raised.value).startswith(f'{broken}: corrupt or truncated recording (')
    assert len(str(raised.value).splitlines()) == 1
    assert not (tmp_path / 'out').exists() and not list(tmp_path.glob('.out.partial-*'))
    assert multiprocessing.active_children() == []   # the estimator's process is gone


def test_a_failing_estimator_process_is_reported(single_support, tmp_path, monkeypatch):
    def divide(*_):
        return 1 / 0
    # The process is forked: it runs the patched stage.
    monkeypatch.setattr(EstimatorStage, 'on_joint_state', divide)
    with pytest.raises(RuntimeError, match=r'(?s)the estimator process failed:.*'
                                           r'ZeroDivisionError'):
        Replay(single_support[0], tmp_path / 'out', parallel=True).run()
    monkeypatch.setattr(EstimatorStage, 'on_joint_state', lambda *_: os._exit(3))
    with pytest.raises(RuntimeError, match=r'ended without a word \(exit code 3\)'):
        Replay(single_support[0], tmp_path / 'out', parallel=True).run()
    assert not (tmp_path / 'out').exists() and multiprocessing.active_children() == []


def replay_process(bag: Path, out: Path) -> subprocess.Popen:
    """Start ``balance-monitor replay`` in a process group of its own (as a shell job is)."""
    # Python leaves SIGINT ignored if its parent ignored it (a background CI job): handle it.
    command = ('import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); '
               'from balance_monitor.cli.main import main; sys.exit(main(sys.argv[1:]))')
    return subprocess.Popen([sys.executable, '-c', command, 'replay', str(bag), '-o', str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def group_size(group: int) -> int:
    """Return how many live processes (zombies aside) are in a process group (Linux /proc)."""
    count = 0
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:   # it ended meanwhile
            continue
        count += fields[0] != 'Z' and int(fields[2]) == group
    return count


def await_estimator(process: subprocess.Popen, tmp_path: Path) -> None:
    """Wait until the replay writes its output and its estimator process runs."""
    deadline = time.monotonic() + 60.0
    while (not list(tmp_path.glob('.out.partial-*')) or group_size(process.pid) < 2) and \
            time.monotonic() < deadline:
        time.sleep(0.002)


@pytest.mark.parametrize('to_group, signal_number, code, word', [
    (True, signal.SIGINT, 130, 'interrupted'),     # Ctrl-C: the whole process group
    (False, signal.SIGTERM, 143, 'terminated'),    # kill, a batch system's time limit
])
def test_a_stopped_replay_leaves_nothing_and_no_process(single_support, tmp_path, to_group,
                                                        signal_number, code, word):
    # SIGTERM killed the replay at once: its hidden output and its estimator's process (blocked
    # on a pipe nobody read) were left behind.
    out = tmp_path / 'out'
    process = replay_process(single_support[0], out)
    try:
        await_estimator(process, tmp_path)
        if to_group:
            os.killpg(process.pid, signal_number)
        else:
            process.send_signal(signal_number)
        _, error = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == code, error
    assert error.strip() == f'balance-monitor replay: {word}'
    assert not out.exists() and not list(tmp_path.glob('.out.partial-*'))
    with pytest.raises(ProcessLookupError):   # the estimator's process went with it
        os.killpg(process.pid, 0)


def test_the_estimator_process_ends_when_its_replay_is_killed(single_support, tmp_path):
    # SIGKILL leaves no time to clean up; the estimator's process, though, finds the pipe
    # broken and ends (it held the pipe's other end, and waited forever to send).
    process = replay_process(single_support[0], tmp_path / 'out')
    await_estimator(process, tmp_path)
    process.kill()
    process.communicate(timeout=30)
    deadline = time.monotonic() + 20.0
    while group_size(process.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert group_size(process.pid) == 0


def test_a_cut_sensor_message_is_dropped_and_reported(single_support, tmp_path, capsys):
    joint_states = []

    def cut_the_100th_joint_state(topic, raw):
        if topic == '/joint_states':
            joint_states.append(raw)
            if len(joint_states) == 100:
                return raw[:40]
        return raw

    _, report, output = replay_edited(single_support[0], tmp_path, capsys,
                                      cut_the_100th_joint_state)
    assert report['rejected_inputs'] == 1
    assert report['first_rejection'] == {'stage': 'contact_estimator', 'topic': 'joint_states',
                                         'reason': 'joint_states: truncated message (40 bytes)'}
    assert report['topics']['region/margin'] == len(joint_states) - 1
    assert 'rejected inputs: 1 (the first by contact_estimator, on joint_states: ' \
        'joint_states: truncated message (40 bytes))' in output
    # /diagnostics says so too, as the node does, although the next joint state was good.
    statuses = [status for _, message in read_outputs(tmp_path / 'out', '/diagnostics')
                for status in message.status if status.name == 'contact_estimator']
    warned = [status for status in statuses if status.level == 1]
    assert [status.message for status in warned] == [
        '1 input(s) rejected since the last report; the last: joint_states: truncated message '
        '(40 bytes)']
    assert {value.key: value.value for value in statuses[-1].values}['rejected_inputs'] == '1'


def write_bag(path, topics):
    """Write a bag with one message per topic: {topic: (msgtype, message)}."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for topic, (msgtype, message) in topics.items():
            connection = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            writer.write(connection, 1, TYPESTORE.serialize_cdr(message, msgtype))


def test_a_bag_without_the_needed_topics_lists_what_it_has(tmp_path, capsys):
    string = TYPESTORE.types['std_msgs/msg/String'](data='x')
    write_bag(tmp_path / 'bag', {'chatter': ('std_msgs/msg/String', string)})
    status, _, error = run_cli(capsys, 'replay', str(tmp_path / 'bag'), '-o',
                               str(tmp_path / 'out'))
    assert status == 2
    assert 'missing topics /joint_states, /robot_description (or set urdf_path in --config), ' \
        '/base_pose (or, for a fixed base, fixed_base), /left_ankle_ft' in error
    assert 'the bag has /chatter (std_msgs/msg/String)' in error


def test_a_bag_that_gives_no_contact_set_says_why(single_support, tmp_path, capsys):
    # The Talos recording with the G1's configuration: the URDF lacks the G1's frames, the
    # estimator rejects it, and nothing would be replayed.
    g1_config = REPOSITORY / 'config' / 'g1.yaml'
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--config', str(g1_config))
    assert status == 2
    assert 'nothing replayed: contact_estimator published no contact set (ERROR: ' \
        'robot_description rejected: contact frames not in the model: left_foot: ' \
        'left_ankle_roll_link, right_foot: right_ankle_roll_link)' in error
    assert not (tmp_path / 'out').exists()


def test_a_topic_of_the_wrong_type_is_named(single_support, tmp_path, capsys):
    string = TYPESTORE.types['std_msgs/msg/String'](data='x')
    topics = {topic: ('std_msgs/msg/String', string) for topic in
              ('robot_description', 'base_pose', 'left_ankle_ft', 'right_ankle_ft',
               'left_wrist_ft', 'right_wrist_ft', 'joint_states')}
    write_bag(tmp_path / 'bag', topics)
    status, _, error = run_cli(capsys, 'replay', str(tmp_path / 'bag'), '-o',
                               str(tmp_path / 'out'))
    assert status == 2
    assert 'topic /joint_states has type std_msgs/msg/String, expected ' \
        'sensor_msgs/msg/JointState' in error


def test_topics_a_robot_names_otherwise_are_read_and_written_as_remapped(
        single_support, tmp_path, capsys):
    # A robot's own names: its estimator's base pose, its driver's joint states.
    bag, _ = single_support
    renamed = {'/base_pose': '/estimator/base_pose', '/joint_states': '/robot/joint_states'}
    robots = copy_bag(bag, tmp_path / 'robots_bag',
                      rename=lambda topic: renamed.get(topic, topic))
    assert main(['replay', str(robots), '-o', str(tmp_path / 'refused')]) == 2
    assert capsys.readouterr().err.endswith(
        '(--remap NAME:=TOPIC reads a topic under another name)\n')
    assert main(['replay', str(robots), '-o', str(tmp_path / 'out'), '--remap',
                 'base_pose:=/estimator/base_pose', 'joint_states:=/robot/joint_states',
                 'region/margin:=balance/margin']) == 0
    Replay(bag, tmp_path / 'plain').run()
    margins = read_outputs(tmp_path / 'out', '/balance/margin')
    assert [(time_ns, m.data) for time_ns, m in margins] == \
        [(time_ns, m.data) for time_ns, m in read_outputs(tmp_path / 'plain', 'region/margin')]
    with AnyReader([tmp_path / 'out'], default_typestore=TYPESTORE) as reader:
        assert '/region/margin' not in {c.topic for c in reader.connections}


@pytest.mark.parametrize('remap, message', [
    ('jointstates:=/robot/joints', '--remap jointstates:=/robot/joints: the nodes have no '
     'topic jointstates; theirs: robot_description, joint_states, base_pose, com_commanded, '
     'left_ankle_ft, right_ankle_ft, left_wrist_ft, right_wrist_ft, contacts, '),
    ('joint_states:=robot joints', "--remap joint_states:=robot joints: 'robot joints' is "
     'not a ROS topic name'),
])
def test_a_remap_of_no_topic_or_to_no_name_is_refused(single_support, tmp_path, capsys,
                                                      remap, message):
    assert main(['replay', str(single_support[0]), '-o', str(tmp_path / 'out'), '--remap',
                 remap]) == 2
    assert capsys.readouterr().err.startswith(f'balance-monitor replay: {message}')
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('remaps, reason', [
    (['joint_states'], "expected NAME:=TOPIC, got 'joint_states'"),
    (['joint_states:=a', 'joint_states:=b'], '--remap: a topic is remapped twice'),
])
def test_a_remap_that_is_not_one_is_a_usage_error(tmp_path, capsys, remaps, reason):
    try:
        status = main(['replay', str(tmp_path / 'bag'), '-o', str(tmp_path / 'out'), '--remap',
                       *remaps])
    except SystemExit as usage:
        status = usage.code
    assert status == 2 and reason in capsys.readouterr().err


def test_a_namespaced_bag_and_an_absolute_wrench_topic_replay_as_the_nodes_resolve_them(
        single_support, tmp_path):
    # As recorded from nodes started in /talos, the left ankle's sensor on an absolute name.
    bag, _ = single_support
    renamed = {'/left_ankle_ft': '/sensors/left_ankle'}
    moved = copy_bag(bag, tmp_path / 'talos_bag',
                     rename=lambda topic: renamed.get(topic, '/talos' + topic))
    config = tmp_path / 'absolute.yaml'
    config.write_text(CONFIG.read_text().replace('wrench_topic: left_ankle_ft',
                                                 'wrench_topic: /sensors/left_ankle'))
    plain = Replay(bag, tmp_path / 'plain').run()
    with pytest.raises(ReplayError, match='missing topics /joint_states'):
        Replay(moved, tmp_path / 'root', config).run()
    report = Replay(moved, tmp_path / 'out', config, namespace='talos').run()
    assert report['margin'] == plain['margin']
    assert report['contact_switches'] == plain['contact_switches']
    with AnyReader([tmp_path / 'out'], default_typestore=TYPESTORE) as reader:
        topics = {connection.topic for connection in reader.connections}
    assert {'/talos/region/margin', '/talos/contacts', '/diagnostics'} <= topics
    assert {message.status[0].name for _, message in read_outputs(tmp_path / 'out',
                                                                  '/diagnostics')} == {
        'talos/contact_estimator', 'talos/chebyshev_solver', 'talos/balance_region'}
    with pytest.raises(ReplayError, match="--namespace: 'ta los' is not a ROS namespace"):
        Replay(moved, tmp_path / 'bad', config, namespace='ta los')
    # A relative remap goes under the namespace, as a node's -r does.
    Replay(moved, tmp_path / 'remapped', config, namespace='talos',
           remaps={'region/margin': 'balance/margin'}, end_s=0.5).run()
    with AnyReader([tmp_path / 'remapped'], default_typestore=TYPESTORE) as reader:
        topics = {connection.topic for connection in reader.connections}
    assert '/talos/balance/margin' in topics and '/talos/region/margin' not in topics


def test_a_series_at_every_frame_is_nan_where_it_has_no_value():
    # The plotted margins break there: frames 2 and 4 had no region (no contact).
    margin = Series()
    margin.append(0.0, 0.1)
    margin.append(0.004, 0.2)
    values = margin.at([0.0, 0.002, 0.004, 0.006])
    assert values[0] == 0.1 and math.isnan(values[1]) and values[2] == 0.2
    assert math.isnan(values[3])
    assert np.isnan(Series().at([0.0, 1.0])).all()


def test_replay_command_writes_report_and_plots(single_support, tmp_path, capsys):
    report_path = tmp_path / 'report.json'
    status, output, _ = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                                str(tmp_path / 'out'), '--report', str(report_path),
                                '--plot', str(tmp_path / 'plots'))
    assert status == 0
    assert 'margin below zero from t =' in output
    report = json.loads(report_path.read_text())
    first, last = report['margin']['thin_intervals'][0]
    assert f'margin below 0.020 m in 1 interval(s), {last - first:.2f} s in all, the first ' \
        f'from t = {first:.3f} s' in output
    assert set(report) >= {'topics', 'margin', 'conservativeness', 'contact_switches',
                           'solve_us', 'speed_x_realtime'}
    assert math.isfinite(report['margin']['min'])
    names = sorted(path.name for path in (tmp_path / 'plots').iterdir())
    assert names == ['time_series.png', 'top_view_lowest_margin.png', 'top_view_start.png']


def test_the_start_view_is_the_first_frame_with_a_target(single_support, tmp_path):
    replay = Replay(single_support[0], tmp_path / 'out')
    replay.run()
    start = replay.timeline.snapshots['start']
    times_s = replay.timeline.margin.times_s
    assert start.time_s == times_s[1]   # the first frame has none: no CoM had come
    assert start.target_m is not None and start.com_radius_m > 0.0
    assert margin(start.polygon, start.com_m[:2], start.target_m[:2],
                  start.com_radius_m).circle_inside


def test_top_views_at_chosen_instants_are_the_first_frames_with_a_margin_from_then(
        single_support, tmp_path):
    replay = Replay(single_support[0], tmp_path / 'out', snapshot_times_s=[2.5, 0.5, 0.0])
    replay.run()
    snapshots = replay.timeline.snapshots
    assert list(snapshots) == ['at 0 s', 'at 0.5 s', 'at 2.5 s']   # only those, in order
    times_s, margins_m = replay.timeline.margin.times_s, replay.timeline.margin.values
    for requested_s, snapshot in zip((0.0, 0.5, 2.5), snapshots.values()):
        frame = int(np.searchsorted(times_s, requested_s - 1e-9))
        assert snapshot.time_s == times_s[frame]
        assert 0.0 <= snapshot.time_s - requested_s < 1.0 / RATE_HZ + 1e-9
        # What is drawn is that frame's: its CoM has that frame's margin in that polygon.
        assert margin(snapshot.polygon, snapshot.com_m[:2]).distance_m == \
            pytest.approx(margins_m[frame], abs=1e-12)
    assert replay.missed_snapshot_times_s == ()


def test_plot_at_writes_those_views_and_says_which_had_no_region(single_support, tmp_path,
                                                                 capsys):
    bag = single_support[0]
    status, _, error = run_cli(capsys, 'replay', str(bag), '-o', str(tmp_path / 'out'),
                               '--plot', str(tmp_path / 'plots'), '--plot-at', '1', '2.25')
    assert (status, error) == (0, '')
    assert sorted(path.name for path in (tmp_path / 'plots').iterdir()) == [
        'time_series.png', 'top_view_at_1_s.png', 'top_view_at_2.25_s.png']
    # Thresholds no sensor reaches: no contact, no region, no frame to draw.
    config = tmp_path / 'unreachable.yaml'
    config.write_text(CONFIG.read_text().replace('force_on_n: 60.0', 'force_on_n: 5000.0')
                      .replace('force_on_n: 20.0', 'force_on_n: 5000.0'))
    status, _, error = run_cli(capsys, 'replay', str(bag), '-o', str(tmp_path / 'none'),
                               '--config', str(config), '--plot', str(tmp_path / 'empty'),
                               '--plot-at', '1')
    assert status == 0
    assert error == ('balance-monitor replay: --plot-at 1: no frame had a margin from then on '
                     '(no region): no top view\n')
    assert [path.name for path in (tmp_path / 'empty').iterdir()] == ['time_series.png']


@pytest.mark.parametrize('arguments, message', [
    (['--plot-at', '1'], '--plot-at: the top views are drawn with --plot DIR'),
    (['--plot', 'PLOTS', '--plot-at', '-1'], '--plot-at: expected times >= 0 [s], got -1.0'),
    (['--plot', 'PLOTS', '--plot-at', '60'], '--plot-at 60: the recording ends at 3.996 s'),
    (['--plot', 'PLOTS', '--plot-at', '0.5', '--start', '1'],
     '--plot-at 0.5: the replay starts at --start 1 s'),
    (['--plot', 'PLOTS', '--plot-at', '2.5', '--end', '2'],
     '--plot-at 2.5: the replay ends at --end 2 s'),
    (['--start', '5'], '--start 5: the recording ends at 3.996 s'),
    (['--end', '5'], '--end 5: the recording ends at 3.996 s'),
    (['--start', '2', '--end', '1'], '--end: expected a time after --start (2 s), got 1.0'),
    (['--start', '-1'], '--start: expected a time >= 0 [s], got -1.0'),
])
def test_plot_at_and_window_errors_exit_2_and_leave_nothing(single_support, tmp_path, capsys,
                                                            arguments, message):
    arguments = [str(tmp_path / 'plots') if item == 'PLOTS' else item for item in arguments]
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), *arguments)
    assert status == 2
    assert error.startswith(f'balance-monitor replay: {message}')
    assert not (tmp_path / 'out').exists()


def test_a_window_replays_as_nodes_started_and_stopped_then(single_support, tmp_path):
    # Nodes started at 1.5 s with the latched robot_description, stopped at 3.5 s.
    bag, _ = single_support
    start_s, end_s = 1.5, 3.5
    full = Replay(bag, tmp_path / 'full').run()
    report = Replay(bag, tmp_path / 'window', start_s=start_s, end_s=end_s).run()
    assert report['window_s'] == [start_s, end_s]
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        first_ns = reader.start_time
    start_ns, end_ns = first_ns + round(start_s * 1e9), first_ns + round(end_s * 1e9)
    with AnyReader([tmp_path / 'window'], default_typestore=TYPESTORE) as reader:
        times = [time_ns for _, time_ns, _ in reader.messages()]
    assert min(times) >= start_ns and max(times) < end_ns
    joint_states = [time_ns for time_ns, _ in read_outputs(bag, 'joint_states')
                    if start_ns <= time_ns < end_ns]
    margins = read_outputs(tmp_path / 'window', 'region/margin')
    assert [time_ns for time_ns, _ in margins] == joint_states   # from the first frame
    # The same margins, but for the polygon: made from another frame's noisy poses.
    full_margins = {time_ns: m.data for time_ns, m in
                    read_outputs(tmp_path / 'full', 'region/margin')}
    differences = [abs(m.data - full_margins[time_ns]) for time_ns, m in margins]
    assert max(differences) <= 1e-3   # the polygon's precision
    assert report['margin']['negative_intervals'][0][0] == pytest.approx(
        full['margin']['negative_intervals'][0][0], abs=2.5 / RATE_HZ)   # noise: a frame
    assert report['margin']['negative_intervals'][-1][1] < end_s
    assert report['contact_switches'][0][0] == pytest.approx(start_s, abs=1.0 / RATE_HZ)


def test_a_replay_without_any_region_says_why(single_support, tmp_path, capsys):
    # Every sensor taken the other way round: no contact, no region. The summary said only
    # "margin: none (no region)" and "margin never below zero".
    config = tmp_path / 'reversed.yaml'
    config.write_text(CONFIG.read_text().replace('        min_hold_s: 0.05\n',
                                                 '        min_hold_s: 0.05\n'
                                                 '        wrench_on_robot: false\n'))
    report_path = tmp_path / 'report.json'
    status, output, _ = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                                str(tmp_path / 'out'), '--config', str(config), '--report',
                                str(report_path))
    assert status == 0
    lines = output.splitlines()
    assert lines[1] == 'margin: none: no frame had a region; at the end:'
    assert lines[2].startswith('  contact_estimator: WARN: no active contact: every sensor '
                               'reads below its force_on_n; left_foot reads -')
    assert 'is its wrench the other way round? (contacts.left_foot.wrench_on_robot: true)' \
        in lines[2]
    empty = 'ERROR: infeasible: the contact set is empty: no wrench can balance gravity'
    assert lines[3:5] == [f'  chebyshev_solver: {empty}', f'  balance_region: {empty}']
    assert not any('never below' in line for line in lines)
    final = json.loads(report_path.read_text())['final_health']
    assert list(final) == ['contact_estimator', 'chebyshev_solver', 'balance_region']
    assert final['balance_region'] == {'level': 'ERROR', 'message': lines[4].split(': ', 2)[2]}


@pytest.mark.parametrize('value', ['-0.01', 'nan', 'inf'])
def test_a_thin_margin_that_is_not_a_distance_is_refused(single_support, tmp_path, capsys,
                                                         value):
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--thin-margin', value)
    assert status == 2
    assert f'--thin-margin: expected a distance >= 0 [m], got {float(value)}' in error
    assert not (tmp_path / 'out').exists()


def test_config_errors_are_one_line(single_support, tmp_path, capsys):
    config = tmp_path / 'bad.yaml'
    config.write_text(CONFIG.read_text().replace('force_off_n: 30.0', 'force_off_n: 90.0', 1))
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--config', str(config))
    assert status == 2
    assert "'contacts.left_foot.force_off_n': 90.0 N must be below force_on_n" in error
    config.write_text(CONFIG.read_text().replace('friction: 0.7', 'friction: [0.7', 1))
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--config', str(config))
    assert (status, error.count('\n')) == (2, 1)
    assert error.startswith(f'balance-monitor replay: {config}: not valid YAML: ')


def test_a_misspelt_parameter_is_a_warning_and_the_replay_runs(single_support, tmp_path,
                                                               capsys):
    config = tmp_path / 'typo.yaml'
    config.write_text(CONFIG.read_text().replace('friction: 0.7', 'frition: 0.7', 1))
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--config', str(config))
    assert status == 0
    assert error == (f'balance-monitor replay: warning: {config}: /**: '
                     'contacts.left_foot.frition: no balance_monitor node has this parameter '
                     '(did you mean contacts.left_foot.friction?): ignored\n')


def test_a_namespaced_replay_takes_the_sections_of_nodes_in_that_namespace(single_support,
                                                                           tmp_path):
    # As rclpy: /talos/chebyshev_solver for the solver in /talos, the bare name only in /.
    config = tmp_path / 'namespaced.yaml'
    config.write_text(CONFIG.read_text() + (
        '/talos/chebyshev_solver:\n  ros__parameters:\n    solver: highs\n'
        'balance_region:\n  ros__parameters:\n    input_timeout_s: 2.0\n'))
    talos = Replay(single_support[0], tmp_path / 'out', config, namespace='talos').pipeline
    root = Replay(single_support[0], tmp_path / 'out', config).pipeline
    assert (talos.solver.solver.solver, root.solver.solver.solver) == ('highs', 'daqp')
    assert (talos.region.input_timeout_s, root.region.input_timeout_s) == (0.5, 2.0)


def test_each_stage_gets_its_own_nodes_parameters(single_support, tmp_path):
    # As with --params-file: '/**' for all, a node's section for that node only.
    config = tmp_path / 'per_node.yaml'
    config.write_text(CONFIG.read_text() + (
        'chebyshev_solver:\n  ros__parameters:\n    solver: highs\n'
        'balance_region:\n  ros__parameters:\n    input_timeout_s: 2.0\n'
        'contact_estimator:\n  ros__parameters:\n    input_timeout_s: 0.25\n'))
    pipeline = Replay(single_support[0], tmp_path / 'out', config).pipeline
    assert pipeline.solver.solver.solver == 'highs'
    assert pipeline.region.tracker.computer.solver == 'daqp'
    assert (pipeline.estimator.input_timeout_s, pipeline.region.input_timeout_s) == (0.25, 2.0)


def test_an_unwritable_report_or_plot_folder_is_refused_first(single_support, tmp_path, capsys):
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--report',
                               str(tmp_path / 'no_such_folder' / 'report.json'))
    assert status == 2
    assert f'--report: cannot write into {tmp_path / "no_such_folder"}' in error
    (tmp_path / 'a_file').write_text('')
    status, _, error = run_cli(capsys, 'replay', str(single_support[0]), '-o',
                               str(tmp_path / 'out'), '--plot', str(tmp_path / 'a_file'))
    assert status == 2 and f'--plot: cannot write into {tmp_path / "a_file"}' in error
    assert not (tmp_path / 'out').exists()


def test_replay_error_for_an_unknown_storage(single_support, tmp_path):
    with pytest.raises(ReplayError, match="expected 'mcap' or 'sqlite3'"):
        Replay(single_support[0], tmp_path / 'out', storage='rosbag1')
