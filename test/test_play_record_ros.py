# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor play`` and ``record`` as ROS nodes.

Their parameter services answer while they work (``ros2 param list`` queries every node), and
they take ``--ros-args`` (a namespace, ``use_sim_time``) and ``play --clock``.
"""

from pathlib import Path
import signal
import subprocess
import sys

from balance_monitor.bag.recording import make_recording
from balance_monitor.cli.main import build_parser, main
from helpers import REPOSITORY
import pytest
from rcl_interfaces.srv import DescribeParameters, ListParameters
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from ros_harness import private_node, spin_until
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BIN = Path(sys.executable).parent
CONFIG = REPOSITORY / 'config' / 'talos.yaml'
# The longest discovery may take: a process's first messages, a service becoming ready [s].
DISCOVERY_TIMEOUT_S = 30.0
# How long a parameter service may take to answer while its node works [s] (~ms when idle).
ANSWER_TIMEOUT_S = 2.0
CLOCK_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)


@pytest.fixture(scope='module')
def recording(tmp_path_factory) -> Path:
    """Return a 4 s recording of 500 Hz inputs (joint states, base pose, four wrenches)."""
    bag = tmp_path_factory.mktemp('play_record') / 'recording'
    make_recording(bag, CONFIG, 'single_support', rate_hz=500.0)
    return bag


@pytest.fixture
def probe():
    """Return a node of a private context and its executor."""
    with private_node('play_record_probe') as node_and_executor:
        yield node_and_executor


def start(*arguments: str) -> subprocess.Popen:
    """Start ``balance-monitor`` with arguments."""
    return subprocess.Popen([str(BIN / 'balance-monitor'), *arguments], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop(process: subprocess.Popen):
    """Stop a process with Ctrl-C; return (status, stdout, stderr)."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=30)
    return process.returncode, out, err


def assert_parameter_services_answer(node, executor, target: str, working, processes) -> None:
    """
    Check that ``target`` node's parameter services answer while it works.

    :param target: the node's full name.
    :param working: returns a count that grows while the node works (messages it sent or
        wrote); it must grow after each answer too, so that the answer came while it worked.
    """
    calls = [(ListParameters, 'list_parameters', ListParameters.Request()),
             (DescribeParameters, 'describe_parameters',
              DescribeParameters.Request(names=['use_sim_time']))]
    answers = {}
    for service_type, service, request in calls:
        client = node.create_client(service_type, f'{target}/{service}')
        try:
            assert spin_until(executor, client.service_is_ready, DISCOVERY_TIMEOUT_S,
                              processes), f'no {target}/{service} service'
            future = client.call_async(request)
            assert spin_until(executor, future.done, ANSWER_TIMEOUT_S, processes), (
                f'{target}/{service} did not answer within {ANSWER_TIMEOUT_S} s')
            answers[service] = future.result()
        finally:
            node.destroy_client(client)
        before = working()
        assert spin_until(executor, lambda: working() > before, DISCOVERY_TIMEOUT_S,
                          processes), f'{target} stopped working'
    assert 'use_sim_time' in answers['list_parameters'].result.names
    [described] = answers['describe_parameters'].descriptors
    assert described.name == 'use_sim_time'


def test_play_answers_its_parameter_services_while_it_plays(recording, probe):
    node, executor = probe
    received = []
    node.create_subscription(JointState, 'joint_states', received.append,
                             qos_profile_sensor_data)
    play = start('play', str(recording), '--loop')
    try:
        assert spin_until(executor, lambda: received, DISCOVERY_TIMEOUT_S, [play])
        assert_parameter_services_answer(node, executor, '/balance_monitor_play',
                                         lambda: len(received), [play])
    finally:
        status, out, err = stop(play)
    assert (status, err) == (0, '')
    assert out.startswith('published ')


def test_play_publishes_under_its_namespace_and_the_bag_time_on_clock(recording, probe):
    node, executor = probe
    with AnyReader([recording]) as reader:
        start_ns, end_ns, count = reader.start_time, reader.end_time, reader.message_count
    received, clock_ns = [], []
    node.create_subscription(JointState, '/robot1/joint_states', received.append,
                             qos_profile_sensor_data)
    node.create_subscription(Clock, '/clock', lambda message: clock_ns.append(
        message.clock.sec * 10**9 + message.clock.nanosec), CLOCK_QOS)
    play = start('play', str(recording), '--clock', '--ros-args', '-r', '__ns:=/robot1')
    try:
        assert spin_until(executor, lambda: received, DISCOVERY_TIMEOUT_S, [play])
        assert ('balance_monitor_play', '/robot1') in node.get_node_names_and_namespaces()
        assert [(info.node_name, info.node_namespace) for info in
                node.get_publishers_info_by_topic('/robot1/joint_states')] == [
            ('balance_monitor_play', '/robot1')]
        assert [info.node_namespace for info in node.get_publishers_info_by_topic(
            '/joint_states') if info.node_name == 'balance_monitor_play'] == []
        # To the end of the bag: the clock is read all along.
        spin_until(executor, lambda: False, 4.0 * (end_ns - start_ns) * 1e-9 + 30.0, [play])
    finally:
        status, out, err = stop(play)
    assert (status, out, err) == (0, f'published {count} messages\n', '')
    assert clock_ns, 'nothing on /clock'
    assert start_ns <= min(clock_ns) and max(clock_ns) <= end_ns
    assert clock_ns == sorted(clock_ns)   # without --loop, the bag's time never goes back
    # Running while the bag played, at its pace: over half of its span in 100 Hz steps.
    assert max(clock_ns) - min(clock_ns) > 0.5 * (end_ns - start_ns)
    assert len(set(clock_ns)) > 0.5 * 100 * (end_ns - start_ns) * 1e-9
    stamps = [message.header.stamp.sec * 10**9 + message.header.stamp.nanosec
              for message in received]
    assert start_ns <= min(stamps) and max(stamps) <= end_ns


