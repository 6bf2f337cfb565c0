# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Latency benchmark of the live nodes (``balance-monitor latency``).

Starts ``monitor`` or the three node executables with ``config/talos.yaml``, then feeds them
from this process, over DDS, the Talos standing in double support and raising an arm (the CoM
moves, the contacts do not): the four force sensors' wrenches, the base pose and a joint state
at ``rate_hz``. Latency is the time from publishing a joint state to receiving the
``region/margin`` it produced; it includes both DDS hops of the feeder, so it bounds the
latency inside the nodes from above. The feeder spins the nodes' executor (EventsExecutor):
with rclpy's SingleThreadedExecutor, its own dispatch added ~1 ms to the measured p99. The arm
rises monotonically, so the margin falls monotonically: each received margin is matched to its
joint state by value (the margins are precomputed with the core), and a joint state without a
margin counts as dropped. Also printed: the CPU time of the node processes, in % of one core,
and, above the table, the file's rates: the estimator's ``max_rate`` and the solver's
``max_solve_rate`` (the bundled file's solves come at most at 100 Hz).

With ``pin``, the feeder keeps the first CPU this process may use and the nodes get the others,
as a robot's computer keeps a core for them: the nodes then share no core's caches with the
feeder's publishing and DDS threads, and take less CPU for the same work.

The ``traffic_only`` layout is the baseline: a node that takes the same messages and publishes
a ``region/margin`` for each joint state without doing any of the work
(:mod:`balance_monitor.tools.traffic_baseline`); it answers with the joint state's stamp, by which
it is matched. Its CPU is rclpy's and Fast DDS's share of a layout's.

With ``handler_timing``, the nodes run with their ``handler_timing`` parameter on, and the
figures add each node's CPU time in each input's handler, from their ``/diagnostics`` while
the benchmark feeds them (µs a message, the median of the reports): where a live frame's CPU
goes.

With ``stall_ms``, the node processes are stopped (SIGSTOP) for that long once a second, half
a second into each second of feeding, while the feeder goes on: what a node held up by the
machine, longer than its input queue lasts, loses, and how late its backlog comes.
"""

import dataclasses
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Callable, Dict, Iterable, List, Set, Tuple

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.nodes.contact_estimator_node import BASE_POSE_CLASSES
from balance_monitor.nodes.qos import LATCHED_QOS
from balance_monitor.nodes.stop_signals import stop_requests
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.params.specs import (ALWAYS, contact_candidates, declared_spec,
                                          ESTIMATOR_PARAMETERS, STAGE_NAMES, stage_values)
from balance_monitor.robot.contact_estimator import ContactEstimator
from balance_monitor.robot.robot_model import RobotModel, RobotModelError
from balance_monitor.robot.robots import TALOS_SENSOR_FRAMES, talos_urdf
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from msg_conversions.common import Stamp
from msg_conversions.diagnostics import read_handler_cpu_us
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

LAYOUTS = {'monitor': ['monitor'],
           'three_processes': ['contact_estimator', 'chebyshev_solver', 'balance_region'],
           'traffic_only': ['traffic_baseline']}
STANDING_BASE_HEIGHT_M = 1.08305
FEET = {topic: TALOS_SENSOR_FRAMES[topic] for topic in ('left_ankle_ft', 'right_ankle_ft')}
HANDS = {topic: TALOS_SENSOR_FRAMES[topic] for topic in ('left_wrist_ft', 'right_wrist_ft')}
FOOT_LOAD_N = 443.0
GRAVITY = 9.81
SWING_JOINT = 'arm_left_1_joint'
SWING_RAD = 0.6      # raised from 0 to this over the run: the margin falls by ~8 mm
MATCH_TOLERANCE_M = 1e-10
# The baseline answers with the joint state's stamp [s]: the nearest double to sec + ns 1e-9
# is ~2.4e-7 s apart at today's times, the joint states 2 ms.
STAMP_MATCH_TOLERANCE_S = 1e-6
# The longest the feeder spins without looking for a stop request [s].
STOP_POLL_S = 0.1


class LatencyBenchError(BalanceMonitorError, ValueError):
    """The benchmark cannot run: a node ended, or the nodes never answered."""


def _cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def split_cpus(cpus: Iterable[int]) -> Tuple[Set[int], Set[int]]:
    """
    Return (the feeder's CPUs, the nodes' CPUs) for a pinned run: the first CPU, the others.

    :raises LatencyBenchError: fewer than two CPUs.
    """
    available = sorted(cpus)
    if len(available) < 2:
        raise LatencyBenchError(f'--pin needs two CPUs, one for the feeder and the others for '
                                f'the nodes; this process may use only CPU {available}')
    return {available[0]}, set(available[1:])


def _percentiles_ms(latencies_s: List[float]) -> Dict[str, float]:
    values = np.array(latencies_s) * 1e3
    return {'p50_ms': float(np.percentile(values, 50)), 'p99_ms': float(np.percentile(values, 99)),
            'max_ms': float(values.max())}


class _Feeder:
    """Publishes the robot's inputs and receives the margins; stops when asked (Ctrl-C)."""

    def __init__(self, context: Context, joint_names: List[str],
                 stop_requested: Callable[[], bool], base_pose_type: str,
                 handler_timing: bool = False):
        self.stop_requested = stop_requested
        self.node = Node('latency_feeder', context=context)
        self.executor = EventsExecutor(context=context)
        self.executor.add_node(self.node)
        self.description = self.node.create_publisher(String, 'robot_description', LATCHED_QOS)
        self.joint_states = self.node.create_publisher(JointState, 'joint_states', 10)
        # The type the estimator's configuration says (an Odometry's pose is its pose's).
        self.base_pose_class = BASE_POSE_CLASSES[base_pose_type]
        self.base_pose = self.node.create_publisher(self.base_pose_class, 'base_pose', 10)
        self.wrenches = {topic: (frame, self.node.create_publisher(WrenchStamped, topic, 10))
                         for topic, frame in {**FEET, **HANDS}.items()}
        self.joint_names = joint_names
        self.arrivals: List[tuple] = []
        self.node.create_subscription(
            Float64, 'region/margin',
            lambda message: self.arrivals.append((time.monotonic_ns(), message.data)),
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        # (arrival [ns], node, topic -> µs a message) of each handler-timing report.
        self.handler_reports: List[Tuple[int, str, Dict[str, float]]] = []
        if handler_timing:
            self.node.create_subscription(DiagnosticArray, '/diagnostics',
                                          self._on_diagnostics, 100)

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        for status in array.status:
            times = read_handler_cpu_us(status)
            if times:
                self.handler_reports.append((time.monotonic_ns(), status.name, times))

    def handler_times_us(self, start_ns: int, end_ns: int) -> Dict[str, Dict[str, float]]:
        """
        Return each node's median handler CPU time by topic [µs], of reports in a window.

        The nodes come in the pipeline's order (estimator, solver, region), the topics by name.
        """
        collected: Dict[str, Dict[str, List[float]]] = {}
        for arrival_ns, name, times in self.handler_reports:
            if start_ns <= arrival_ns <= end_ns:
                for topic, value in times.items():
                    collected.setdefault(name, {}).setdefault(topic, []).append(value)
        return {name: {topic: float(np.median(values))
                       for topic, values in sorted(collected[name].items())}
                for name in sorted(collected, key=lambda node: (
                    STAGE_NAMES.index(node) if node in STAGE_NAMES else len(STAGE_NAMES), node))}

    def publish(self, swing_rad: float) -> Tuple[int, float]:
        """Publish a frame's inputs; return when the joint state went [ns] and its stamp [s]."""
        stamp = self.node.get_clock().now().to_msg()
        message = self.base_pose_class()
        message.header.stamp, message.header.frame_id = stamp, 'world'
        pose = message.pose.pose if isinstance(message, Odometry) else message.pose
        pose.position.z = STANDING_BASE_HEIGHT_M
        pose.orientation.w = 1.0
        self.base_pose.publish(message)
        for topic, (frame_id, publisher) in self.wrenches.items():
            wrench = WrenchStamped()
            wrench.header.stamp, wrench.header.frame_id = stamp, frame_id
            wrench.wrench.force.z = FOOT_LOAD_N if topic in FEET else 0.0
            publisher.publish(wrench)
        state = JointState()
        state.header.stamp = stamp
        state.name = self.joint_names
        positions = [0.0] * len(self.joint_names)
        positions[self.joint_names.index(SWING_JOINT)] = swing_rad
        state.position = positions
        sent = time.monotonic_ns()
        self.joint_states.publish(state)
        return sent, Stamp(stamp.sec, stamp.nanosec).seconds   # as the baseline reads it

    def spin(self, seconds: float) -> None:
        """Spin for ``seconds``."""
        self.spin_until(time.monotonic_ns() + int(seconds * 1e9))

    def spin_until(self, deadline_ns: int) -> None:
        """Spin until ``deadline_ns`` (time.monotonic_ns); raise KeyboardInterrupt if stopped."""
        while True:
            if self.stop_requested():
                raise KeyboardInterrupt
            remaining_s = (deadline_ns - time.monotonic_ns()) * 1e-9
            if remaining_s <= 0.0:
                return
            self.executor.spin_once(timeout_sec=min(remaining_s, STOP_POLL_S))


def expected_margins_m(urdf: str, config: Path, swings_rad: np.ndarray) -> np.ndarray:
    """Return the margin of each swing angle, computed with the core (feet always active)."""
    model = RobotModel(urdf)
    model.set_base_pose((0.0, 0.0, STANDING_BASE_HEIGHT_M), (0.0, 0.0, 0.0, 1.0))
    feet = [dataclasses.replace(candidate, activation=ALWAYS) for candidate in
            contact_candidates(read_parameter_file(config, 'contact_estimator').__getitem__)
            if candidate.name.endswith('foot')]
    estimator = ContactEstimator(model, feet, 1.0)
    names = list(model.joint_names)
    positions = np.zeros(len(names))
    estimator.set_joint_state(names, positions)
    polygon = PolygonComputer().compute(estimator.estimate(0.0).contacts, model.mass_kg, GRAVITY)
    margins = []
    for swing in swings_rad:
        positions[names.index(SWING_JOINT)] = swing
        model.set_joint_positions(names, positions)
        margins.append(signed_distance_m(polygon, model.com_m()))
    return np.array(margins)


def _command(bin_dir: Path, name: str, config: Path, handler_timing: bool = False) -> List[str]:
    """
    Return the command line of a node executable, or of the baseline node, with a config.

    :param handler_timing: the nodes time their handlers (the baseline has none to time).
    """
    if name == 'traffic_baseline':
        return [sys.executable, '-m', 'balance_monitor.tools.traffic_baseline', str(config),
                '--ros-args', '--log-level', 'warn']
    return [str(bin_dir / name), '--ros-args', '--params-file', str(config), '--log-level',
            'warn'] + (['-p', 'handler_timing:=true'] if handler_timing else [])


def _signal_all(processes: List[subprocess.Popen], signal_number: int) -> None:
    for process in processes:
        process.send_signal(signal_number)


class _Staller(threading.Thread):
    """
    Stops the node processes for ``stall_ms`` once a second, half a second into each second.

    A thread of its own: a publish of the feeder's can wait for the stopped nodes (Fast DDS
    held one for seconds), so the feeding loop cannot be the one that lets them go on.
    """

    def __init__(self, processes: List[subprocess.Popen], stall_ms: float):
        super().__init__(daemon=True)
        self.processes = processes
        self.stall_s = stall_ms * 1e-3
        self.stalls = 0
        self._done = threading.Event()

    def run(self) -> None:
        next_s = time.monotonic() + 0.5
        while not self._done.wait(max(next_s - time.monotonic(), 0.0)):
            _signal_all(self.processes, signal.SIGSTOP)
            self.stalls += 1
            time.sleep(self.stall_s)
            _signal_all(self.processes, signal.SIGCONT)
            next_s += 1.0

    def finish(self) -> None:
        """Stop stalling; the nodes run on."""
        self._done.set()
        self.join()


def run_latency(layout: str, duration_s: float, rate_hz: float, config: Path,
                pin: bool = False, stall_ms: float = 0.0, handler_timing: bool = False) -> dict:
    """
    Run one latency measurement.

    :param layout: ``monitor`` or ``three_processes``.
    :param duration_s: measured feeding time [s].
    :param rate_hz: joint-state and wrench rate [Hz].
    :param config: the parameter file of the nodes.
    :param pin: the feeder on one CPU, the nodes on the others (see the module).
    :param stall_ms: stop the nodes this long once a second [ms] (0: never; see the module).
    :param handler_timing: time the nodes' handlers (see the module).
    :return: figures: the file and its ``max_rate_hz`` and ``max_solve_rate_hz``, latency
        p50/p99/max [ms], sent, dropped, CPU [% of one core], the CPUs the feeder and the nodes
        ran on (``feeder_cpus``, ``node_cpus``: None unpinned),
        the stalls made (``stalls``, each ``stall_ms`` long) and, with ``handler_timing``,
        ``handler_cpu_us``: node -> input topic -> CPU time in its handler [µs a message].
    :raises LatencyBenchError: a configuration of another robot (the benchmark feeds the
        Talos; said before any node starts), a node ended (its reason on its standard
        error), none answered within 30 s, or ``pin`` with fewer than two CPUs.
    :raises ConfigError: an invalid estimator parameter or ``max_solve_rate``, read here
        (before any node starts).
    :raises KeyboardInterrupt: at SIGINT or SIGTERM, once the nodes are stopped.
    """
    urdf = talos_urdf()
    model = RobotModel(urdf)
    lookup = read_parameter_file(config, 'contact_estimator').__getitem__
    estimator_values = stage_values(ESTIMATOR_PARAMETERS, lookup)
    base_pose_type = estimator_values['base_pose_type']
    # The solver's other parameters are the node's to check (it says what is wrong, and ends).
    max_solve_rate_hz = stage_values(
        [declared_spec('chebyshev_solver', 'max_solve_rate')],
        read_parameter_file(config, 'chebyshev_solver').__getitem__)['max_solve_rate']
    try:   # now, not after the nodes waited 30 s for a model of their robot
        ContactEstimator(model, contact_candidates(lookup), 1.0)
    except RobotModelError as error:
        raise LatencyBenchError(f'{config}: the benchmark feeds the Talos, and this is not a '
                                f'Talos configuration ({error})') from None
    joint_names = list(model.joint_names)
    bin_dir = Path(sys.executable).parent
    own_cpus = os.sched_getaffinity(0)
    feeder_cpus, node_cpus = split_cpus(own_cpus) if pin else (None, None)
    # Ctrl-C (the nodes get it too) or SIGTERM: stop feeding, stop the nodes, and say so.
    with stop_requests() as stop_requested:
        if pin:   # the nodes inherit this process's CPUs, and every thread they make theirs
            os.sched_setaffinity(0, node_cpus)
        processes = [subprocess.Popen(_command(bin_dir, name, config, handler_timing))
                     for name in LAYOUTS[layout]]
        if pin:   # before rclpy makes the feeder's DDS threads
            os.sched_setaffinity(0, feeder_cpus)
        context = Context()
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        feeder = _Feeder(context, joint_names, stop_requested, base_pose_type, handler_timing)
        staller = _Staller(processes, stall_ms)
        try:
            feeder.description.publish(String(data=urdf))
            warm_until = time.monotonic() + 30.0
            while len(feeder.arrivals) < 50 and time.monotonic() < warm_until:
                ended = [f'{name} (status {process.returncode})' for name, process
                         in zip(LAYOUTS[layout], processes) if process.poll() is not None]
                if ended:   # a bad configuration: the node said why, above
                    raise LatencyBenchError(f'{", ".join(ended)} ended before answering')
                feeder.publish(0.0)
                feeder.spin(0.02)
            if len(feeder.arrivals) < 50:
                raise LatencyBenchError('the nodes did not answer within 30 s')
            feeder.spin(0.5)
            feeder.arrivals.clear()
            cpu_before = sum(_cpu_seconds(process.pid) for process in processes)
            period_ns = int(1e9 / rate_hz)
            count = int(duration_s * rate_hz)
            swings = np.linspace(SWING_RAD / count, SWING_RAD, count)
            sent_ns, stamps_s = [], []
            start = time.monotonic_ns()
            if stall_ms:
                staller.start()
            for index in range(count):
                feeder.spin_until(start + index * period_ns)
                sent, stamp_s = feeder.publish(swings[index])
                sent_ns.append(sent)
                stamps_s.append(stamp_s)
            if stall_ms:
                staller.finish()
            fed_ns = time.monotonic_ns()
            feeder.spin(1.0)
            wall_s = (time.monotonic_ns() - start) * 1e-9 - 1.0
            cpu_s = sum(_cpu_seconds(process.pid) for process in processes) - cpu_before
            ran_on = set().union(*(os.sched_getaffinity(process.pid) for process in processes))
        finally:
            feeder.node.destroy_node()
            rclpy.try_shutdown(context=context)
            os.sched_setaffinity(0, own_cpus)
            if staller.is_alive():   # interrupted: the nodes may be stopped, deaf to SIGINT
                staller.finish()
            _signal_all(processes, signal.SIGINT)
            for process in processes:
                process.wait(timeout=10)
    if layout == 'traffic_only':   # it answers with the stamp
        latencies = _matched_latencies_s(feeder.arrivals, sent_ns, np.array(stamps_s),
                                         STAMP_MATCH_TOLERANCE_S)
    else:
        latencies = _matched_latencies_s(feeder.arrivals, sent_ns,
                                         expected_margins_m(urdf, config, swings),
                                         MATCH_TOLERANCE_M)
    return {'layout': layout, 'rate_hz': rate_hz, 'duration_s': duration_s,
            'config': str(config), 'max_rate_hz': estimator_values['max_rate'],
            'max_solve_rate_hz': max_solve_rate_hz, 'sent': count,
            'dropped': count - len(latencies),
            'cpu_percent_of_one_core': 100.0 * cpu_s / wall_s, **_percentiles_ms(latencies),
            'feeder_cpus': sorted(feeder_cpus) if pin else None,
            'node_cpus': sorted(ran_on) if pin else None, 'stall_ms': stall_ms,
            'stalls': staller.stalls,
            **({'handler_cpu_us': feeder.handler_times_us(start, fed_ns)}
               if handler_timing else {})}


def _matched_latencies_s(arrivals: List[tuple], sent_ns: List[int], expected: np.ndarray,
                         tolerance: float) -> List[float]:
    """
    Return the latency [s] of each arrival matched to the frame whose expected value it is.

    :param arrivals: ``(arrival time [ns], value)`` of each received ``region/margin``.
    :param sent_ns: when each frame's joint state was published [ns].
    :param expected: each frame's expected value (distinct and monotonic).
    :param tolerance: how far from it a value may be.
    """
    order = np.argsort(expected)
    ordered = expected[order]
    latencies = []
    for arrival_ns, value in arrivals:
        position = int(np.clip(np.searchsorted(ordered, value), 1, len(ordered) - 1))
        nearest = min((position - 1, position), key=lambda i: abs(ordered[i] - value))
        if abs(ordered[nearest] - value) <= tolerance:
            latencies.append((arrival_ns - sent_ns[order[nearest]]) * 1e-9)
    return latencies


def _rates(row: dict) -> str:
    """Say what a row's file makes of its input rate."""
    def at_most(rate_hz: float, every: str) -> str:
        return f'at most at {rate_hz:g} Hz' if rate_hz and rate_hz < row['rate_hz'] else every
    return (f"{row['config']}, fed at {row['rate_hz']:g} Hz: outputs "
            f"{at_most(row['max_rate_hz'], 'at every joint state')} (max_rate), solves "
            f"{at_most(row['max_solve_rate_hz'], 'at every frame')} (max_solve_rate)")


def format_latency(rows: List[dict]) -> str:
    """Return the figures as a table, under what the nodes' file makes of the input rate."""
    lines = list(dict.fromkeys(_rates(row) for row in rows))
    lines.append(f'{"layout":<40} {"p50 ms":>8} {"p99 ms":>8} {"max ms":>8} {"sent":>6} '
                 f'{"dropped":>7} {"CPU %":>6}')
    for row in rows:
        layout = ', '.join([row['layout']] + (
            [f'CPU {",".join(map(str, row["node_cpus"]))}'] if row['node_cpus'] else []) + (
            [f'{row["stalls"]} x {row["stall_ms"]:g} ms stop'] if row['stalls'] else []))
        lines.append(f'{layout:<40} {row["p50_ms"]:>8.2f} {row["p99_ms"]:>8.2f} '
                     f'{row["max_ms"]:>8.2f} {row["sent"]:>6} {row["dropped"]:>7} '
                     f'{row["cpu_percent_of_one_core"]:>6.1f}')
    for row in rows:
        if row.get('handler_cpu_us'):
            lines.append(f'{row["layout"]}: CPU in each input\'s handler, µs a message '
                         '(median of the reports while feeding)')
            for name, times in row['handler_cpu_us'].items():
                lines.append(f'  {name}: ' + ', '.join(
                    f'{topic} {value:.1f}' for topic, value in times.items()) +
                    f' (sum {sum(times.values()):.1f})')
    return '\n'.join(lines)
