# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Offline replay of a rosbag2 recording through the pipeline (``balance-monitor replay``).

The bag (a folder or a file, MCAP or sqlite3) is read with rosbags in recorded order and fed to
:class:`~balance_monitor.pipeline.pipeline.Pipeline`: the same stages the nodes run,
deterministically and without DDS. The estimator runs ahead in a second process when there are
two CPUs (see :mod:`balance_monitor.bag.replay_source`); the solver and the region run here.
Every output the nodes would publish is written to a new bag, stamped with the log time of the
input it came from, plus ``/diagnostics`` once a second of bag time. The output is written under
a temporary name and renamed at the end, so a failed run leaves nothing.
"""

from array import array
from dataclasses import asdict, dataclass, field, replace
import math
from pathlib import Path
import sys
import time
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from balance_monitor.bag.files import CORRUPT, offered_qos, written_whole
from balance_monitor.bag.replay_source import (corrupt_recording, ESTIMATOR, open_bag, ReplayError,
                                               run_estimator)
from balance_monitor.core.margin import DEFAULT_THIN_MARGIN_M, Margin
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import BASE_POSE_TYPES, ConfigError, STAGE_NAMES
from balance_monitor.params.topic_names import (INPUT_TOPICS, is_topic_name, namespace_name,
                                                resolve_topic)
from balance_monitor.pipeline.health import DroppedInputs, LEVEL_NAMES
from balance_monitor.pipeline.pipeline import Pipeline, Rejection
from msg_conversions.common import Stamp
from msg_conversions.contacts import contact_name, read_contacts
from msg_conversions.diagnostics import diagnostic_array
from msg_conversions.factory import RosbagsFactory
from msg_conversions.serialized import read_float64
import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import get_typestore, Stores

OUTPUT_TYPES = {
    'contacts': 'sensor_msgs/msg/PointCloud2',
    'contacts/frames': 'geometry_msgs/msg/PoseArray',
    'com': 'geometry_msgs/msg/PointStamped',
    'com_target': 'geometry_msgs/msg/PointStamped',
    'chebyshev/radius': 'std_msgs/msg/Float64',
    'chebyshev/com_radius': 'std_msgs/msg/Float64',
    'region/polygon': 'geometry_msgs/msg/PolygonStamped',
    'region/margin': 'std_msgs/msg/Float64',
    'region/target_margin': 'std_msgs/msg/Float64',
    'region/commanded_margin': 'std_msgs/msg/Float64',
    'region/markers': 'visualization_msgs/msg/MarkerArray',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
INPUT_TYPES = {
    'robot_description': 'std_msgs/msg/String',
    'joint_states': 'sensor_msgs/msg/JointState',
    'com_commanded': 'geometry_msgs/msg/PointStamped',
}
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
# A chosen instant of the top views matches a frame's time to within this [s].
SNAPSHOT_TIME_TOLERANCE_S = 1e-6
# The start view is the first frame with a margin, or the first with a target within this [s].
START_TARGET_WAIT_S = 0.1


@dataclass
class Snapshot:
    """
    The state at one instant, for the top-view plots.

    :ivar time_s: seconds from the bag's first message.
    :ivar label: why this instant (start, first hand contact, lowest margin, or ``at T s``: a
        chosen one).
    :ivar polygon: the equilibrium polygon.
    :ivar contacts: the active contacts.
    :ivar com_m: measured CoM [m].
    :ivar target_m: CoM target [m] or None.
    :ivar commanded_m: commanded CoM [m] or None.
    :ivar com_radius_m: r_com [m].
    """

    time_s: float
    label: str
    polygon: object
    contacts: tuple
    com_m: np.ndarray
    target_m: Optional[np.ndarray]
    commanded_m: Optional[np.ndarray]
    com_radius_m: float


class Series:
    """
    One figure at each frame that has it: times and values, kept as float64 arrays.

    A long recording has many frames: an hour at 500 Hz is 1.8 million, 29 MB per series
    here, where (t, value) tuples in a list took ~200 MB.
    """

    def __init__(self):
        """Start empty."""
        self._times_s = array('d')
        self._values = array('d')

    def append(self, time_s: float, value: float) -> None:
        """Add a frame's value."""
        self._times_s.append(time_s)
        self._values.append(value)

    def __len__(self) -> int:
        """Return the number of frames."""
        return len(self._times_s)

    @property
    def times_s(self) -> np.ndarray:
        """Return the frames' times [s] (a copy)."""
        return np.array(self._times_s, dtype=float)

    @property
    def values(self) -> np.ndarray:
        """Return the frames' values, in the figure's unit (a copy)."""
        return np.array(self._values, dtype=float)

    def at(self, times_s) -> np.ndarray:
        """Return the values at given frame times [s], NaN where a frame has none."""
        times_s = np.asarray(times_s, dtype=float)
        result = np.full(len(times_s), np.nan)
        own = self.times_s   # in order: frames come in bag order
        if len(own):
            index = np.minimum(np.searchsorted(own, times_s), len(own) - 1)
            found = own[index] == times_s
            result[found] = self.values[index[found]]
        return result


