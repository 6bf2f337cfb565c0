# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A simulation run: physics steps, each sensor frame handed to a consumer (``balance-monitor sim``).

:class:`SimulationRun` builds and settles the scene's :class:`Simulation`, steps it (1 kHz) and
hands every sensor frame (500 Hz) to a :class:`Consumer`: the stages in this process
(:class:`~balance_monitor.sim.offline.PipelineConsumer`), or the ROS bridge that publishes the
frames to the real nodes. The consumer answers with the monitor's latest CoM target, which a
``track_target`` scene follows. The ground truth (the simulator's CoM, the controller's, the
fall) is kept here, from the simulator alone, in a :class:`RunResult`.

The run ends at the scene's duration, or ``after_fall_s`` of simulated time after the fall (a
fallen robot goes through the floor: what follows is of no interest).
"""

from array import array
from collections import deque
from dataclasses import dataclass, field
import time
from typing import Dict, List, Optional, Protocol, Tuple

from balance_monitor.sim.scene import Scene, SceneError
from balance_monitor.sim.simulation import Fall, SensorFrame, Simulation
import numpy as np

# Simulated time kept after the fall [s].
AFTER_FALL_S = 0.25
# A track_target scene follows the target answered to the frame this many frames before
# (20 ms at 500 Hz: a monitor over DDS answers within a few ms, its target at most at its
# 100 Hz solve rate). Fixed, so that a run is the same however the answers travel.
TARGET_LAG_FRAMES = 10


@dataclass(frozen=True)
class StartInfo:
    """
    What a consumer learns before the first frame.

    :ivar scene: the scene.
    :ivar urdf_xml: the robot's URDF (``robot_description``).
    :ivar joint_names: the joint names of every frame, in order.
    :ivar period_s: the sensor frames' period [s] (0.002: 500 Hz).
    """

    scene: Scene
    urdf_xml: str
    joint_names: Tuple[str, ...]
    period_s: float


class Consumer(Protocol):
    """Where the sensor frames go: the stages in process, or DDS."""

    def start(self, info: StartInfo) -> None:
        """Take the robot (publish ``robot_description``) before the first frame."""

    def on_frame(self, frame: SensorFrame, commanded_com_m: np.ndarray) -> Optional[np.ndarray]:
        """
        Take one sensor frame; return the monitor's latest CoM target, or None.

        :param frame: the sensors; every output is stamped ``frame.stamp_s``.
        :param commanded_com_m: the controller's (the IK's) CoM, world frame [m].
        :return: the latest ``com_target`` the monitor published, world frame [m] (3,).
        """

    def on_fall(self, fall: Fall) -> None:
        """Take the ground-truth fall (once, when it happens)."""

    def close(self) -> None:
        """Finish (always called, also after an error)."""


class _Samples:
    """x y z rows, appended one at a time, as a float64 array."""

    def __init__(self):
        self._values = array('d')

    def append(self, xyz) -> None:
        self._values.extend(xyz)

    def rows(self) -> np.ndarray:
        return np.array(self._values, dtype=float).reshape(-1, 3)


@dataclass
class RunResult:
    """
    The ground truth of a run, from the simulator alone, at each sensor frame.

    :ivar scene: the scene.
    :ivar fall: the first loss of a contact, or None.
    :ivar events: every first (cause, contact) loss.
    :ivar times_s: the frames' simulated times [s] (n,).
    :ivar measured_com_m: the simulator's CoM, world frame [m] (n, 3).
    :ivar commanded_com_m: the controller's CoM, world frame [m] (n, 3).
    :ivar target_m: the monitor's target given to the simulation, world frame [m] (n, 3); NaN
        before the first (and in scenes that do not track it).
    :ivar simulated_s: simulated time [s].
    :ivar wall_s: wall time of the run, settling excluded [s].
    :ivar settle_wall_s: wall time of building and settling [s].
    :ivar timings_s: wall time by part [s]: ``physics`` (MuJoCo, steps without the controller),
        ``controller`` (its updates), ``sensors`` (reading them), ``consumer`` (the stages or
        the bridge: see the consumer's own ``timings_s``), ``pacing`` (``realtime`` waits);
        ``cpu``: this process's CPU time (what the run costs, however loaded the machine).
    """

    scene: Scene
    fall: Optional[Fall]
    events: List[Fall]
    times_s: np.ndarray
    measured_com_m: np.ndarray
    commanded_com_m: np.ndarray
    target_m: np.ndarray
    simulated_s: float
    wall_s: float
    settle_wall_s: float
    timings_s: Dict[str, float] = field(default_factory=dict)

    @property
    def speed_x_realtime(self) -> Optional[float]:
        """Return simulated time over wall time (settling excluded)."""
        return self.simulated_s / self.wall_s if self.wall_s > 0.0 else None


class _Stopwatch:
    """Sums the wall time of a wrapped callable's calls."""

    def __init__(self, function):
        self.function = function
        self.total_s = 0.0

    def __call__(self, *args, **kwargs):
        started = time.perf_counter()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.total_s += time.perf_counter() - started


class SimulationRun:
    """
    One run of a scene: physics, sensors to a consumer, targets back.

    :param scene: the validated scene.
    :param consumer: where the frames go.
    :param duration_s: simulated time after settling [s]; None: the scene's.
    :param realtime: pace the run to the wall clock (else as fast as the machine allows).
    :param after_fall_s: simulated time kept after the fall [s].
    :param simulation: an already settled simulation of the scene (default: built in
        :meth:`run`).
    :param target_lag_frames: the answer to frame k is followed from frame k + this on (the
        consumer may give lagged answers itself: then 0).
    """

    def __init__(self, scene: Scene, consumer: Consumer, duration_s: Optional[float] = None,
                 realtime: bool = False, after_fall_s: float = AFTER_FALL_S,
                 simulation: Optional[Simulation] = None,
                 target_lag_frames: int = TARGET_LAG_FRAMES):
        """Check the arguments (the simulation is built in :meth:`run`)."""
        if duration_s is not None and not 0.0 < duration_s < float('inf'):
            raise SceneError(f'--duration: expected a time > 0 [s], got {duration_s}')
        self.scene = scene
        self.consumer = consumer
        self.duration_s = scene.duration_s if duration_s is None else float(duration_s)
        self.realtime = realtime
        self.after_fall_s = after_fall_s
        self.simulation = simulation
        self.target_lag_frames = target_lag_frames

    def run(self) -> RunResult:
        """Simulate; return the ground truth. Raise SceneError if the robot does not settle."""
        started = time.perf_counter()
        sim = self.simulation if self.simulation is not None else Simulation(self.scene)
        settle_wall_s = time.perf_counter() - started
        # The controller runs inside the steps: timed apart from MuJoCo by a wrapper on this
        # simulation's controller (its code untouched).
        controller = sim.controller
        update = _Stopwatch(controller.update)
        controller.update = update
        try:
            return self._loop(sim, settle_wall_s, update)
        finally:
            controller.update = update.function
            self.consumer.close()

    def _loop(self, sim: Simulation, settle_wall_s: float, update: _Stopwatch) -> RunResult:
        scene, consumer = self.scene, self.consumer
        every = sim.steps_per_sensor_frame
        consumer.start(StartInfo(scene, sim.urdf_xml, tuple(sim.joint_names),
                                 every * scene.timestep_s))
        times = array('d')
        measured, commanded, targets = _Samples(), _Samples(), _Samples()
        target = None
        answers = deque()
        no_target = (np.nan, np.nan, np.nan)
        end_s = self.duration_s - 0.5 * scene.timestep_s
        fall_reported = False
        paced_from = None
        step_s = sensors_s = consumer_s = pacing_s = 0.0
        clock = time.perf_counter
        started = clock()
        cpu_started = time.process_time()
        steps = 0
        while sim.time_s < end_s:
            before = clock()
            sim.step()
            after = clock()
            step_s += after - before
            steps += 1
            if sim.fall is not None and not fall_reported:
                fall_reported = True
                consumer.on_fall(sim.fall)
                end_s = min(end_s, sim.fall.time_s + self.after_fall_s)
            if steps % every:
                continue
            frame = sim.sensors()
            commanded_com = sim.commanded_com_m.copy()
            read = clock()
            sensors_s += read - after
            answers.append(consumer.on_frame(frame, commanded_com))
            consumed = clock()
            consumer_s += consumed - read
            if paced_from is None:
                # Paced from the first frame's answer on: a consumer may wait for its nodes.
                paced_from = consumed - frame.stamp_s
            answer = answers.popleft() if len(answers) > self.target_lag_frames else None
            if answer is not None:
                target = np.asarray(answer, dtype=float)
                if scene.track_target:
                    sim.set_com_target(target)
            times.append(frame.stamp_s)
            measured.append(sim.measured_com_m)
            commanded.append(commanded_com)
            targets.append(target if target is not None and scene.track_target else no_target)
            if self.realtime:
                ahead_s = frame.stamp_s - (clock() - paced_from)
                if ahead_s > 0.0:
                    time.sleep(ahead_s)
                pacing_s += clock() - consumed
        wall_s = clock() - started
        cpu_s = time.process_time() - cpu_started
        return RunResult(
            scene=scene, fall=sim.fall, events=list(sim.events),
            times_s=np.array(times, dtype=float), measured_com_m=measured.rows(),
            commanded_com_m=commanded.rows(), target_m=targets.rows(),
            simulated_s=sim.time_s, wall_s=wall_s, settle_wall_s=settle_wall_s,
            timings_s={'physics': step_s - update.total_s, 'controller': update.total_s,
                       'sensors': sensors_s, 'consumer': consumer_s, 'pacing': pacing_s,
                       'cpu': cpu_s})
