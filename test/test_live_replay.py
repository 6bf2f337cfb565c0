# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""play -> live nodes -> record, against the offline replay of the same recording."""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from balance_monitor.bag import play_record as bag_tools
from balance_monitor.bag.margin_agreement import compare_margins
from balance_monitor.bag.play_record import BagToolError, play, PlayStopped
from balance_monitor.bag.recording import make_recording
from balance_monitor.bag.replay import Replay
from balance_monitor.cli.main import main
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.tools.demo import AGREEMENT_TOLERANCE_M, RECORDED
from balance_monitor.tools.graph_wait import await_subscriptions, expected_subscriptions
from geometry_msgs.msg import PointStamped
from helpers import REPOSITORY
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from ros_harness import private_node, spin_until
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from sensor_msgs.msg import JointState
from std_msgs.msg import String

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BIN = Path(sys.executable).parent
CONFIG = REPOSITORY / 'config' / 'talos.yaml'


def test_live_nodes_and_offline_replay_agree(tmp_path):
    bag = tmp_path / 'recording'
    make_recording(bag, CONFIG, 'single_support', seed=5, rate_hz=100.0)
    nodes = subprocess.Popen([str(BIN / 'monitor'), '--ros-args', '--params-file', str(CONFIG),
                              '--log-level', 'warn'])
    recorder = subprocess.Popen([str(BIN / 'balance-monitor'), 'record', str(tmp_path / 'live'),
                                 '--topics', *RECORDED], stdout=subprocess.PIPE, text=True)
    with AnyReader([bag]) as reader:
        last_ns = max(timestamp for connection, timestamp, _ in reader.messages(
            [c for c in reader.connections if c.topic == '/joint_states']))
    context = Context()
    rclpy.init(context=context)
    node = Node('live_replay_test', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    com_stamps_ns = []
    node.create_subscription(
        PointStamped, 'com', lambda message: com_stamps_ns.append(
            message.header.stamp.sec * 10**9 + message.header.stamp.nanosec), 10)
    try:
        await_subscriptions(node, expected_subscriptions(CONFIG, RECORDED, one_process=True),
                            60.0)
        assert play(bag, context=context) == 6 * 400 + 1
        # The last frame's outputs are out (the recorder, subscribed as this node is, has them
        # too), or the nodes dropped it: either way nothing more is coming after 30 s.
        deadline = time.monotonic() + 30.0
        while not com_stamps_ns or max(com_stamps_ns) < last_ns:
            if time.monotonic() > deadline:
                break
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for process in (recorder, nodes):
            process.send_signal(signal.SIGINT)
        codes = [process.wait(timeout=20) for process in (recorder, nodes)]
    assert codes == [0, 0]
    assert 'wrote' in recorder.stdout.read()
    Replay(bag, tmp_path / 'offline').run()
    agreement = compare_margins(tmp_path / 'live', tmp_path / 'offline', AGREEMENT_TOLERANCE_M)
    # At 100 Hz on a quiet machine the live graph keeps up (400 of 400 margins); on a loaded
    # one a tenth or more were missing (CI: 347 of 400, when the nodes and the recorder
    # queued 5 inputs a topic). How many it drops is the latency benchmark's business; here,
    # that the margins it gives are the replay's.
    assert agreement.live_count >= 0.5 * agreement.offline_count, agreement
    # The same inputs give the same margins. But DDS does not order two topics: where the
    # live graph took a wrench after its frame's joint state (a contact switch one frame
    # late), its polygon came from another frame's noisy poses, and until the next recompute
    # (in single support, the rest of the run) margins agree to the polygon's precision only.
    # Seen in about 1 run in 10: 5 to 37 frames of 400, up to 1.0 mm. Every live margin must
    # be within that of an offline one, and most within 0.2 mm.
    precision_m = read_parameter_file(CONFIG, 'balance_region')['precision']
    assert agreement.max_difference_m <= precision_m + AGREEMENT_TOLERANCE_M, agreement
    assert agreement.within_tolerance >= 0.5, agreement
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([tmp_path / 'live'], default_typestore=typestore) as reader:
        topics = {connection.topic for connection in reader.connections}
    assert topics == {'/' + topic for topic in RECORDED}


def test_play_rejects_what_is_not_a_bag(tmp_path):
    with pytest.raises(BagToolError, match=f'^{tmp_path}/nothing: no such bag$'):
        play(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagToolError, match=f'^{tmp_path}/empty: not a rosbag2 recording: a bag '
                                           'folder holds a metadata.yaml, this one has none$'):
        play(tmp_path / 'empty')
    # A bag folder that lost its metadata.yaml: its storage file can be read on its own.
    (tmp_path / 'empty' / 'run_0.mcap').write_bytes(b'not an mcap')
    with pytest.raises(BagToolError, match=r'this one has none \(give one of its files instead: '
                                           r'run_0.mcap\)$'):
        play(tmp_path / 'empty')
    with pytest.raises(BagToolError, match=f'^{tmp_path}/empty/run_0.mcap: not a readable '
                                           'rosbag2 recording'):
        play(tmp_path / 'empty' / 'run_0.mcap')


def test_play_publishes_only_the_chosen_topics(tmp_path):
    # A robot's bag holds topics of types this machine lacks: --topics leaves them out.
    typestore = get_typestore(Stores.ROS2_JAZZY)
    typestore.register(get_types_from_msg('string name', 'vendor_msgs/msg/Thing'))
    bag = tmp_path / 'bag'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=typestore)
        thing = writer.add_connection('/thing', 'vendor_msgs/msg/Thing', typestore=typestore)
        for index in range(3):
            message = typestore.types['std_msgs/msg/String'](data=str(index))
            writer.write(chatter, index, typestore.serialize_cdr(message, 'std_msgs/msg/String'))
        message = typestore.types['vendor_msgs/msg/Thing'](name='x')
        writer.write(thing, 5, typestore.serialize_cdr(message, 'vendor_msgs/msg/Thing'))
    with pytest.raises(BagToolError, match=r'unknown message type vendor_msgs/msg/Thing on '
                                           r'/thing \(--topics leaves it out\)'):
        play(bag)
    with pytest.raises(BagToolError, match='no topic /nothing; the bag has /chatter, /thing'):
        play(bag, topics=['nothing'])
    assert play(bag, rate=100.0, topics=['chatter']) == 3


