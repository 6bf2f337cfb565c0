# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor play`` and ``record``: rosbag2 into DDS and back, where ``ros2 bag`` is absent.

``play`` publishes a bag's messages (serialized, as recorded) at their recorded timing, with
each topic's recorded QoS (``robot_description`` transient-local), under its node's namespace
(see :data:`ROOT_TOPICS`), and with ``clock_hz`` the bag's time on ``/clock``. ``record``
subscribes to topics and writes what it hears, serialized as received, to MCAP with rosbags,
stamped with the receive time (as ``ros2 bag record`` does).

Each takes a ``--ros-args`` command line (namespace, remappings, parameters such as
``use_sim_time``) and spins its node while it works, so that its parameter services answer
(``ros2 param list``) and the stop signals are read between callbacks.
"""

import contextlib
from pathlib import Path
import time
from typing import Dict, Optional, Sequence

from balance_monitor.bag.files import open_rosbag2, UnreadableRecording
from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.nodes.base import init_own_context, own_node
from balance_monitor.nodes.qos import CLOCK_QOS, sensor_data_qos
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
from rosgraph_msgs.msg import Clock

LATCHED_TOPICS = ('robot_description', 'region/polygon')
DISCOVERY_TIMEOUT_S = 10.0
# Messages record keeps a topic while it writes (2 s of a 500 Hz topic; sensor data's 5 are
# 10 ms): a recorder that falls behind for a moment loses none.
RECORD_QUEUE_DEPTH = 1000
# How often a wait for the next message's time looks for a stop request [s].
STOP_POLL_S = 0.1
# How often a play serves its node's services at least [s]: also when its waits are short
# (2 ms between frames at 500 Hz) or it is behind its bag's timing and never waits. A spin
# costs 0.1-0.4 ms: spinning in every 2 ms wait doubled play's CPU time.
SERVICE_POLL_S = 0.05
# Topics that stay in the root namespace however the play's node is namespaced, as ROS keeps
# them there; play publishes all others under its namespace (``-r __ns:=/robot1``: a bag's
# /joint_states on /robot1/joint_states).
ROOT_TOPICS = ('/clock', '/diagnostics', '/parameter_events', '/rosout', '/tf', '/tf_static')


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


class BagToolError(BalanceMonitorError, ValueError):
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


def _played_name(topic: str) -> str:
    """Return the name play publishes a recorded topic under: relative but for ROOT_TOPICS."""
    full = '/' + topic.lstrip('/')
    return full if full in ROOT_TOPICS else full[1:]


def _time_message(time_ns: int):
    """Return a builtin_interfaces/Time of nanoseconds."""
    message = Clock()
    message.clock.sec, message.clock.nanosec = divmod(int(time_ns), 10**9)
    return message.clock


class _Pacer:
    """
    Waits for each message's time at ``rate``, serving the play's node meanwhile.

    The node is spun at least every ``SERVICE_POLL_S`` (so its services answer within about
    that, even when the play is behind and never waits), and through every wait of that
    length or longer; shorter waits between frames are slept. With a clock publisher the bag's
    time is published at ``clock_hz`` [Hz of wall time]: held at the bag's start until the
    play starts, then running at ``rate``, never past the next message's time (so never out of
    the bag's span).
    """

    def __init__(self, executor, stop_requested, start_ns: int, rate: float,
                 clock=None, clock_hz: Optional[float] = None):
        """Hold the clock at the bag's start until :meth:`start`."""
        self.executor = executor
        self.stop_requested = stop_requested
        self.rate = rate
        self.clock = clock
        self.clock_period_s = 1.0 / clock_hz if clock_hz else None
        self.start_ns = start_ns
        self.start_wall: Optional[float] = None
        self.next_ns = start_ns
        now = time.monotonic()
        self.next_tick = now
        self.next_spin = now

    def start(self) -> None:
        """Start (or start again) the bag's time now."""
        self.start_wall = time.monotonic()
        self.next_ns = self.start_ns

    def _bag_time_ns(self, now: float) -> int:
        if self.start_wall is None:
            return self.start_ns
        return min(self.next_ns, self.start_ns + int((now - self.start_wall) * self.rate * 1e9))

    def _serve(self, now: float, until: float) -> None:
        """Publish the clock if it is due; serve the node, or sleep, until ``until`` at most."""
        if self.clock is not None:
            if now >= self.next_tick:
                self.clock.publish(Clock(clock=_time_message(self._bag_time_ns(now))))
                self.next_tick = max(self.next_tick + self.clock_period_s, now)
            until = min(until, self.next_tick)
        until = min(until, now + STOP_POLL_S)
        if now >= self.next_spin or until - now >= SERVICE_POLL_S:
            self.executor.spin_once(timeout_sec=max(0.0, until - now))
            self.next_spin = time.monotonic() + SERVICE_POLL_S
        elif until > now:
            time.sleep(min(until, self.next_spin) - now)

    def wait_for(self, time_ns: int) -> bool:
        """Wait until a message of the bag's time ``time_ns`` is due; False at a stop request."""
        self.next_ns = time_ns
        due = self.start_wall + (time_ns - self.start_ns) * 1e-9 / self.rate
        try:
            while not self.stop_requested():
                now = time.monotonic()
                if now >= due:
                    if now >= self.next_spin or (self.clock is not None and
                                                 now >= self.next_tick):
                        self._serve(now, now)
                    return True
                self._serve(now, due)
        except ExternalShutdownException:   # the caller's context was shut down
            pass
        return False

    def await_subscribers(self, publishers, timeout_s: float = 3.0) -> None:
        """Wait until every publisher is matched (the first messages would be lost otherwise)."""
        deadline = time.monotonic() + timeout_s
        while not self.stop_requested() and any(
                publisher.get_subscription_count() == 0 for publisher in publishers):
            now = time.monotonic()
            if now >= deadline:
                break
            self._serve(now, min(deadline, now + 0.05))


