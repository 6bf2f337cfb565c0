# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The simulation live: the ROS bridge, the real nodes on its sensors, sim.launch.py."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from balance_monitor.bag.sim_bag import margins_by_log_time
from balance_monitor.cli.main import main
from balance_monitor.sim import load_scene
from balance_monitor.sim.offline import PipelineConsumer
from balance_monitor.sim.run import SimulationRun
from balance_monitor.tools import sim_bridge
from balance_monitor.tools.graph_wait import expected_subscriptions
from balance_monitor.tools.sim_bridge import _Answers, BridgeError, node_arguments, RosBridge
from launch_stubs import described, launch_file_globals
from msg_conversions.factory import RclpyFactory
import numpy as np
import pytest
from rcl_interfaces.srv import ListParameters
from ros_harness import private_node

REPOSITORY = Path(__file__).resolve().parents[1]
SCENES = REPOSITORY / 'config' / 'sim'
LAUNCH_FILE = REPOSITORY / 'launch' / 'sim.launch.py'
# Live and offline margins of the same frames: the same inputs through the same stages.
AGREEMENT_M = 2e-4


# --- without DDS -------------------------------------------------------------------------

def test_the_nodes_get_the_namespace_and_topic_remaps_but_no_node_name():
    args = ['--ros-args', '-r', '__ns:=/ignored', '-r', 'joint_states:=/robot/joints',
            '-r', '__node:=sim', '-r', 'balance_monitor_sim:base_pose:=/x', '-p', 'a:=1',
            '--log-level', 'info']
    assert node_arguments(args, '/robot1') == [
        '-r', '__ns:=/robot1', '-r', 'joint_states:=/robot/joints', '--log-level', 'info']
    # Outside a --ros-args section nothing is rclpy's; warnings only by default.
    assert node_arguments(['-r', 'a:=b'], '/') == ['--log-level', 'warn']


def test_a_frame_is_answered_by_its_com_then_a_margin_or_an_empty_region():
    answers = _Answers(lock_step=True)
    answers.current_ns = 2
    answers.on_margin('region/margin', 0.05)   # before any com: placed nowhere
    assert not answers.answered(2) and answers.by_stamp == {}
    answers.on_com(2, np.zeros(3))
    assert not answers.answered(2)   # its margin has not come yet
    answers.on_margin('region/target_margin', 0.07)
    assert not answers.answered(2)
    answers.on_margin('region/margin', 0.04)
    assert answers.answered(2) and not answers.answered(4)
    assert answers.by_stamp[2]['region/margin'] == 0.04
    answers.current_ns = 4
    answers.on_margin('region/target_margin', 0.06)   # lock-step: the frame published last
    assert answers.by_stamp[4] == {'region/target_margin': 0.06}
    answers.on_com(4, np.zeros(3))
    assert not answers.answered(4)
    answers.region_empty = True   # no region: no margin is coming
    assert answers.answered(4)
    # Not in lock-step, every answer goes to the last com's frame.
    free = _Answers(lock_step=False)
    free.current_ns = 8
    free.on_com(6, np.zeros(3))
    free.on_margin('region/commanded_margin', 0.01)
    assert free.by_stamp[6]['region/commanded_margin'] == 0.01 and 8 not in free.by_stamp


def launched(share, arguments: dict) -> list:
    """
    Return ``(executable, namespace, arguments, parameters, on_exit)`` of each node started.

    The launch file is evaluated as ``ros2 launch`` would, with ``name:=value`` arguments.
    """
    entities, context = described(LAUNCH_FILE, arguments)
    context['__share__'] = str(share)
    started = []
    for entity in entities:
        if type(entity).__name__ == 'OpaqueFunction':
            for node in entity.kwargs['function'](context, *entity.kwargs.get('args', ())):
                assert node.kwargs['package'] == 'balance_monitor' and 'name' not in node.kwargs
                on_exit = node.kwargs.get('on_exit')
                started.append((node.kwargs['executable'], node.kwargs['namespace'],
                                node.kwargs.get('arguments', []),
                                node.kwargs.get('parameters', []),
                                type(on_exit).__name__ if on_exit is not None else None))
    return started


