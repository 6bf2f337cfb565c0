# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor play`` and ``record``: rosbag2 into DDS and back, where ``ros2 bag`` is absent.

``play`` publishes a bag's messages (serialized, as recorded) at their recorded timing, with
each topic's recorded QoS (``robot_description`` transient-local). ``record`` subscribes to
topics and writes what it hears, serialized as received, to MCAP with rosbags, stamped with
the receive time (as ``ros2 bag record`` does).
"""

import contextlib
from pathlib import Path
import time
from typing import Dict, List, Optional, Sequence

from balance_monitor.bag.files import open_rosbag2, UnreadableRecording
from balance_monitor.nodes.qos import sensor_data_qos
from balance_monitor.nodes.stop_signals import stop_requests
from balance_monitor.params.topic_names import is_topic_name
from msg_conversions.factory import RclpyFactory
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

LATCHED_TOPICS = ('robot_description', 'region/polygon')
DISCOVERY_TIMEOUT_S = 10.0
# Messages record keeps a topic while it writes (2 s of a 500 Hz topic; sensor data's 5 are
# 10 ms): a recorder that falls behind for a moment loses none.
RECORD_QUEUE_DEPTH = 1000
# How often a wait for the next message's time looks for a stop request [s].
STOP_POLL_S = 0.1


class PlayStopped(KeyboardInterrupt):
    """
    A play stopped by SIGINT or SIGTERM before the bag's end.

    A KeyboardInterrupt, so that a caller that does not handle it stops as at Ctrl-C.

    :ivar sent: the messages published until then.
    """

    def __init__(self, sent: int):
        """Keep the count."""
        super().__init__(f'stopped after {sent} messages')
        self.sent = sent


class BagToolError(ValueError):
    """play or record cannot run; the message is one line."""


def _recorded_qos(connection) -> QoSProfile:
    profiles = getattr(connection.ext, 'offered_qos_profiles', None) or []
    latched = connection.topic.lstrip('/') in LATCHED_TOPICS or any(
        profile.durability == QosDurability.TRANSIENT_LOCAL for profile in profiles)
    best_effort = bool(profiles) and all(
        profile.reliability == QosReliability.BEST_EFFORT for profile in profiles)
    return QoSProfile(
        depth=1 if latched else 100, history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _stop_requests(own_context: bool):
    """
    Return SIGINT and SIGTERM as stop requests, for a tool that made its own rclpy context.

    In a caller's context the signals are the caller's: nothing is ever requested here.
    """
    return stop_requests() if own_context else contextlib.nullcontext(lambda: False)


def play(bag: Path, rate: float = 1.0, loop: bool = False,
         context: Optional[Context] = None, topics: Optional[Sequence[str]] = None) -> int:
    """
    Publish a bag at its recorded timing (times ``1 / rate``); return the messages sent.

    SIGINT or SIGTERM stops it between messages (with its own rclpy context).

    :param bag: rosbag2 folder or file.
    :param rate: playback speed factor (2: twice as fast).
    :param loop: start again at the end, until interrupted.
    :param context: rclpy context (initialised here when None).
    :param topics: publish only these (a robot's bag holds many topics, some of types this
        machine lacks); None: all.
    :raises BagToolError: unreadable bag, a topic it lacks, or a message type rclpy does
        not know.
    :raises PlayStopped: SIGINT or SIGTERM before the end.
    """
    if not rate > 0.0:
        raise BagToolError(f'--rate must be positive, got {rate}')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    factory = RclpyFactory()
    own_context = context is None
    context = context or Context()
    if own_context:
        rclpy.init(context=context)
    node = Node('balance_monitor_play', context=context)
    sent = 0
    with _stop_requests(own_context) as stop_requested:
        try:
            try:
                reader = open_rosbag2(Path(bag), typestore)
            except UnreadableRecording as error:
                raise BagToolError(str(error)) from None
            try:
                connections = _chosen(bag, reader.connections, topics)
                publishers = {}
                for connection in connections:
                    try:
                        message_type = factory.message_class(connection.msgtype)
                    except (ImportError, AttributeError, ValueError):
                        raise BagToolError(f'{bag}: unknown message type {connection.msgtype} '
                                           f'on {connection.topic} (--topics leaves it out)'
                                           ) from None
                    publishers[connection.id] = node.create_publisher(
                        message_type, connection.topic, _recorded_qos(connection))
                _await_subscribers(publishers.values(), stop_requested)
                while rclpy.ok(context=context) and not stop_requested():
                    start_wall, start_bag = time.monotonic(), reader.start_time
                    for connection, time_ns, raw in reader.messages(connections=connections):
                        due = start_wall + (time_ns - start_bag) * 1e-9 / rate
                        if not _sleep_until(due, stop_requested):
                            break
                        publishers[connection.id].publish(bytes(raw))
                        sent += 1
                    if not loop:
                        break
            finally:
                reader.close()
        finally:
            node.destroy_node()
            if own_context:
                rclpy.try_shutdown(context=context)
        if stop_requested():
            raise PlayStopped(sent)
    return sent


def _chosen(bag: Path, connections: Sequence, topics: Optional[Sequence[str]]) -> list:
    """Return the connections of the chosen topics (full names: a leading slash or not)."""
    if topics is None:
        return list(connections)
    wanted = {'/' + topic.lstrip('/') for topic in topics}
    present = {'/' + connection.topic.lstrip('/') for connection in connections}
    missing = sorted(wanted - present)
    if missing:
        raise BagToolError(f'{bag}: no topic {", ".join(missing)}; the bag has '
                           f'{", ".join(sorted(present)) or "nothing"}')
    return [connection for connection in connections
            if '/' + connection.topic.lstrip('/') in wanted]


def _await_subscribers(publishers, stop_requested, timeout_s: float = 3.0) -> None:
    """Wait until every publisher is matched (the first messages would be lost otherwise)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not stop_requested() and any(
            publisher.get_subscription_count() == 0 for publisher in publishers):
        time.sleep(0.05)