def play(bag: Path, rate: float = 1.0, loop: bool = False,
         context: Optional[Context] = None, topics: Optional[Sequence[str]] = None,
         clock_hz: Optional[float] = None, args: Optional[Sequence[str]] = None) -> int:
    """
    Publish a bag at its recorded timing (times ``1 / rate``); return the messages sent.

    Its node (``balance_monitor_play``) is spun while it plays: its services answer. A
    recorded topic is published under the node's namespace, but for :data:`ROOT_TOPICS`;
    remappings apply to it as to any name. SIGINT or SIGTERM stops it between messages (with
    its own rclpy context).

    :param bag: rosbag2 folder or file.
    :param rate: playback speed factor (2: twice as fast).
    :param loop: start again at the end, until interrupted.
    :param context: rclpy context (initialised here when None).
    :param topics: publish only these (a robot's bag holds many topics, some of types this
        machine lacks); None: all.
    :param clock_hz: publish the bag's time on ``/clock`` this often [Hz of wall time], as
        ``ros2 bag play --clock`` does (a recorded /clock is then not played); None: not.
    :param args: the command line rclpy is initialised with (``--ros-args ...``), when
        ``context`` is None; None: no ROS arguments.
    :raises BagToolError: unreadable bag, a topic it lacks, a message type rclpy does not
        know.
    :raises RosArgumentsError: ROS arguments rcl or the node cannot take.
    :raises PlayStopped: SIGINT or SIGTERM before the end.
    """
    if not rate > 0.0:
        raise BagToolError(f'--rate must be positive, got {rate}')
    if clock_hz is not None and not clock_hz > 0.0:
        raise BagToolError(f'--clock must be positive, got {clock_hz}')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    factory = RclpyFactory()
    own_context = context is None
    context = context or Context()
    sent = 0
    with _stop_requests(own_context) as stop_requested:
        if own_context:
            init_own_context(context, args or ())
        node = executor = None
        try:
            node = own_node('balance_monitor_play', context)
            # Not the EventsExecutor: it enables faulthandler in the caller's process, which
            # fails where standard error is no file (pytest's capture); the pacer's spins are
            # few (about 20 a second).
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            try:
                reader = open_rosbag2(Path(bag), typestore)
            except UnreadableRecording as error:
                raise BagToolError(str(error)) from None
            try:
                connections = _chosen(bag, reader.connections, topics)
                if clock_hz is not None:
                    connections = [connection for connection in connections
                                   if '/' + connection.topic.lstrip('/') != '/clock']
                publishers = {}
                for connection in connections:
                    try:
                        message_type = factory.message_class(connection.msgtype)
                    except (ImportError, AttributeError, ValueError):
                        raise BagToolError(f'{bag}: unknown message type {connection.msgtype} '
                                           f'on {connection.topic} (--topics leaves it out)'
                                           ) from None
                    publishers[connection.id] = node.create_publisher(
                        message_type, _played_name(connection.topic), _recorded_qos(connection))
                # A bag without messages has no time to publish (rosbags: start after end).
                clock = None if clock_hz is None or reader.end_time < reader.start_time else \
                    node.create_publisher(Clock, '/clock', CLOCK_QOS)
                pacer = _Pacer(executor, stop_requested, reader.start_time, rate, clock,
                               clock_hz)
                pacer.await_subscribers(publishers.values())
                while rclpy.ok(context=context) and not stop_requested():
                    pacer.start()
                    for connection, time_ns, raw in reader.messages(connections=connections):
                        if not pacer.wait_for(time_ns):
                            break
                        publishers[connection.id].publish(bytes(raw))
                        sent += 1
                    if not loop:
                        break
            finally:
                reader.close()
        except ExternalShutdownException:   # the caller's context was shut down
            pass
        finally:
            if executor is not None:
                executor.shutdown()
            if node is not None:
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