def test_the_launch_file_starts_the_simulation_and_the_monitor_on_its_parameter_file():
    # The source tree is laid out as the share directory: config/sim/*.yaml, config/*.yaml.
    slope_wall = str(SCENES / 'slope_wall.yaml')
    talos = str(load_scene(slope_wall).monitor_config)
    sim, monitor = launched(REPOSITORY, {})
    assert sim == ('balance-monitor', '', ['sim', slope_wall, '--ros', '--external-nodes',
                                           '--realtime'], [], 'Shutdown')
    assert monitor == ('monitor', '', [], [talos, {'use_sim_time': True}], None)
    sim, monitor = launched(REPOSITORY, {'scene': 'slope_wall_track', 'namespace': 'robot1',
                                         'realtime': 'false', 'duration': '3.0'})
    assert sim[:3] == ('balance-monitor', 'robot1', [
        'sim', str(SCENES / 'slope_wall_track.yaml'), '--ros', '--external-nodes',
        '--duration', '3.0'])
    assert monitor[1] == 'robot1' and monitor[3][0] == str(
        load_scene(SCENES / 'slope_wall_track.yaml').monitor_config)
    # A scene given by its path, relative to the current directory.
    here = os.getcwd()
    os.chdir(REPOSITORY)
    try:
        sim, _ = launched('/nonexistent', {'scene': 'config/sim/flat_tip.yaml'})
    finally:
        os.chdir(here)
    assert sim[2][1] == str(SCENES / 'flat_tip.yaml')
    with pytest.raises(RuntimeError, match=r'scene:=slope_wal: no scene file .*installed '
                                           r'scenes: .*slope_wall'):
        launched(REPOSITORY, {'scene': 'slope_wal'})
    # A parameter file beside the scenes is none.
    with pytest.raises(RuntimeError, match=r'installed scenes: (?!.*talos_wall)'):
        launched(REPOSITORY, {'scene': 'talos_wall'})
    with pytest.raises(AssertionError):
        launched(REPOSITORY, {'realtime': 'yes'})


def test_the_launch_file_finds_the_parameter_file_of_every_scene_as_the_simulation_does():
    monitor_config = launch_file_globals(LAUNCH_FILE)['monitor_config']
    scenes = [path for path in sorted(SCENES.glob('*.yaml'))
              if 'monitor_config:' in path.read_text()]
    assert len(scenes) >= 4
    for path in scenes:
        assert monitor_config(str(path)) == str(load_scene(path).monitor_config), path.name


# --- with DDS ----------------------------------------------------------------------------

def _run(scene, consumer, duration_s: float, realtime: bool = False):
    return SimulationRun(scene, consumer, duration_s=duration_s, realtime=realtime).run()


def _agreeing(live, offline) -> np.ndarray:
    """Assert that the margins of the frames both traces have agree; return those frames."""
    both = ~np.isnan(live.margin_m) & ~np.isnan(offline.margin_m)
    difference = np.abs(live.margin_m[both] - offline.margin_m[both])
    assert difference.max() <= AGREEMENT_M, (
        f'largest difference {difference.max() * 1e3:.3f} mm at t = '
        f'{live.times_s[both][np.argmax(difference)]:.3f} s')
    return both


def _list_parameters_while(running: threading.Event, answered: list) -> None:
    """Ask the bridge's node for its parameters while it runs (as ``ros2 param list``)."""
    with private_node('test_sim_param_client') as (node, executor):
        client = node.create_client(ListParameters,
                                    f'/{sim_bridge.NODE_NAME}/list_parameters')
        deadline = time.monotonic() + 120.0
        while running.is_set() and not answered and time.monotonic() < deadline:
            if not client.service_is_ready():
                executor.spin_once(timeout_sec=0.1)
                continue
            future = client.call_async(ListParameters.Request())
            until = time.monotonic() + 10.0
            while running.is_set() and not future.done() and time.monotonic() < until:
                executor.spin_once(timeout_sec=0.1)
            if future.done():
                answered.extend(future.result().result.names)