def _sleep_until(deadline: float, stop_requested) -> bool:
    """Sleep until ``deadline`` (time.monotonic); return False if a stop is requested first."""
    while not stop_requested():
        delay = deadline - time.monotonic()
        if delay <= 0.0:
            return True
        time.sleep(min(delay, STOP_POLL_S))
    return False


def record(out: Path, topics: Sequence[str], duration_s: Optional[float] = None,
           context: Optional[Context] = None) -> Optional[Dict[str, int]]:
    """
    Record topics to a new MCAP bag until ``duration_s`` passes or SIGINT/SIGTERM.

    :param out: bag folder to create (must not exist).
    :param topics: topic names (relative ones resolve in the root namespace; a topic named
        twice is recorded once).
    :param duration_s: stop after this long [s] (None: until interrupted).
    :param context: rclpy context (initialised here when None).
    :return: messages written per topic; None when stopped while the topics were still
        being looked for (nothing is written then).
    :raises BagToolError: no topic, a name that is not a topic's, output exists, a topic
        never appeared within 10 s, or its type is not installed here.
    """
    names = _full_names(topics)
    out = Path(out)
    if out.exists():
        raise BagToolError(f'{out}: already exists')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    own_context = context is None
    context = context or Context()
    if own_context:
        rclpy.init(context=context)
    node = Node('balance_monitor_record', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    counts = dict.fromkeys(names, 0)
    with _stop_requests(own_context) as stop_requested:
        try:
            types = _discover(node, executor, names, stop_requested)
            if types is None:   # stopped before anything was written
                return None
            factory = RclpyFactory()
            for name in names:   # before anything is written
                try:
                    factory.message_class(types[name])
                except (ImportError, AttributeError, ValueError):
                    raise BagToolError(f'cannot record {name}: its type {types[name]} is not '
                                       'installed here') from None
                if types[name] not in typestore.types:
                    raise BagToolError(f'cannot record {name}: rosbags does not know its type '
                                       f'{types[name]}')
            writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
            with writer:
                connections = {name: writer.add_connection(name, types[name], typestore=typestore)
                               for name in names}
                for name in names:
                    latched = name.lstrip('/') in LATCHED_TOPICS
                    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.TRANSIENT_LOCAL) if latched \
                        else sensor_data_qos(RECORD_QUEUE_DEPTH)

                    def write(raw, name=name):
                        writer.write(connections[name], time.time_ns(), raw)
                        counts[name] += 1
                    node.create_subscription(factory.message_class(types[name]), name, write, qos,
                                             raw=True)
                deadline = None if duration_s is None else time.monotonic() + duration_s
                while not stop_requested() and rclpy.ok(context=context) and (
                        deadline is None or time.monotonic() < deadline):
                    executor.spin_once(timeout_sec=0.1)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.shutdown()
            node.destroy_node()
            if own_context:
                rclpy.try_shutdown(context=context)
    return counts


def _full_names(topics: Sequence[str]) -> List[str]:
    """
    Return the full names of topics to record, each once, in order.

    :raises BagToolError: none, or a name that is not a topic's: a private one (``~/x``) too,
        as no node's name is there to resolve it under.
    """
    if not topics:
        raise BagToolError('no topic to record')
    for topic in topics:
        if not is_topic_name(topic) or topic.startswith('~'):
            raise BagToolError(f'{topic!r} is not a topic name to record (letters, digits and '
                               'underscores between slashes, relative or absolute)')
    return list(dict.fromkeys('/' + topic.lstrip('/') for topic in topics))


def _discover(node: Node, executor, names: Sequence[str],
              stop_requested) -> Optional[Dict[str, str]]:
    """Return each topic's type once every one has a publisher; None if asked to stop first."""
    deadline = time.monotonic() + DISCOVERY_TIMEOUT_S
    types: Dict[str, str] = {}
    while time.monotonic() < deadline:
        if stop_requested():
            return None
        types = {name: kinds[0] for name, kinds in node.get_topic_names_and_types()}
        if all(name in types for name in names):
            return {name: types[name] for name in names}
        executor.spin_once(timeout_sec=0.1)
    missing = [name for name in names if name not in types]
    raise BagToolError(f'no publisher of {", ".join(missing)} within {DISCOVERY_TIMEOUT_S:g} s')