def test_record_answers_its_services_and_takes_a_namespace_and_sim_time(recording, probe,
                                                                        tmp_path):
    node, executor = probe
    with AnyReader([recording]) as reader:
        start_ns, end_ns = reader.start_time, reader.end_time
    out = tmp_path / 'recorded'
    play = start('play', str(recording), '--loop', '--clock', '--ros-args', '-r',
                 '__ns:=/robot1')
    topics = ('joint_states', 'left_ankle_ft', 'right_ankle_ft')
    record = start('record', str(out), '--topics', *topics, '--ros-args', '-r', '__ns:=/robot1',
                   '-p', 'use_sim_time:=true')
    processes = [play, record]

    def recorder_subscriptions() -> int:
        return sum(info.node_name == 'balance_monitor_record' for topic in topics
                   for info in node.get_subscriptions_info_by_topic(f'/robot1/{topic}'))

    # Load on the recorder while it answers: the inputs at 500 Hz that it writes.
    received = []
    node.create_subscription(JointState, '/robot1/joint_states', received.append,
                             qos_profile_sensor_data)
    try:
        assert spin_until(executor, lambda: recorder_subscriptions() == len(topics),
                          DISCOVERY_TIMEOUT_S, processes), "the recorder's subscriptions"
        assert spin_until(executor, lambda: received, DISCOVERY_TIMEOUT_S, processes)
        assert_parameter_services_answer(node, executor,
                                         '/robot1/balance_monitor_record',
                                         lambda: len(received), processes)
    finally:
        record_status, record_out, record_err = stop(record)
        play_status, _, play_err = stop(play)
    assert (record_status, record_err) == (0, ''), record_err
    assert (play_status, play_err) == (0, '')
    with AnyReader([out]) as reader:
        assert {connection.topic for connection in reader.connections} == {
            '/robot1/joint_states', '/robot1/left_ankle_ft', '/robot1/right_ankle_ft'}
        stamps = [time_ns for _, time_ns, _ in reader.messages()]
    assert record_out.startswith(f'wrote {out}: /robot1/joint_states ')
    assert stamps, 'nothing recorded'
    # Stamped with the played /clock (use_sim_time), not the system time.
    assert start_ns <= min(stamps) and max(stamps) <= end_ns


@pytest.mark.parametrize('command', ['play', 'record'])
@pytest.mark.parametrize('ros_args, reason', [
    (['--bogus'], "unknown ROS arguments: ['--bogus']"),
    (['-r', 'a:b'], "--ros-args: Couldn't parse remap rule: '-r a:b'"),
    (['-p', 'use_sim_time:=maybe'], "--ros-args: Trying to set parameter 'use_sim_time' to "
                                    "'maybe' of type 'STRING', expecting type 'BOOL'")])
def test_ros_arguments_rcl_cannot_take_exit_2_with_one_line(recording, tmp_path, capsys,
                                                            command, ros_args, reason):
    target = ([str(recording)] if command == 'play' else
              [str(tmp_path / 'out'), '--topics', 'joint_states'])
    assert main([command, *target, '--ros-args', *ros_args]) == 2
    [line] = capsys.readouterr().err.splitlines()
    assert line.startswith(f'balance-monitor {command}: {reason}')
    assert not (tmp_path / 'out').exists()


@pytest.mark.parametrize('argv, bag, ros_args', [
    (['play', 'B', '--ros-args', '-r', '__ns:=/robot1', '-p', 'use_sim_time:=true'], 'B',
     ['-r', '__ns:=/robot1', '-p', 'use_sim_time:=true']),
    (['play', '--ros-args', '--params-file', 'f.yaml', '--', 'B'], 'B',
     ['--params-file', 'f.yaml']),
    (['play', 'B', '--clock', '--ros-args', '--log-level', 'warn', '--rate', '2'], 'B',
     ['--log-level', 'warn', '--rate', '2']),   # all that follows is rclpy's
    (['play', 'B'], 'B', None)])
def test_everything_from_ros_args_on_is_left_to_rclpy(argv, bag, ros_args):
    arguments = build_parser().parse_args(argv)
    assert (arguments.bag, arguments.ros_args, arguments.rate) == (bag, ros_args, 1.0)