@pytest.mark.ros
@pytest.mark.slow
def test_live_nodes_and_the_offline_stages_give_the_same_margins():
    scene = load_scene(SCENES / 'slope_wall.yaml')
    duration_s = 2.5
    offline = PipelineConsumer(scene)
    _run(scene, offline, duration_s)
    bridge = RosBridge(scene)   # starts monitor with the scene's parameter file
    running, answered = threading.Event(), []
    running.set()
    asker = threading.Thread(target=_list_parameters_while, args=(running, answered))
    asker.start()
    try:
        result = _run(scene, bridge, duration_s)
    finally:
        running.clear()
        asker.join()
    assert bridge.nodes_process.returncode == 0   # stopped cleanly by the bridge
    # The bridge's node was spun while it ran: its parameter services answered.
    assert 'use_sim_time' in answered
    live, offline_trace = bridge.trace, offline.trace
    frames = len(result.times_s)
    assert frames == round(duration_s / 0.002) and len(live) == len(offline_trace) == frames
    live_stamps = np.round(live.times_s * 1e9).astype(np.int64)
    assert np.array_equal(live_stamps, np.round(offline_trace.times_s * 1e9).astype(np.int64))
    offline_margin = offline_trace.margin_m
    both = _agreeing(live, offline_trace)
    # Lock-step: the nodes answered every frame the offline stages did (the first may go
    # unanswered while they wait for their first inputs).
    assert both.sum() >= np.sum(~np.isnan(offline_margin)) - 5 and both.sum() > 0.9 * frames
    # The margins move by many times the tolerance (the CoM goes toward the wall): agreeing
    # frame by frame is not trivial.
    assert np.ptp(offline_margin[both]) > 5 * AGREEMENT_M
    # What the nodes measured is what the stages did: the same CoM at every frame.
    assert np.nanmax(np.abs(live.com_m - offline_trace.com_m)) < 1e-9
    # The same stamps as the margins' through com: the bridge's own table agrees.
    assert set(bridge.margins_by_stamp()) <= set(live_stamps.tolist())


@pytest.mark.ros
@pytest.mark.slow
def test_a_tracking_scene_follows_the_com_target_the_nodes_publish_as_offline():
    # The solver's com_target comes back over DDS and steers the simulated CoM: the same
    # targets at the same frames as from the stages in process, so the same run.
    scene = load_scene(SCENES / 'slope_wall_track.yaml')
    assert scene.track_target
    duration_s = 1.5
    offline = PipelineConsumer(scene)
    offline_result = _run(scene, offline, duration_s)
    bridge = RosBridge(scene)
    live_result = _run(scene, bridge, duration_s)
    given = ~np.isnan(offline_result.target_m[:, 0])
    assert given.sum() > 0.9 * len(given)   # the targets steer the run
    assert np.array_equal(~np.isnan(live_result.target_m[:, 0]), given)
    assert np.abs(live_result.target_m[given] - offline_result.target_m[given]).max() < 1e-9
    assert np.abs(live_result.measured_com_m - offline_result.measured_com_m).max() < 1e-9
    both = _agreeing(bridge.trace, offline.trace)
    assert both.sum() >= np.sum(~np.isnan(offline.trace.margin_m)) - 5


@pytest.mark.ros
@pytest.mark.slow
def test_frames_the_estimators_max_rate_holds_back_are_not_awaited(tmp_path):
    # At 100 Hz the estimator answers one frame in five: lock-step must not wait for the
    # others (it would end in an error), and the margins are those of the same frames offline.
    source = load_scene(SCENES / 'slope_wall.yaml')
    config = tmp_path / 'max_rate.yaml'
    config.write_text(source.monitor_config.read_text().replace(
        'ros__parameters:\n', 'ros__parameters:\n    max_rate: 100.0\n', 1))
    scene_file = tmp_path / 'slope_wall.yaml'
    scene_file.write_text((SCENES / 'slope_wall.yaml').read_text().replace(
        f'monitor_config: {source.monitor_config.name}', f'monitor_config: {config}', 1))
    scene = load_scene(scene_file)
    assert scene.monitor_config == config
    duration_s = 1.0
    offline = PipelineConsumer(scene)
    _run(scene, offline, duration_s)
    offline_margin = offline.trace.margin_m
    assert 0.15 * len(offline_margin) < np.sum(~np.isnan(offline_margin)) < 0.3 * len(
        offline_margin)
    bridge = RosBridge(scene)
    _run(scene, bridge, duration_s)
    live_margin = bridge.trace.margin_m
    assert bridge.resent <= 1   # the first frame, perhaps: no frame waited for in vain
    assert np.array_equal(np.isnan(live_margin[1:]), np.isnan(offline_margin[1:]))
    _agreeing(bridge.trace, offline.trace)