@dataclass
class Timeline:
    """
    Per-frame series of a replay (times in seconds from the bag's first message, in order).

    :ivar contact_count: the number of active contacts (every frame: each ``contacts``).
    :ivar margin: margin [m] of the measured CoM (frames with a region).
    :ivar target_margin: margin [m] of the target (solves with a region and a target).
    :ivar com_radius: r_com [m] (every solve: each frame, unless ``max_solve_rate`` is set).
    :ivar solve_us: Chebyshev solve time [us].
    :ivar contact_sets: (t, active contact names) at each change.
    :ivar snapshots: the instants to draw.
    """

    contact_count: Series = field(default_factory=Series)
    margin: Series = field(default_factory=Series)
    target_margin: Series = field(default_factory=Series)
    com_radius: Series = field(default_factory=Series)
    solve_us: Series = field(default_factory=Series)
    contact_sets: List[tuple] = field(default_factory=list)
    snapshots: Dict[str, Snapshot] = field(default_factory=dict)


class _Progress:
    """A one-line progress bar on a terminal (by bag time); silent otherwise."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled, self.shown = max(total, 1), enabled, -1

    def update(self, done: int) -> None:
        percent = 100 * done // self.total
        if self.enabled and percent != self.shown:
            self.shown = percent
            bar = '#' * (percent // 4)
            sys.stderr.write(f'\rreplay [{bar:<25}] {percent:3d}%')
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write('\n')


class Replay:
    """
    One replay run.

    :param bag: input bag (folder or file).
    :param out: output bag folder (must not exist).
    :param config: parameter file (default: the bundled talos.yaml).
    :param storage: output storage, ``mcap`` or ``sqlite3``.
    :param parallel: run the estimator in a second process; None: when there are two CPUs.
        The outputs are the same either way.
    :param namespace: the nodes' namespace on the robot: the bag's topics are read, and the
        outputs written, under it (``/talos/joint_states`` for ``/talos``), as the nodes
        resolve their names.
    :param thin_margin_m: margins below this are "thin": the report gives when [m].
    :param remaps: topic name as the nodes name it -> the name it has in the bag (and is
        written under), as a node's ``-r from:=to`` remaps it (a relative name goes under
        ``namespace``): ``{'base_pose': '/estimator/base'}``.
    :param snapshot_times_s: the instants of the top views, in seconds from the bag's first
        message (each drawn at the first frame with a margin from then on); None: the start,
        the first hand contact and the lowest margin.
    :param start_s: replay from this time on [s from the bag's first message], as nodes
        started then would run: the last ``robot_description`` before it is taken, no other
        earlier message.
    :param end_s: replay up to before this time [s from the bag's first message]; None: to
        the end.
    """

    def __init__(self, bag: Path, out: Path, config: Optional[Path] = None,
                 storage: str = 'mcap', parallel: Optional[bool] = None, namespace: str = '/',
                 thin_margin_m: float = DEFAULT_THIN_MARGIN_M,
                 snapshot_times_s: Optional[Sequence[float]] = None,
                 remaps: Optional[Mapping[str, str]] = None, start_s: float = 0.0,
                 end_s: Optional[float] = None):
        """Check the arguments (nothing is read or written yet)."""
        self.bag, self.out, self.storage = Path(bag), Path(out), storage
        self.parallel = parallel
        if storage not in ('mcap', 'sqlite3'):
            raise ReplayError(f"--storage: expected 'mcap' or 'sqlite3', got {storage!r}")
        if not 0.0 <= thin_margin_m < math.inf:
            raise ReplayError(f'--thin-margin: expected a distance >= 0 [m], got {thin_margin_m}')
        self.thin_margin_m = float(thin_margin_m)
        if not 0.0 <= start_s < math.inf:
            raise ReplayError(f'--start: expected a time >= 0 [s], got {start_s}')
        if end_s is not None and not start_s < end_s < math.inf:
            raise ReplayError(f'--end: expected a time after --start ({start_s:g} s), got '
                              f'{end_s}')
        self.start_s, self.end_s = float(start_s), end_s
        bad_times = [time_s for time_s in snapshot_times_s or ()
                     if not 0.0 <= time_s < math.inf]
        if bad_times:
            raise ReplayError(f'--plot-at: expected times >= 0 [s], got {bad_times[0]}')
        # The chosen instants not drawn yet, earliest first.
        self._pending_times_s = None if snapshot_times_s is None else sorted(
            set(map(float, snapshot_times_s)))
        try:
            self.namespace = namespace_name(namespace)
        except ValueError as error:
            raise ReplayError(f'--namespace: {error}') from None
        if not self.bag.exists():
            raise ReplayError(f'{self.bag}: no such bag')
        if self.out.exists():
            raise ReplayError(f'{self.out}: already exists (the replay never overwrites)')
        try:
            self.parameters = read_config(config, self.namespace)
        except ConfigError as error:
            raise ReplayError(str(error)) from None
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.factory = RosbagsFactory(self.typestore)
        try:
            # The estimator runs in replay_source; its stage here only holds its health.
            self.pipeline = Pipeline(self.factory, self.parameters,
                                     [name for name in STAGE_NAMES if name != ESTIMATOR])
        except ConfigError as error:
            raise ReplayError(str(error)) from None
        self.names = list(self.parameters[ESTIMATOR].get('contacts.names', []))
        self.remaps = self._checked_remaps(dict(remaps or {}))
        self.timeline = Timeline()
        self.counts: Dict[str, int] = {}
        self.wall_s = 0.0
        self.duration_s = 0.0
        self.window_s = (0.0, 0.0)
        self.lowest_margin_m = float('inf')
        self.first_rejection: Optional[Rejection] = None
        # What each stage dropped, for its /diagnostics as the node reports it and the report.
        self._dropped = {name: DroppedInputs() for name in STAGE_NAMES}

    def _needed(self) -> Dict[str, str]:
        needed = {'joint_states': INPUT_TYPES['joint_states']}
        estimator = self.parameters[ESTIMATOR]
        if not estimator.get('urdf_path'):
            needed['robot_description'] = INPUT_TYPES['robot_description']
        if not estimator.get('fixed_base', False):
            needed['base_pose'] = BASE_POSE_TYPES[self.pipeline.estimator.base_pose_type]
        for topic in self.pipeline.input_topics:
            if topic not in INPUT_TOPICS:   # a force sensor's
                needed[topic] = WRENCH_TYPE
        return needed

    def run(self, progress: bool = False) -> dict:
        """Replay the bag; return the report. Raise :class:`ReplayError` on bad input."""
        with written_whole(self.out) as partial:
            self._replay(partial, progress)
            if not self.counts.get('contacts'):
                # Nothing to study: say why, as the estimator does (a URDF that is not the
                # configuration's robot, joint states all rejected ...).
                health = self.pipeline.estimator.health
                raise ReplayError(f'{self.bag}: nothing replayed: {ESTIMATOR} published no '
                                  f'contact set ({LEVEL_NAMES[health.level]}: '
                                  f'{health.message})')
        return self.report()

    def _checked_remaps(self, remaps: Dict[str, str]) -> Dict[str, str]:
        """Return the remaps, each of a topic the nodes have to a valid topic name."""
        topics = [*self.pipeline.input_topics, *OUTPUT_TYPES]
        for source, target in remaps.items():
            if source not in topics:
                raise ReplayError(f'--remap {source}:={target}: the nodes have no topic '
                                  f'{source}; theirs: {", ".join(topics)}')
            if not is_topic_name(target):
                raise ReplayError(f'--remap {source}:={target}: {target!r} is not a ROS topic '
                                  'name')
        return remaps

    def _full_name(self, topic: str) -> str:
        """Return a topic's name in the bag: remapped and resolved as the nodes do it."""
        return resolve_topic(self.remaps.get(topic, topic), self.namespace, ESTIMATOR)

    def _connections(self, reader: AnyReader) -> dict:
        """Return the bag's connection of each topic the pipeline reads, by pipeline name."""
        # rosbag2 stores full names; a bag written by other tools may leave the slash out.
        available = {'/' + connection.topic.lstrip('/'): connection
                     for connection in reader.connections}
        needed = self._needed()
        missing = [self._full_name(topic) for topic in needed
                   if self._full_name(topic) not in available]
        if missing:
            listing = ', '.join(f'{topic} ({connection.msgtype})' for topic, connection in
                                sorted(available.items())) or 'nothing'
            hints = {self._full_name('robot_description'): ' (or set urdf_path in --config)',
                     self._full_name('base_pose'): ' (or, for a fixed base, fixed_base)'}
            named = ', '.join(topic + hints.get(topic, '') for topic in missing)
            raise ReplayError(f'{self.bag}: missing topics {named}; the bag has {listing} '
                              '(--remap NAME:=TOPIC reads a topic under another name)')
        found = {topic: available[self._full_name(topic)] for topic in needed}
        for topic, msgtype in needed.items():
            if found[topic].msgtype != msgtype:
                hint = next((f' (or set base_pose_type: {name})' for name, base_type
                             in BASE_POSE_TYPES.items()
                             if topic == 'base_pose' and base_type == found[topic].msgtype), '')
                raise ReplayError(f'{self.bag}: topic {self._full_name(topic)} has type '
                                  f'{found[topic].msgtype}, expected {msgtype}{hint}')
        commanded = available.get(self._full_name('com_commanded'))
        if commanded is not None and commanded.msgtype == INPUT_TYPES['com_commanded']:
            found['com_commanded'] = commanded
        return found

    def _replay(self, partial: Path, progress: bool) -> None:
        reader = open_bag(self.bag, self.typestore)
        try:
            connections = self._connections(reader)
            plugin = StoragePlugin.MCAP if self.storage == 'mcap' else StoragePlugin.SQLITE3
            try:
                writer = Writer(partial, version=9, storage_plugin=plugin)
                writer.open()
            except (WriterError, OSError) as error:
                raise ReplayError(f'{self.out}: cannot write: {error}') from None
            try:
                outputs = {topic: writer.add_connection(
                    self._full_name(topic), msgtype, typestore=self.typestore,
                    offered_qos_profiles=[offered_qos(topic == 'region/polygon', depth=1)])
                    for topic, msgtype in OUTPUT_TYPES.items()}
                self._loop(reader, connections, writer, outputs, progress)
            finally:
                writer.close()
        finally:
            reader.close()

    def _window_ns(self, reader) -> Optional[Tuple[int, int]]:
        """Return the log times [ns] replayed, start to before stop; None: the whole bag."""
        duration_s = (reader.end_time - reader.start_time) * 1e-9
        for option, time_s in (('--start', self.start_s), ('--end', self.end_s)):
            if time_s is not None and time_s > duration_s:
                raise ReplayError(f'{option} {time_s:g}: the recording ends at '
                                  f'{duration_s:.3f} s')
        end_s = duration_s if self.end_s is None else self.end_s
        for time_s in self._pending_times_s or ():
            if time_s < self.start_s:
                raise ReplayError(f'--plot-at {time_s:g}: the replay starts at --start '
                                  f'{self.start_s:g} s')
            if time_s > end_s:
                raise ReplayError(f'--plot-at {time_s:g}: ' + (
                    f'the recording ends at {duration_s:.3f} s' if self.end_s is None else
                    f'the replay ends at --end {end_s:g} s'))
        if not self.start_s and self.end_s is None:
            return None
        return (reader.start_time + round(self.start_s * 1e9),
                reader.end_time if self.end_s is None else
                reader.start_time + round(self.end_s * 1e9))

    def _loop(self, reader, connections: dict, writer, outputs, progress: bool) -> None:
        start_ns = reader.start_time
        serialize = self.typestore.serialize_cdr
        pipeline = self.pipeline
        msgtypes = {topic: connection.msgtype for topic, connection in connections.items()}
        forwarded = [topic for topic in msgtypes if pipeline.runs_on(topic)]
        window_ns = self._window_ns(reader)
        first_ns, stop_ns = window_ns or (start_ns, reader.end_time)
        bar = _Progress(stop_ns - first_ns, progress)
        started = time.perf_counter()
        items = 0
        try:
            for item in run_estimator(self.bag, {connection.id: topic for topic, connection
                                                 in connections.items()},
                                      self.parameters, forwarded, self.parallel, window_ns):
                self._count_rejections(item.rejections)
                message = item.data
                if message is not None and item.topic not in pipeline.serialized_topics:
                    message = self.typestore.deserialize_cdr(message, msgtypes[item.topic])
                time_ns = item.time_ns
                for out_topic, out_message in item.outputs + pipeline.feed(
                        item.topic, message, item.outputs):
                    # The per-frame outputs come serialized; the others are message objects.
                    data = out_message if isinstance(out_message, bytes) else serialize(
                        out_message, OUTPUT_TYPES[out_topic])
                    writer.write(outputs[out_topic], time_ns, data)
                    self.counts[out_topic] = self.counts.get(out_topic, 0) + 1
                    self._observe(out_topic, out_message, (time_ns - start_ns) * 1e-9)
                self._count_rejections(pipeline.take_rejections())
                if item.health is not None:
                    pipeline.estimator.health = item.health
                    self._write_diagnostics(writer, outputs['/diagnostics'], time_ns)
                items += 1
                if items % 64 == 0:
                    bar.update(max(time_ns - first_ns, 0))
            bar.update(stop_ns - first_ns)
        except ReplayError:
            raise
        except CORRUPT as error:   # a forwarded message that does not deserialize
            raise corrupt_recording(self.bag, error) from None
        finally:
            bar.close()
        self.wall_s = time.perf_counter() - started
        self.duration_s = (stop_ns - first_ns) * 1e-9
        self.window_s = ((first_ns - start_ns) * 1e-9, (stop_ns - start_ns) * 1e-9)
        self._name_snapshots()

    def _count_rejections(self, rejections: List[Rejection]) -> None:
        """Count dropped inputs; keep the first (the report names it)."""
        if rejections and self.first_rejection is None:
            self.first_rejection = rejections[0]
        for rejection in rejections:
            self._dropped[rejection.stage].reject(rejection.reason)

    def _write_diagnostics(self, writer, connection, time_ns: int) -> None:
        stamp = Stamp(time_ns // 10**9, time_ns % 10**9)
        for name, stage in self.pipeline.stages.items():
            # Named as the node names it in its namespace (see BalanceNode.publish_health).
            node = f'{self.namespace}/{name}'.lstrip('/')
            message = diagnostic_array(self.factory, stamp, node, 'replay',
                                       self._dropped[name].report(stage.health))
            writer.write(connection, time_ns,
                         self.typestore.serialize_cdr(message, OUTPUT_TYPES['/diagnostics']))
            self.counts['/diagnostics'] = self.counts.get('/diagnostics', 0) + 1

    def _observe(self, topic: str, message, time_s: float) -> None:
        timeline, solver = self.timeline, self.pipeline.solver
        if topic == 'region/margin':
            timeline.margin.append(time_s, read_float64(message, topic))
            self._snapshot(time_s)
        elif topic == 'region/target_margin':
            timeline.target_margin.append(time_s, read_float64(message, topic))
        elif topic == 'chebyshev/com_radius':
            timeline.com_radius.append(time_s, read_float64(message, topic))
            if solver.result is not None:
                timeline.solve_us.append(time_s, solver.result.solve_time_s * 1e6)
        elif topic == 'contacts':
            names = tuple(contact_name(index, self.names)
                          for index in read_contacts(message).indices)
            timeline.contact_count.append(time_s, len(names))
            if not timeline.contact_sets or timeline.contact_sets[-1][1] != names:
                timeline.contact_sets.append((time_s, names))

    def _snapshot(self, time_s: float) -> None:
        region = self.pipeline.region
        if region.tracker.polygon is None:
            return
        snapshots = self.timeline.snapshots
        pending = self._pending_times_s
        if pending is not None:
            labels = []
            while pending and pending[0] <= time_s + SNAPSHOT_TIME_TOLERANCE_S:
                labels.append(f'at {pending.pop(0):g} s')
        else:
            start = snapshots.get('start')
            # The first frame has no target (the solver has had no CoM yet): the next frames'
            # has, and the start view shows it.
            labels = ['start'] if start is None or (
                start.target_m is None and region.target_m is not None
                and time_s - start.time_s <= START_TARGET_WAIT_S) else []
            if 'first hand contact' not in snapshots and any(
                    'hand' in self._name(contact) for contact in region.tracker.contacts):
                labels.append('first hand contact')
        margin: Optional[Margin] = region.margin
        if margin is not None and margin.distance_m is not None and \
                margin.distance_m < self.lowest_margin_m:
            self.lowest_margin_m = margin.distance_m
            if pending is None:
                labels.append('lowest margin')
        for label in labels:
            snapshots[label] = Snapshot(time_s, label, region.tracker.polygon,
                                        region.tracker.contacts, region.com_m, region.target_m,
                                        region.commanded_m, region.com_radius_m)

    @property
    def missed_snapshot_times_s(self) -> Sequence[float]:
        """Return the chosen instants after which no frame had a margin (no top view)."""
        return tuple(self._pending_times_s or ())

    def _name(self, contact) -> str:
        return contact_name(int(contact.name.rsplit('_', 1)[1]), self.names)

    def _name_snapshots(self) -> None:
        for label, snapshot in self.timeline.snapshots.items():
            self.timeline.snapshots[label] = replace(snapshot, contacts=tuple(
                replace(contact, name=self._name(contact)) for contact in snapshot.contacts))

    def report(self) -> dict:
        """Build the summary of the run (fields described in the README)."""
        timeline = self.timeline
        margins, times = timeline.margin.values, timeline.margin.times_s
        frames_s = timeline.contact_count.times_s
        target_margins = timeline.target_margin.values
        radii = timeline.com_radius.at(timeline.target_margin.times_s)
        inside = (target_margins > 0.0) & ~np.isnan(radii)
        conservativeness = radii[inside] / target_margins[inside]
        solve = timeline.solve_us.values
        return {
            'topics': dict(sorted(self.counts.items())),
            'margin': {
                'min': _stat(np.min, margins), 'p01': _percentile(margins, 1),
                'p50': _percentile(margins, 50),
                'negative_intervals': intervals_below(times, margins, 0.0),
                'thin_m': self.thin_margin_m,
                'thin_intervals': intervals_below(times, margins, self.thin_margin_m),
                'no_region_intervals': intervals_where(
                    frames_s, np.isnan(timeline.margin.at(frames_s))),
            },
            'conservativeness': {'p50': _percentile(conservativeness, 50),
                                 'max': _stat(np.max, conservativeness)},
            'contact_switches': [[round(time_s, 4), *names]
                                 for time_s, names in timeline.contact_sets],
            'solve_us': {'p50': _percentile(solve, 50), 'p99': _percentile(solve, 99)},
            'speed_x_realtime': self.duration_s / self.wall_s if self.wall_s else None,
            'window_s': [round(time_s, 4) for time_s in self.window_s],
            'rejected_inputs': sum(dropped.rejected_total for dropped in self._dropped.values()),
            'first_rejection': asdict(self.first_rejection)
            if self.first_rejection is not None else None,
            # As the last /diagnostics said it (the estimator's: its last report, each second).
            'final_health': {name: {'level': LEVEL_NAMES[stage.health.level],
                                    'message': stage.health.message}
                             for name, stage in self.pipeline.stages.items()},
        }


def _stat(function, values: np.ndarray) -> Optional[float]:
    return float(function(values)) if len(values) else None


def _percentile(values: np.ndarray, percent: float) -> Optional[float]:
    return float(np.percentile(values, percent)) if len(values) else None


def intervals_below(times_s: np.ndarray, margins_m: np.ndarray,
                    threshold_m: float) -> List[List[float]]:
    """Return the [first, last] times [s] of each run of margins below a threshold [m]."""
    return intervals_where(times_s, np.asarray(margins_m) < threshold_m)


def intervals_where(times_s: np.ndarray, holds: np.ndarray) -> List[List[float]]:
    """Return the [first, last] times [s] of each run of frames where ``holds`` is true."""
    edges = np.flatnonzero(np.diff(np.concatenate([[False], holds, [False]]).astype(int)))
    return [[round(float(times_s[first]), 4), round(float(times_s[last - 1]), 4)]
            for first, last in zip(edges[::2], edges[1::2])]


def replay_summary(report: dict, out: Path) -> str:
    """Return the few lines printed after a replay."""
    margin = report['margin']
    crossing = margin['negative_intervals'][0][0] if margin['negative_intervals'] else None
    lines = [f'replayed into {out}: {sum(report["topics"].values())} messages']
    if margin['min'] is None:   # say why, as the stages said it
        lines.append('margin: none: no frame had a region; at the end:')
        lines.extend(f'  {name}: {health["level"]}: {health["message"]}'
                     for name, health in report['final_health'].items()
                     if health['level'] != 'OK')
    else:
        thin = f'{margin["thin_m"]:.3f} m'
        lines += [f'margin: min {margin["min"]:.4f} m, p50 {margin["p50"]:.4f} m',
                  f'margin below zero from t = {crossing:.3f} s' if crossing is not None
                  else 'margin never below zero',
                  _intervals_line(margin['thin_intervals'], f'margin below {thin}') or
                  f'margin never below {thin}']
        if margin['no_region_intervals']:   # frames the margins above leave out
            lines.append(_intervals_line(margin['no_region_intervals'],
                                         'no region (no contact set balances: no margin)'))
    lines.append(f'speed: {report["speed_x_realtime"]:.2f}x real time'
                 if report['speed_x_realtime'] else 'speed: n/a')
    if report['rejected_inputs']:
        first = report['first_rejection']
        lines.append(f'rejected inputs: {report["rejected_inputs"]} (the first by '
                     f'{first["stage"]}, on {first["topic"]}: {first["reason"]})')
    return '\n'.join(lines)


def _intervals_line(intervals: List[List[float]], what: str) -> str:
    """Say how many intervals, how long in all and the first; '' for none."""
    if not intervals:
        return ''
    seconds = sum(last - first for first, last in intervals)
    return (f'{what} in {len(intervals)} interval(s), {seconds:.2f} s in all, the first from '
            f't = {intervals[0][0]:.3f} s')