def test_record_refuses_a_type_not_installed_here_and_writes_nothing(tmp_path, monkeypatch):
    # What discovery finds for a vendor's topic: a type this machine has no module for.
    monkeypatch.setattr(bag_tools, '_discover',
                        lambda node, executor, names, stop: dict.fromkeys(names,
                                                                          'vendor_msgs/msg/X'))
    with pytest.raises(BagToolError, match='cannot record /thing: its type vendor_msgs/msg/X '
                                           'is not installed here'):
        bag_tools.record(tmp_path / 'out', ['thing'], duration_s=0.1)
    assert not (tmp_path / 'out').exists()


def test_record_takes_a_topic_named_twice_once(tmp_path, monkeypatch):
    monkeypatch.setattr(bag_tools, '_discover',
                        lambda node, executor, names, stop: dict.fromkeys(names,
                                                                          'std_msgs/msg/String'))
    assert bag_tools.record(tmp_path / 'out', ['thing', '/thing'], duration_s=0.1) == {
        '/thing': 0}
    with AnyReader([tmp_path / 'out']) as reader:
        assert [connection.topic for connection in reader.connections] == ['/thing']


@pytest.mark.parametrize('topic', ['bad topic!', '~/private', '2d', ''])
def test_record_refuses_a_name_that_is_not_a_topic_at_once(tmp_path, capsys, topic):
    # Before looking for publishers (10 s), which would end in 'no publisher of ...'.
    assert main(['record', str(tmp_path / 'out'), '--topics', 'com', topic]) == 2
    assert f'{topic!r} is not a topic name to record' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_ctrl_c_while_record_looks_for_its_topics_ends_it_with_130(tmp_path):
    # Discovery waits up to 10 s for a publisher: Ctrl-C ends the wait, and nothing is written.
    process = subprocess.Popen([str(BIN / 'balance-monitor'), 'record', str(tmp_path / 'out'),
                                '--topics', 'nobody_publishes_this'], stderr=subprocess.PIPE,
                               text=True)
    # Looking for its topic once its node is up.
    with private_node('live_replay_probe') as (node, executor):
        assert spin_until(executor, lambda: ('balance_monitor_record', '/') in
                          node.get_node_names_and_namespaces(), 60.0, [process])
    process.send_signal(signal.SIGINT)
    # Within the 10 s its discovery would wait: an exit after that is a failure here.
    assert process.wait(timeout=8) == 130
    assert 'interrupted while looking for the topics: nothing written' in process.stderr.read()
    assert not (tmp_path / 'out').exists()