@pytest.mark.ros
@pytest.mark.slow
def test_the_three_node_executables_started_by_the_user_answer_in_lock_step_too():
    # Each node in its own process: a frame's margin comes from balance_region after the com
    # of contact_estimator, over DDS; the bridge starts nothing and waits for them.
    scene = load_scene(SCENES / 'slope_wall.yaml')
    duration_s = 1.0
    offline = PipelineConsumer(scene)
    _run(scene, offline, duration_s)
    binaries = Path(sys.executable).parent
    nodes = [subprocess.Popen([str(binaries / name), '--ros-args', '--params-file',
                               str(scene.monitor_config), '-p', 'use_sim_time:=true',
                               '--log-level', 'warn'])
             for name in ('contact_estimator', 'chebyshev_solver', 'balance_region')]
    try:
        bridge = RosBridge(scene, start_nodes=False)
        _run(scene, bridge, duration_s)
        running = [node.poll() is None for node in nodes]
    finally:
        for node in nodes:
            node.send_signal(signal.SIGINT)
        codes = [node.wait(timeout=30) for node in nodes]
    assert running == [True] * 3   # the user's nodes are left to the user
    assert codes == [0] * 3
    both = _agreeing(bridge.trace, offline.trace)
    assert both.sum() >= np.sum(~np.isnan(offline.trace.margin_m)) - 5


@pytest.mark.ros
@pytest.mark.slow
def test_realtime_runs_at_the_wall_clock_and_places_the_margins_on_their_frames():
    scene = load_scene(SCENES / 'slope_wall.yaml')
    duration_s = 1.5
    offline = PipelineConsumer(scene)
    _run(scene, offline, duration_s)
    bridge = RosBridge(scene, lock_step=False)
    result = _run(scene, bridge, duration_s, realtime=True)
    # Paced: no faster than the wall clock (from the first frame's answer on).
    assert result.wall_s >= duration_s - 0.01
    assert len(bridge.trace.margin_m) == len(offline.trace.margin_m)
    # Not in lock-step a loaded machine's nodes may drop frames; those they answered are
    # placed on their own frames (through com's stamps), not on the frames published since.
    both = _agreeing(bridge.trace, offline.trace)
    assert both.sum() > 0
    # A base pose dropped, the nodes' CoM of a frame is computed with the previous frame's
    # (the base moves ~0.06 mm a frame): the same CoM within a few frames' travel.
    assert np.nanmax(np.abs(bridge.trace.com_m - offline.trace.com_m)) < 1e-3


@pytest.mark.ros
@pytest.mark.slow
def test_nodes_that_never_answer_end_the_run_with_an_error(monkeypatch):
    # Subscribers to every input (the graph is complete) that publish nothing: the bridge must
    # not wait for ever.
    scene = load_scene(SCENES / 'flat_tip.yaml')
    monkeypatch.setattr(sim_bridge, 'FIRST_ANSWER_TIMEOUT_S', 3.0)
    factory = RclpyFactory()
    types_by_topic = {'robot_description': 'std_msgs/msg/String',
                      'joint_states': 'sensor_msgs/msg/JointState',
                      'base_pose': 'geometry_msgs/msg/PoseStamped',
                      'com_commanded': 'geometry_msgs/msg/PointStamped'}
    with private_node('silent_nodes') as (silent, executor):
        for topic, count in expected_subscriptions(scene.monitor_config, (), True).items():
            message_type = factory.message_class(types_by_topic.get(
                topic.lstrip('/'), 'geometry_msgs/msg/WrenchStamped'))
            for _ in range(count):
                silent.create_subscription(message_type, topic, lambda message: None, 10)
        spinning = threading.Event()
        spinning.set()

        def spin():
            while spinning.is_set():
                executor.spin_once(timeout_sec=0.05)
        spinner = threading.Thread(target=spin)
        spinner.start()
        try:
            bridge = RosBridge(scene, start_nodes=False)
            with pytest.raises(BridgeError, match=r'did not answer the frame of t = 0\.002 s '
                                                  r'within 3 s'):
                _run(scene, bridge, 1.0)
            assert bridge.resent >= 2   # the frame was published again meanwhile
        finally:
            spinning.clear()
            spinner.join()