def record(out: Path, topics: Sequence[str], duration_s: Optional[float] = None,
           context: Optional[Context] = None,
           args: Optional[Sequence[str]] = None) -> Optional[Dict[str, int]]:
    """
    Record topics to a new MCAP bag until ``duration_s`` passes or SIGINT/SIGTERM.

    Its node (``balance_monitor_record``) is spun all along: its services answer. Each
    message is stamped with the node's clock when received: the system time, or with
    ``use_sim_time`` the latest /clock (0 until one is heard), as ``ros2 bag record`` does.

    :param out: bag folder to create (must not exist).
    :param topics: topic names (relative ones resolve in the node's namespace, ``/`` unless
        ``args`` give one, and remappings apply; a topic named twice is recorded once).
    :param duration_s: stop after this long [s] (None: until interrupted).
    :param context: rclpy context (initialised here when None).
    :param args: the command line rclpy is initialised with (``--ros-args ...``), when
        ``context`` is None; None: no ROS arguments.
    :return: messages written per topic (full names); None when stopped while the topics
        were still being looked for (nothing is written then).
    :raises BagToolError: no topic, a name that is not a topic's, output exists, a topic
        never appeared within 10 s, or its type is not installed here.
    :raises RosArgumentsError: ROS arguments rcl or the node cannot take.
    """
    _check_topic_names(topics)
    out = Path(out)
    if out.exists():
        raise BagToolError(f'{out}: already exists')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    own_context = context is None
    context = context or Context()
    counts = None
    with _stop_requests(own_context) as stop_requested:
        if own_context:
            init_own_context(context, args or ())
        node = executor = None
        try:
            node = own_node('balance_monitor_record', context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            names = list(dict.fromkeys(node.resolve_topic_name(topic) for topic in topics))
            counts = dict.fromkeys(names, 0)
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
            clock = node.get_clock()
            with writer:
                connections = {name: writer.add_connection(name, types[name], typestore=typestore)
                               for name in names}
                for name in names:
                    latched = any(name == '/' + topic or name.endswith('/' + topic)
                                  for topic in LATCHED_TOPICS)
                    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.TRANSIENT_LOCAL) if latched \
                        else sensor_data_qos(RECORD_QUEUE_DEPTH)

                    def write(raw, name=name):
                        writer.write(connections[name], clock.now().nanoseconds, raw)
                        counts[name] += 1
                    node.create_subscription(factory.message_class(types[name]), name, write, qos,
                                             raw=True)
                deadline = None if duration_s is None else time.monotonic() + duration_s
                while not stop_requested() and rclpy.ok(context=context) and (
                        deadline is None or time.monotonic() < deadline):
                    executor.spin_once(timeout_sec=STOP_POLL_S if deadline is None else
                                       max(0.0, min(STOP_POLL_S, deadline - time.monotonic())))
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
            if own_context:
                rclpy.try_shutdown(context=context)
    return counts


def _check_topic_names(topics: Sequence[str]) -> None:
    """
    Check the names of topics to record, before a node is there to resolve them.

    :raises BagToolError: none, or a name that is not a topic's: a private one (``~/x``) too,
        as the recorder's node is no topic's owner.
    """
    if not topics:
        raise BagToolError('no topic to record')
    for topic in topics:
        if not is_topic_name(topic) or topic.startswith('~'):
            raise BagToolError(f'{topic!r} is not a topic name to record (letters, digits and '
                               'underscores between slashes, relative or absolute)')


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