def slow_bag(path: Path) -> Path:
    """Write a bag of four messages 10 s apart; return it."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=typestore)
        for index in range(4):
            message = typestore.types['std_msgs/msg/String'](data=str(index))
            writer.write(chatter, index * 10**10,
                         typestore.serialize_cdr(message, 'std_msgs/msg/String'))
    return path


@pytest.mark.parametrize('signal_number', [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_or_sigterm_ends_play_at_once_with_what_it_sent(tmp_path, signal_number):
    # rclpy's handler let the play sleep on to the bag's end.
    process = subprocess.Popen([str(BIN / 'balance-monitor'), 'play',
                                str(slow_bag(tmp_path / 'bag'))],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # A message is out; the next in 10 s. The play does not wait for subscribers, so on a
    # loaded machine the probe may first hear the second message: the count follows from it.
    with private_node('live_replay_probe') as (node, executor):
        received = []
        node.create_subscription(String, 'chatter', received.append, 10)
        assert spin_until(executor, lambda: received, 60.0, [process])
    process.send_signal(signal_number)
    out, err = process.communicate(timeout=8)   # before the next message, 10 s apart
    sent = int(received[-1].data) + 1
    assert sent < 4   # the bag was not over when the signal came
    assert (process.returncode, out, err) == (0, f'published {sent} messages\n', '')


def test_a_stopped_play_raises_play_stopped_with_the_count(tmp_path):
    # A KeyboardInterrupt: a caller that does not handle it (the demo) stops, as at Ctrl-C,
    # instead of going on as if the bag had been played.
    bag = slow_bag(tmp_path / 'bag')
    received = []
    done = threading.Event()

    def interrupt_at_the_first_message_heard():
        with private_node('live_replay_probe') as (node, executor):
            node.create_subscription(String, 'chatter', received.append, 10)
            spin_until(executor, lambda: received or done.is_set(), 60.0)
        if received:
            os.kill(os.getpid(), signal.SIGINT)

    listener = threading.Thread(target=interrupt_at_the_first_message_heard)
    listener.start()
    try:
        with pytest.raises(PlayStopped) as stopped:
            play(bag)
    finally:
        done.set()
        listener.join()
    assert isinstance(stopped.value, KeyboardInterrupt)
    assert stopped.value.sent == int(received[-1].data) + 1 < 4


def test_a_stopped_demo_stops_its_nodes_with_130(tmp_path):
    out = tmp_path / 'out'
    truth = make_recording(out / 'recording', CONFIG, 'single_support', rate_hz=100.0)
    (out / 'recording_truth.json').write_text(json.dumps(truth))
    process = subprocess.Popen(
        [sys.executable, '-m', 'balance_monitor.tools.demo', '--out', str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    # Stopped while it plays the recording (4 s): once its first joint state is out.
    with private_node('live_replay_probe') as (node, executor):
        played = []
        node.create_subscription(JointState, 'joint_states', played.append,
                                 qos_profile_sensor_data)
        assert spin_until(executor, lambda: played, 120.0, [process])
    process.send_signal(signal.SIGTERM)
    out_text, err = process.communicate(timeout=60)
    assert process.returncode == 130, (out_text, err)
    assert err.splitlines()[-1] == 'demo: interrupted'
    assert 'live: played' not in out_text   # it did not go on to the offline replay
    with pytest.raises(ProcessLookupError):   # nodes and recorder stopped with it
        os.killpg(process.pid, 0)


def test_play_and_record_errors_exit_2(tmp_path, capsys):
    (tmp_path / 'exists').mkdir()
    assert main(['record', str(tmp_path / 'exists'), '--topics', 'com']) == 2
    assert 'already exists' in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:
        main(['play', str(tmp_path / 'nothing'), '--rate', '0'])
    assert usage.value.code == 2
    assert 'expected a positive number' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(['play', str(tmp_path / 'nothing'), '--rate', 'fast'])
    assert capsys.readouterr().err.endswith("argument --rate: expected a number, got 'fast'\n")
    assert main(['play', str(tmp_path / 'nothing')]) == 2
    assert capsys.readouterr().err == (f'balance-monitor play: {tmp_path}/nothing: no such '
                                       'bag\n')