@pytest.mark.ros
@pytest.mark.slow
def test_sim_ros_in_a_namespace_writes_the_margins_the_offline_run_does(tmp_path):
    # The command starts the nodes in its namespace (they would answer nothing elsewhere,
    # and the run would end with status 1) and writes a bag as offline.
    command = [sys.executable, '-m', 'balance_monitor.cli.main', 'sim',
               str(SCENES / 'slope_wall.yaml'), '--duration', '1.0']
    offline = subprocess.run([*command, '-o', str(tmp_path / 'offline')], capture_output=True,
                             text=True, timeout=300)
    assert offline.returncode == 0, offline.stderr
    live = subprocess.run([*command, '-o', str(tmp_path / 'live'), '--ros', '--ros-args', '-r',
                           '__ns:=/robot1'], capture_output=True, text=True, timeout=300)
    assert live.returncode == 0, live.stderr
    assert 'scene slope_wall: 1.00 s simulated' in live.stdout
    offline_margins, live_margins = (margins_by_log_time(tmp_path / 'offline'),
                                     margins_by_log_time(tmp_path / 'live'))
    assert len(offline_margins) == 500
    both = set(offline_margins) & set(live_margins)
    assert len(both) >= 495
    assert max(abs(offline_margins[stamp] - live_margins[stamp]) for stamp in both) \
        <= AGREEMENT_M


@pytest.mark.slow
@pytest.mark.parametrize('ros_args, reason', [
    (['--params-file', '/nonexistent.yaml'], "--ros-args: Couldn't parse params file: "
                                             "'--params-file /nonexistent.yaml'"),
    (['--bogus'], "unknown ROS arguments: ['--bogus']"),
    (['-p', 'use_sim_time:=maybe'], "--ros-args: Trying to set parameter 'use_sim_time' to "
                                    "'maybe' of type 'STRING', expecting type 'BOOL'")])
def test_sim_ros_args_rcl_rejects_exit_2(capsys, ros_args, reason):
    # Before any simulation: the scene is read, then rcl or the node refuses the arguments.
    assert main(['sim', str(SCENES / 'flat_tip.yaml'), '--duration', '0.1', '--ros',
                 '--ros-args', *ros_args]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f'balance-monitor sim: {reason}')
    assert len(error.strip().splitlines()) == 1


def _children(pid: int) -> list:
    """Return the processes whose parent is ``pid`` (from /proc)."""
    children = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:   # ended meanwhile
            continue
        if int(fields[1]) == pid:
            children.append(int(stat.parent.name))
    return children


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('signum, status, word', [(signal.SIGINT, 130, 'interrupted'),
                                                  (signal.SIGTERM, 143, 'terminated')])
def test_a_stopped_sim_ros_stops_its_nodes_and_says_so_in_one_line(signum, status, word):
    process = subprocess.Popen(
        [sys.executable, '-m', 'balance_monitor.cli.main', 'sim',
         str(SCENES / 'slope_wall.yaml'), '--ros'], stderr=subprocess.PIPE, text=True)
    try:
        line = process.stderr.readline()   # once the nodes subscribe: the run starts
        assert line.startswith('live: the nodes subscribe after'), line
        nodes = _children(process.pid)
        assert len(nodes) == 1   # monitor
        process.send_signal(signum)
        _, error = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == status
    assert error.strip() == f'balance-monitor sim: {word}'   # no callback's traceback
    with pytest.raises(ProcessLookupError):
        os.kill(nodes[0], 0)
