# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor sim SCENE --ros``: the simulation's sensors on DDS, the real nodes' answers.

:class:`RosBridge` is a :class:`~balance_monitor.sim.run.Consumer`: it publishes every sensor
frame with its ``/clock`` (the nodes run with ``use_sim_time``), then the sensors
(``qos_profile_sensor_data``): each wrench topic of the monitor's configuration
(WrenchStamped), ``base_pose`` (PoseStamped, the free joint: ground truth), ``com_commanded``
(PointStamped, the IK's CoM) and ``joint_states`` last, as the offline consumer feeds them;
``robot_description`` is latched (reliable, transient-local, depth 1), and so is the fall
(``sim/fall``, JSON). It subscribes to what the nodes answer: ``com`` (stamped with the
frame it is for), ``region/margin``, ``region/commanded_margin``, ``com_target`` (followed by
``track_target`` scenes), ``chebyshev/com_radius``, ``contacts`` and ``region/polygon``, and
fills a :class:`~balance_monitor.sim.monitor_trace.MonitorTrace` as the offline consumer does.

Lock-step (the default): after publishing a frame it spins until the nodes have answered it
(``com`` with the frame's stamp, then its margin, or a region that gives none; no answer is
awaited for a frame the estimator's ``max_rate`` holds back), so the run goes as fast as the
nodes keep up and they see every frame, as offline. A frame not answered within
:data:`RESEND_S` is published again (a best-effort sample lost; the first frame, while the
nodes still build the robot's model); none within ``answer_timeout_s`` is an error.
With ``lock_step=False`` (``--realtime``) it awaits the first frame's answer only (the
nodes are ready), then publishes and takes what has come (a thread spins the node): the run
is paced by the wall clock, and margins are placed on the frames through ``com``'s stamps.

By default the bridge starts the nodes itself: ``monitor --ros-args --params-file <the
scene's monitor_config> -p use_sim_time:=true``, in the bridge's namespace, with its topic
remaps, and stops them at the end. ``start_nodes=False``: the user starts them (``ros2
launch balance_monitor sim.launch.py``); the bridge waits for their subscriptions.
"""

from collections import deque
import contextlib
import ctypes
import functools
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Callable, Deque, Dict, List, Optional, Sequence

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.core.polygon import EquilibriumPolygon
from balance_monitor.core.status import Status
from balance_monitor.nodes.base import (init_own_context, own_node, shutdown_watchdog,
                                        split_ros_arguments)
from balance_monitor.nodes.qos import CLOCK_QOS, LATCHED_QOS, OUTPUT_QOS, sensor_data_qos
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import ESTIMATOR_PARAMETERS, REGION_PARAMETERS, stage_values
from balance_monitor.params.topic_names import OUTPUT_TOPICS, resolve_topic
from balance_monitor.pipeline.rate_limit import RateLimit
from balance_monitor.pipeline.routes import PUBLICATIONS, subscription_counts
from balance_monitor.robot.robot_model import RobotModel
from balance_monitor.sim.messages import CLOCK_TYPE, FrameEncoder, JOINT_STATE_TYPE, WRENCH_TYPE
from balance_monitor.sim.monitor_trace import MonitorTrace, Region
from balance_monitor.sim.offline import fall_json, FALL_TOPIC, Recorder
from balance_monitor.sim.run import StartInfo
from balance_monitor.sim.scene import Scene, SceneError
from balance_monitor.sim.simulation import Fall, SensorFrame
from geometry_msgs.msg import PointStamped, PolygonStamped
from msg_conversions.contacts import read_contacts
from msg_conversions.factory import RclpyFactory
from msg_conversions.serialized import read_float64, read_point_stamped
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import String

NODE_NAME = 'balance_monitor_sim'
# Sensor samples kept by the publishers (sensor data's depth).
SENSOR_DEPTH = 5
# The nodes' answers are kept this deep here: none is lost while the bridge publishes.
ANSWER_DEPTH = 100
# A frame not answered this long is published again [s] (wall).
RESEND_S = 0.5
# The longest wait for one frame's answer [s]; the first frame's includes the nodes' start.
ANSWER_TIMEOUT_S = 10.0
FIRST_ANSWER_TIMEOUT_S = 60.0
# The longest wait for the nodes' subscriptions [s]; when the user starts them, longer.
GRAPH_TIMEOUT_S = 60.0
EXTERNAL_GRAPH_TIMEOUT_S = 300.0
# After the graph has every subscription, the endpoints' pairs must match too [s].
SETTLE_S = 0.5
# How long the nodes may take to stop at the end [s].
STOP_TIMEOUT_S = 20.0
# Not in lock-step, the last answers are awaited at the end until none came for this long
# [s], for at most LAST_ANSWERS_S.
QUIET_S = 0.5
LAST_ANSWERS_S = 10.0
PR_SET_PDEATHSIG = 1   # prctl(2)
ANSWER_QOS = QoSProfile(depth=ANSWER_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                        history=HistoryPolicy.KEEP_LAST)


class BridgeError(BalanceMonitorError, RuntimeError):
    """The nodes did not start or stopped answering; the message says which and why."""


def node_arguments(ros_args: Sequence[str], namespace: str) -> List[str]:
    """
    Return the ``--ros-args`` the started nodes get from the bridge's command line.

    The namespace (the bridge's, as resolved), the plain topic remaps and the log level;
    not node-name remaps (``__node``: they would rename all three of ``monitor``), parameters
    or remaps for a named node (``balance_monitor_sim:...``).
    """
    forwarded = [] if namespace == '/' else ['-r', f'__ns:={namespace}']
    for flag, value in split_ros_arguments(ros_args)[1]:
        source = value.partition(':=')[0]
        if flag in ('-r', '--remap') and value and not source.startswith('__') and \
                ':' not in source:
            forwarded += ['-r', value]
        elif flag == '--log-level':
            forwarded += ['--log-level', value or 'info']
    if '--log-level' not in forwarded:
        forwarded += ['--log-level', 'warn']
    return forwarded


# The nodes' outputs the bridge takes (a trace, a bag): all but the visualisations.
ANSWERS = tuple(publication for publication in PUBLICATIONS
                if publication.topic not in ('contacts/frames', 'region/markers'))
MARGIN_TOPICS = ('region/margin', 'region/target_margin', 'region/commanded_margin')


class _Answers:
    """
    What the nodes answered, placed on the frames by stamp [ns].

    ``com`` carries its frame's stamp; ``region/margin`` (an unstamped Float64) belongs to the
    ``com`` received last before it, as the region stage publishes it on that ``com``. The
    other answers belong to the frame the bridge published last in lock-step (the nodes
    answer one frame at a time, and some of a frame's answers come before its ``com``), else
    to the last ``com``'s frame.
    """

    def __init__(self, lock_step: bool):
        """Start with no answer."""
        self.lock_step = lock_step
        self.current_ns: Optional[int] = None   # the frame published last
        self.last_com_ns: Optional[int] = None
        # stamp [ns] -> topic -> value
        self.by_stamp: Dict[int, Dict[str, object]] = {}
        # A margin came after the last com.
        self.margin_after_com = False
        self.target_m: Optional[np.ndarray] = None
        self.com_radius_m = 0.0
        self.region: Optional[Region] = None
        # The latest region gives no margin (it is empty).
        self.region_empty = False
        self.received = 0

    def owner(self, topic: str) -> Optional[int]:
        """Return the stamp of the frame an answer on ``topic`` belongs to (None: none yet)."""
        if topic == 'region/margin' or not self.lock_step:
            return self.last_com_ns
        return self.current_ns

    def on_com(self, stamp_ns: int, com_m: np.ndarray) -> None:
        """Take a ``com``: the frame it is stamped with is being answered."""
        self.last_com_ns = stamp_ns
        self.margin_after_com = False
        self.by_stamp.setdefault(stamp_ns, {})['com'] = com_m

    def on_margin(self, topic: str, value: float) -> None:
        """Take one of the margins."""
        stamp_ns = self.owner(topic)
        if stamp_ns is not None:
            self.by_stamp.setdefault(stamp_ns, {})[topic] = value
        if topic == 'region/margin':
            self.margin_after_com = True

    def answered(self, stamp_ns: int) -> bool:
        """Whether the nodes answered a frame: its com, then its margin or an empty region."""
        return self.last_com_ns == stamp_ns and (self.margin_after_com or self.region_empty)


class RosBridge:
    """
    The simulation's consumer on DDS (see the module's description).

    :param scene: the scene (its ``monitor_config`` is the nodes' parameter file).
    :param ros_args: the command line's ROS arguments, ``--ros-args ...`` (a leading program
        name is ignored, a missing ``--ros-args`` implied): namespace, remaps.
    :param start_nodes: start ``monitor`` (else the user starts the nodes).
    :param lock_step: wait for each frame's answer (else only publish: ``--realtime``).
    :param recorder: where the inputs and the nodes' answers are written (a
        :class:`~balance_monitor.sim.offline.Recorder`), or None.
    :param answer_timeout_s: the longest wait for a frame's answer [s].
    :param log: prints a progress line (the nodes' start).
    :raises SceneError: the monitor's parameter file is invalid.
    """

    def __init__(self, scene: Scene, ros_args: Sequence[str] = (), start_nodes: bool = True,
                 lock_step: bool = True, recorder: Optional[Recorder] = None,
                 answer_timeout_s: float = ANSWER_TIMEOUT_S,
                 log: Callable[[str], None] = lambda line: None):
        """Read the nodes' configuration (DDS is joined in :meth:`start`)."""
        self.scene = scene
        # From --ros-args on: a command line's program name (rclpy's argv[0]) is left out, and
        # the --ros-args that argparse took (the CLI's REMAINDER) is put back.
        tokens = list(ros_args[1:] if ros_args and not ros_args[0].startswith('-')
                      else ros_args)
        self.ros_args = tokens if not tokens or tokens[0] == '--ros-args' else \
            ['--ros-args', *tokens]
        self.start_nodes = start_nodes
        self.lock_step = lock_step
        self.recorder = recorder
        self.answer_timeout_s = answer_timeout_s
        self.log = log
        try:
            parameters = read_config(scene.monitor_config)
            estimator = stage_values(ESTIMATOR_PARAMETERS,
                                     parameters['contact_estimator'].__getitem__)
            region = stage_values(REGION_PARAMETERS, parameters['balance_region'].__getitem__)
        except ValueError as error:
            raise SceneError(f'{scene.path.name}: monitor_config {scene.monitor_config}: '
                             f'{error}') from None
        self.encoder = FrameEncoder(estimator['world_frame'], estimator['base_pose_type'])
        try:
            self._subscriptions = {topic: count for topic, count in
                                   subscription_counts(parameters).items()
                                   if topic not in OUTPUT_TOPICS}
        except ValueError as error:
            raise SceneError(f'{scene.path.name}: monitor_config {scene.monitor_config}: '
                             f'{error}') from None
        self._output_rate = RateLimit(estimator['max_rate'])
        self.contact_names = tuple(parameters['contact_estimator'].get('contacts.names', ()))
        self._gravity_mps2 = float(region['gravity'])
        self._mass_kg = float(region['mass'])
        self.trace = MonitorTrace()
        self.answers = _Answers(lock_step)
        self.timings_s = {'publish': 0.0, 'wait': 0.0, 'bag': 0.0}
        self.resent = 0
        self.frames = 0
        self.context: Optional[Context] = None
        self.node: Optional[Node] = None
        self.executor: Optional[EventsExecutor] = None
        self.nodes_process: Optional[subprocess.Popen] = None
        self._factory = RclpyFactory()
        self._publishers: Dict[str, object] = {}
        self._contacts_data: Optional[bytes] = None
        # Frames not yet in the trace (not in lock-step: their answers may still come).
        self._pending: Deque[tuple] = deque()
        # Not in lock-step, a thread spins the node; the recorder is shared with it.
        self._spinner: Optional[threading.Thread] = None
        self._stop_spinning = threading.Event()
        self._recorder_lock = threading.Lock()
        # SIGINT and SIGTERM noted while DDS is joined, and the handlers before.
        self._signals: List[int] = []
        self._previous_handlers: Dict[int, object] = {}

    # --- start ---------------------------------------------------------------------------

    def start(self, info: StartInfo) -> None:
        """
        Join DDS, start the nodes (or wait for them), publish ``robot_description``.

        :raises RosArgumentsError: ROS arguments rcl or the node cannot take.
        :raises BridgeError: the nodes did not come up.
        """
        self._defer_signals()
        context = Context()
        init_own_context(context, ['balance-monitor', *self.ros_args])
        self.context = context
        self.node = own_node(NODE_NAME, self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        if not self._mass_kg:   # the nodes take it from robot_description, and so does this
            self._mass_kg = RobotModel(info.urdf_xml).mass_kg
        self._advertise(info)
        namespace = self.node.get_namespace()
        if self.start_nodes:
            command = [sys.executable, '-c',
                       'import sys; from balance_monitor.nodes.monitor import main; '
                       'sys.exit(main())',
                       '--ros-args', '--params-file', str(self.scene.monitor_config),
                       '-p', 'use_sim_time:=true', *node_arguments(self.ros_args, namespace)]
            # Its own process group: a Ctrl-C at the terminal is the bridge's to pass on; and
            # a SIGTERM if the bridge's process dies without stopping it (killed).
            self.nodes_process = subprocess.Popen(command, start_new_session=True,
                                                  preexec_fn=_end_with_parent)
        started = time.monotonic()
        self._await_graph(self._node_subscriptions(namespace))
        self.log(f'live: the nodes subscribe after {time.monotonic() - started:.1f} s')
        self._publish('robot_description', 'std_msgs/msg/String',
                      serialize_message(String(data=info.urdf_xml)), 0)

    def _spin_until_stopped(self) -> None:
        try:
            while not self._stop_spinning.is_set() and rclpy.ok(context=self.context):
                self.executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    def _advertise(self, info: StartInfo) -> None:
        """
        Create the inputs' publishers and the answers' subscriptions.

        Before the nodes are awaited: by the first frame every pair of endpoints has matched.
        """
        node, sensors = self.node, sensor_data_qos(SENSOR_DEPTH)
        self._publishers['/clock'] = node.create_publisher(
            self._factory.message_class(CLOCK_TYPE), '/clock', CLOCK_QOS)
        for geometry in info.scene.contact_geometries:
            if geometry.wrench_topic:
                self._publishers[geometry.wrench_topic] = node.create_publisher(
                    self._factory.message_class(WRENCH_TYPE), geometry.wrench_topic, sensors)
        self._publishers['base_pose'] = node.create_publisher(
            self._factory.message_class(self.encoder.base_pose_msgtype), 'base_pose', sensors)
        self._publishers['joint_states'] = node.create_publisher(
            self._factory.message_class(JOINT_STATE_TYPE), 'joint_states', sensors)
        self._publishers['com_commanded'] = node.create_publisher(PointStamped,
                                                                  'com_commanded', OUTPUT_QOS)
        self._publishers['robot_description'] = node.create_publisher(
            String, 'robot_description', LATCHED_QOS)
        self._publishers[FALL_TOPIC] = node.create_publisher(String, FALL_TOPIC, LATCHED_QOS)
        for answer in ANSWERS:
            node.create_subscription(
                self._factory.message_class(answer.message_type), answer.topic,
                functools.partial(self._on_answer, answer.topic),
                LATCHED_QOS if answer.latched else ANSWER_QOS, raw=True)

    def _node_subscriptions(self, namespace: str) -> Dict[str, int]:
        """Return the subscriptions the nodes make to the bridge's topics, by full name."""
        return {resolve_topic(topic, namespace): count
                for topic, count in self._subscriptions.items()}

    def _nodes_failed(self) -> Optional[str]:
        process = self.nodes_process
        if process is not None and process.poll() is not None:
            return f'monitor ended with status {process.returncode}'
        return None

    def _await_graph(self, expected: Dict[str, int]) -> None:
        """Spin until the nodes' subscriptions are in the graph, then SETTLE_S more."""
        timeout_s = GRAPH_TIMEOUT_S if self.start_nodes else EXTERNAL_GRAPH_TIMEOUT_S
        started = time.monotonic()
        announced = self.start_nodes
        while True:
            failed = self._nodes_failed()
            if failed:
                raise BridgeError(f'the nodes did not start: {failed}')
            found = {topic: self.node.count_subscribers(topic) for topic in expected}
            short = sorted(topic for topic, count in expected.items() if found[topic] < count)
            if not short:
                break
            waited_s = time.monotonic() - started
            if waited_s > timeout_s:
                raise BridgeError(f'after {timeout_s:g} s the nodes still do not subscribe to '
                                  + ', '.join(f'{topic} ({found[topic]} of {expected[topic]})'
                                              for topic in short))
            if not announced and waited_s > 2.0:
                announced = True
                namespace = self.node.get_namespace()
                self.log(f'live: waiting for the nodes (monitor --ros-args --params-file '
                         f'{self.scene.monitor_config} -p use_sim_time:=true'
                         + ('' if namespace == '/' else f' -r __ns:={namespace}')
                         + f') to subscribe to {", ".join(short)}')
            self._spin_once(0.05)
        self._spin_for(SETTLE_S)

    def _spin_for(self, duration_s: float) -> None:
        deadline = time.monotonic() + duration_s
        while (left := deadline - time.monotonic()) > 0.0:
            self._spin_once(min(left, 0.05))

    def _spin_once(self, timeout_s: float) -> None:
        """Take one callback (or wait ``timeout_s`` [s]); then a signal that came meanwhile."""
        self.executor.spin_once(timeout_sec=timeout_s)
        self._deliver_signals()

    def _defer_signals(self) -> None:
        """
        Note SIGINT and SIGTERM, to act on them between callbacks (in the main thread only).

        A KeyboardInterrupt raised inside a callback would make rclpy log it as a FATAL
        exception with its traceback; noted, it is raised where the bridge spins or is called
        (:meth:`_deliver_signals`), by the handler that was in place.
        """
        if threading.current_thread() is not threading.main_thread() or \
                self._previous_handlers:
            return
        self._previous_handlers = {
            number: signal.signal(number, lambda signum, frame: self._signals.append(signum))
            for number in (signal.SIGINT, signal.SIGTERM)}

    def _stop_deferring(self) -> Dict[int, object]:
        """Put the handlers before the bridge's back; return them."""
        handlers, self._previous_handlers = self._previous_handlers, {}
        for number, handler in handlers.items():
            signal.signal(number, handler)
        return handlers

    def _deliver_signals(self, handlers: Optional[Dict[int, object]] = None) -> None:
        """Act on a signal noted, as the handler before the bridge's would have (it raises)."""
        if not self._signals:
            return
        signum = self._signals[0]
        self._signals.clear()
        handler = (self._stop_deferring() if handlers is None else handlers).get(signum)
        if callable(handler):
            handler(signum, None)   # KeyboardInterrupt, or the CLI's Terminated
        raise KeyboardInterrupt

    # --- answers -------------------------------------------------------------------------

    def _on_answer(self, topic: str, data: bytes) -> None:
        answers = self.answers
        answers.received += 1
        if topic == 'com':
            reading = read_point_stamped(data, topic)
            answers.on_com(reading.stamp.sec * 10**9 + reading.stamp.nanosec, reading.point_m)
        elif topic in MARGIN_TOPICS:
            answers.on_margin(topic, read_float64(data, topic))
        elif topic == 'chebyshev/com_radius':
            answers.com_radius_m = read_float64(data, topic)
            self._keep('com_radius', answers.com_radius_m)
        elif topic == 'com_target':
            answers.target_m = read_point_stamped(data, topic).point_m
            self._keep('target', answers.target_m)
        elif topic == 'contacts':
            self._contacts_data = data
        elif topic == 'region/polygon':
            self._on_polygon(deserialize_message(data, PolygonStamped))
            self._keep('region', answers.region)
        if self.recorder is not None:
            owner = answers.owner(topic)
            self._write('write_outputs', 0 if owner is None else owner, [(topic, bytes(data))])

    def _keep(self, key: str, value) -> None:
        """Not in lock-step, note what came on the frame it came for (the trace at the end)."""
        if not self.lock_step:
            owner = self.answers.owner(key)
            if owner is not None:
                self.answers.by_stamp.setdefault(owner, {})[key] = value

    def _on_polygon(self, message: PolygonStamped) -> None:
        vertices = np.array([[point.x, point.y] for point in message.polygon.points],
                            dtype=float).reshape(-1, 2)
        self.answers.region_empty = len(vertices) == 0
        contacts = ()
        if self._contacts_data is not None:   # the contact set the polygon was computed for
            contacts = read_contacts(self._contacts_data, self.contact_names).contacts
        polygon = EquilibriumPolygon(Status.FEASIBLE if len(vertices) else Status.INFEASIBLE,
                                     vertices)
        self.answers.region = Region(polygon, tuple(contacts), self._mass_kg,
                                     self._gravity_mps2)

    # --- frames --------------------------------------------------------------------------

    def _publish(self, topic: str, msgtype: str, data: bytes, stamp_ns: int) -> None:
        """Publish one serialized input (a sensor's with sensor data QoS); record it."""
        publisher = self._publishers.get(topic)
        if publisher is None:
            publisher = self._publishers[topic] = self.node.create_publisher(
                self._factory.message_class(msgtype), topic, sensor_data_qos(SENSOR_DEPTH))
        publisher.publish(data)
        if self.recorder is not None:
            self._write('write_input', topic, msgtype, stamp_ns, data)

    def _write(self, method: str, *args) -> None:
        """Call one of the recorder's methods (from either thread, one at a time)."""
        with self._recorder_lock:
            started = time.perf_counter()
            getattr(self.recorder, method)(*args)
            self.timings_s['bag'] += time.perf_counter() - started

    def on_frame(self, frame: SensorFrame, commanded_com_m: np.ndarray) -> Optional[np.ndarray]:
        """Publish a frame; in lock-step, spin until the nodes answered it. Return the target."""
        self._deliver_signals()
        started = time.perf_counter()
        encoded = self.encoder.encode(frame, commanded_com_m)
        stamp_ns = encoded.time_ns
        self.answers.current_ns = stamp_ns
        messages = encoded.messages
        for topic, msgtype, data in messages:
            self._publish(topic, msgtype, data, stamp_ns)
        published = time.perf_counter()
        self.timings_s['publish'] += published - started
        # With the estimator's max_rate, the frames it holds back give no answer to await:
        # its rate limit is followed here, on the same stamps, from the first answered frame.
        held_back = self.frames > 0 and self._output_rate.held_back(frame.stamp_s)
        if (self.lock_step and not held_back) or self.frames == 0:
            # Not in lock-step the first frame is awaited too: the nodes are ready (they built
            # the robot's model) before the run goes at the wall clock's pace.
            self._await_answer(stamp_ns, messages)
            if self.frames == 0:
                self._output_rate.held_back(frame.stamp_s)   # the first output
            if not self.lock_step:
                self._spinner = threading.Thread(target=self._spin_until_stopped,
                                                 name='balance_monitor_sim_spin', daemon=True)
                self._spinner.start()
        self.timings_s['wait'] += time.perf_counter() - published
        answers = self.answers
        if self.lock_step:   # the frame's answers are all in
            self._trace(frame.stamp_s, stamp_ns, commanded_com_m, answers.target_m,
                        answers.com_radius_m, answers.region)
        else:   # they may still come: the trace is made at the end
            self._pending.append((frame.stamp_s, stamp_ns,
                                  np.array(commanded_com_m, dtype=float)))
        self.frames += 1
        return answers.target_m

    def _await_answer(self, stamp_ns: int, messages: list) -> None:
        answers = self.answers
        timeout_s = FIRST_ANSWER_TIMEOUT_S if self.frames == 0 else self.answer_timeout_s
        started = time.monotonic()
        resend_at = started + RESEND_S
        while not answers.answered(stamp_ns):
            now = time.monotonic()
            failed = self._nodes_failed()
            if failed:
                raise BridgeError(f'the nodes stopped: {failed}')
            if now - started > timeout_s:
                raise BridgeError(f'the nodes did not answer the frame of t = '
                                  f'{stamp_ns * 1e-9:.3f} s within {timeout_s:g} s (no com '
                                  'with its stamp, or no region/margin after it)')
            if now >= resend_at:   # a sample lost, or the nodes not ready for it yet
                for topic, _, data in messages:
                    self._publishers[topic].publish(data)
                self.resent += 1
                resend_at = now + RESEND_S
            self._spin_once(min(0.05, max(resend_at - now, 0.0)))

    def _trace(self, time_s: float, stamp_ns: int, commanded_m, target_m, com_radius_m,
               region) -> None:
        entry = self.answers.by_stamp.get(stamp_ns, {})
        self.trace.append(time_s, entry.get('region/margin'),
                          entry.get('region/commanded_margin'), entry.get('com'), target_m,
                          commanded_m, com_radius_m, region)

    def _trace_pending(self) -> None:
        """Make the trace of the frames not in lock-step: each with what came for it, or before."""
        target_m, com_radius_m, region = None, 0.0, None
        by_stamp = self.answers.by_stamp
        kept = iter(sorted(stamp for stamp in by_stamp if stamp >= 0))
        next_stamp = next(kept, None)
        while self._pending:
            time_s, stamp_ns, commanded_m = self._pending.popleft()
            while next_stamp is not None and next_stamp <= stamp_ns:
                entry = by_stamp[next_stamp]
                target_m = entry.get('target', target_m)
                com_radius_m = entry.get('com_radius', com_radius_m)
                region = entry.get('region', region)
                next_stamp = next(kept, None)
            self._trace(time_s, stamp_ns, commanded_m, target_m, com_radius_m, region)

    def margins_by_stamp(self) -> Dict[int, float]:
        """Return every ``region/margin`` the nodes published, by its frame's stamp [ns] [m]."""
        return {stamp_ns: entry['region/margin']
                for stamp_ns, entry in self.answers.by_stamp.items() if 'region/margin' in entry}

    def on_fall(self, fall: Fall) -> None:
        """Publish the ground-truth fall on ``sim/fall`` (latched JSON)."""
        self._publish(FALL_TOPIC, 'std_msgs/msg/String',
                      serialize_message(String(data=fall_json(fall))), round(fall.time_s * 1e9))

    # --- end -----------------------------------------------------------------------------

    def close(self) -> None:
        """Take the last answers (not in lock-step), stop the nodes started here, leave DDS."""
        with _watchdog():
            try:
                if self._spinner is not None:   # the last frames' answers, spun there
                    deadline = time.monotonic() + LAST_ANSWERS_S
                    received = -1
                    while received != self.answers.received and time.monotonic() < deadline:
                        received = self.answers.received
                        time.sleep(QUIET_S)
            except KeyboardInterrupt:
                pass
            finally:
                self._stop_spinning.set()
                if self._spinner is not None:
                    self._spinner.join()
                self._trace_pending()
                self._stop_nodes()
                if self.executor is not None:
                    self.executor.shutdown()
                if self.node is not None:
                    self.node.destroy_node()
                if self.context is not None:
                    rclpy.try_shutdown(context=self.context)
        self._deliver_signals(self._stop_deferring())   # one that came while it closed

    def _stop_nodes(self) -> None:
        process = self.nodes_process
        if process is None or process.poll() is not None:
            return
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _watchdog():
    """
    Return :func:`shutdown_watchdog` for leaving DDS, when standard error is a file.

    faulthandler writes to its descriptor; a captured stream (a test's) has none.
    """
    try:
        sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        return contextlib.nullcontext()
    return shutdown_watchdog(STOP_TIMEOUT_S + 10.0)


def _end_with_parent() -> None:
    """Have the kernel send this process SIGTERM when its parent dies (Linux; else nothing)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (AttributeError, OSError):
        pass
