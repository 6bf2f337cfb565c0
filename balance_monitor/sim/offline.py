# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The offline consumer of a simulation: the monitor's three stages in this process, no DDS.

Each sensor frame becomes the messages the robot's drivers would publish, serialized
(:class:`~balance_monitor.sim.messages.FrameEncoder`): ``/clock``, the wrenches, ``base_pose``,
``com_commanded`` and ``joint_states``, in that order, stamped with the frame's simulated time.
They are fed to :class:`~balance_monitor.pipeline.pipeline.Pipeline`, the stages the nodes run,
with the parameters of the scene's ``monitor_config`` as the replay reads them; the sensor
topics go in as CDR bytes, as DDS and bags carry them. What the stages publish is kept in a
:class:`~balance_monitor.sim.monitor_trace.MonitorTrace` and, with a recorder, written beside
the inputs (see :mod:`balance_monitor.bag.sim_bag`), with ``/diagnostics`` once a second of
simulated time and the ground-truth fall on ``sim/fall``.
"""

from dataclasses import replace
import json
import time
from typing import Dict, Optional, Protocol, Sequence, Tuple

from balance_monitor.bag.sim_bag import jazzy_typestore
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import STAGE_NAMES
from balance_monitor.pipeline.health import DroppedInputs
from balance_monitor.pipeline.pipeline import Pipeline, Rejection
from balance_monitor.sim.messages import EncodedFrame, FrameEncoder, POINT_TYPE
from balance_monitor.sim.monitor_trace import MonitorTrace, Region
from balance_monitor.sim.run import StartInfo
from balance_monitor.sim.scene import Scene, SceneError
from balance_monitor.sim.simulation import Fall, SensorFrame
from msg_conversions.common import header, Stamp
from msg_conversions.contacts import contact_name
from msg_conversions.diagnostics import diagnostic_array
from msg_conversions.factory import RosbagsFactory
from msg_conversions.serialized import read_float64, read_point_stamped
import numpy as np

ESTIMATOR = 'contact_estimator'
DESCRIPTION_TYPE = 'std_msgs/msg/String'
# The ground-truth fall: one std_msgs/String, JSON {time_s, cause, contact, value}, latched.
FALL_TOPIC = 'sim/fall'
FALL_TYPE = 'std_msgs/msg/String'
# /diagnostics is written once per this much simulated time [s], as the nodes publish it.
DIAGNOSTICS_PERIOD_S = 1.0


class Recorder(Protocol):
    """Where a consumer writes what passed (a bag)."""

    def write_input(self, topic: str, msgtype: str, time_ns: int, data) -> None:
        """Write one input message (CDR bytes or a rosbags message) at a log time [ns]."""

    def write_outputs(self, time_ns: int, outputs: Sequence[Tuple[str, object]]) -> None:
        """Write the stages' outputs, ``(topic, bytes or message)``, at a log time [ns]."""


def fall_json(fall: Fall) -> str:
    """Return a fall as the JSON of ``sim/fall``: time_s, cause, contact, value."""
    return json.dumps({'time_s': round(fall.time_s, 6), 'cause': fall.cause.value,
                       'contact': fall.contact, 'value': fall.value})


class PipelineConsumer:
    """
    The stages in this process, fed each sensor frame.

    :param scene: the scene (its ``monitor_config`` gives the stages' parameters).
    :param recorder: where inputs and outputs are written (None: nowhere).
    :raises SceneError: the monitor's parameter file is invalid (the message names it).
    """

    def __init__(self, scene: Scene, recorder: Optional[Recorder] = None):
        """Build the stages."""
        self.scene = scene
        self.recorder = recorder
        try:
            self.parameters = read_config(scene.monitor_config)
            self.typestore = jazzy_typestore()
            self.factory = RosbagsFactory(self.typestore)
            self.pipeline = Pipeline(self.factory, self.parameters)
        except ValueError as error:   # ConfigError, ParameterFileError
            raise SceneError(f'{scene.path.name}: monitor_config {scene.monitor_config}: '
                             f'{error}') from None
        estimator = self.parameters[ESTIMATOR]
        self.world_frame = estimator.get('world_frame', 'world')
        self.encoder = FrameEncoder(self.world_frame, self.pipeline.estimator.base_pose_type)
        self.names = tuple(estimator.get('contacts.names', ()))
        self.trace = MonitorTrace()
        self.dropped = {name: DroppedInputs() for name in STAGE_NAMES}
        self.first_rejection: Optional[Rejection] = None
        self.counts: Dict[str, int] = {}
        self.fall: Optional[Fall] = None
        self.timings_s = {'messages': 0.0, 'stages': 0.0, 'bag': 0.0, 'trace': 0.0}
        self._target: Optional[np.ndarray] = None
        self._region: Optional[Region] = None
        self._next_diagnostics_s = 0.0

    # --- Consumer ------------------------------------------------------------------------

    def start(self, info: StartInfo) -> None:
        """Feed ``robot_description`` (written latched, at t = 0)."""
        message = self.factory.make(DESCRIPTION_TYPE, data=info.urdf_xml)
        self._input('robot_description', DESCRIPTION_TYPE, 0, message)
        self._feed(0, 'robot_description', message)

    def on_frame(self, frame: SensorFrame, commanded_com_m: np.ndarray) -> Optional[np.ndarray]:
        """Feed one frame's messages; return the latest ``com_target`` (world) or None."""
        started = time.perf_counter()
        encoded = self.encoder.encode(frame, commanded_com_m)
        self.timings_s['messages'] += time.perf_counter() - started
        return self.on_encoded(encoded)

    def on_encoded(self, encoded: EncodedFrame) -> Optional[np.ndarray]:
        """Feed one frame's messages, already built; return the latest ``com_target``."""
        clock = time.perf_counter
        time_ns, stamp = encoded.time_ns, encoded.stamp
        margins: Dict[str, float] = {}
        for topic, msgtype, data in encoded.messages:
            self._input(topic, msgtype, time_ns, data)
            if topic == 'com_commanded':
                started = clock()
                x, y, z = encoded.commanded_com_m.tolist()
                message = self.factory.make(POINT_TYPE, header=header(
                    self.factory, stamp, self.world_frame), point=self.factory.make(
                    'geometry_msgs/msg/Point', x=x, y=y, z=z))
                self.timings_s['messages'] += clock() - started
            elif topic in self.pipeline.serialized_topics:
                message = data
            else:
                continue
            for out_topic, out_message in self._feed(time_ns, topic, message):
                if out_topic in ('region/margin', 'region/commanded_margin'):
                    margins[out_topic] = read_float64(out_message, out_topic)
                elif out_topic == 'com_target':
                    self._target = read_point_stamped(out_message, out_topic).point_m
        seconds = stamp.seconds
        if seconds >= self._next_diagnostics_s:
            self._next_diagnostics_s = seconds + DIAGNOSTICS_PERIOD_S
            self._diagnostics(time_ns, stamp)
        traced = clock()
        region = self.pipeline.region
        self.trace.append(seconds, margins.get('region/margin'),
                          margins.get('region/commanded_margin'), region.com_m, self._target,
                          region.commanded_m, region.com_radius_m, self._current_region())
        self.timings_s['trace'] += clock() - traced
        return self._target

    def on_fall(self, fall: Fall) -> None:
        """Write the ground-truth fall on ``sim/fall``."""
        self.fall = fall
        self._input(FALL_TOPIC, FALL_TYPE, round(fall.time_s * 1e9),
                    self.factory.make(FALL_TYPE, data=fall_json(fall)))

    def close(self) -> None:
        """Nothing to release (the recorder is its owner's)."""

    # --- stages, recording ---------------------------------------------------------------

    def _feed(self, time_ns: int, topic: str, message) -> list:
        started = time.perf_counter()
        outputs = self.pipeline.feed(topic, message)
        rejections = self.pipeline.take_rejections()
        fed = time.perf_counter()
        self.timings_s['stages'] += fed - started
        for rejection in rejections:
            if self.first_rejection is None:
                self.first_rejection = rejection
            self.dropped[rejection.stage].reject(rejection.reason)
        for out_topic, _ in outputs:
            self.counts[out_topic] = self.counts.get(out_topic, 0) + 1
        if self.recorder is not None and outputs:
            self.recorder.write_outputs(time_ns, outputs)
            self.timings_s['bag'] += time.perf_counter() - fed
        return outputs

    def _input(self, topic: str, msgtype: str, time_ns: int, data) -> None:
        if self.recorder is not None:
            started = time.perf_counter()
            self.recorder.write_input(topic, msgtype, time_ns, data)
            self.timings_s['bag'] += time.perf_counter() - started

    def _diagnostics(self, time_ns: int, stamp: Stamp) -> None:
        """Write each stage's health as its node would publish it (one DiagnosticArray each)."""
        if self.recorder is None:
            return
        started = time.perf_counter()
        outputs = [('/diagnostics', diagnostic_array(
            self.factory, stamp, name, 'sim', self.dropped[name].report(stage.health)))
            for name, stage in self.pipeline.stages.items()]
        self.recorder.write_outputs(time_ns, outputs)
        self.counts['/diagnostics'] = self.counts.get('/diagnostics', 0) + len(outputs)
        self.timings_s['bag'] += time.perf_counter() - started

    def _current_region(self) -> Optional[Region]:
        """Return the region the monitor has now (a new Region only when it changed)."""
        region = self.pipeline.region
        polygon = region.tracker.polygon
        if polygon is None:
            return None
        if self._region is None or self._region.polygon is not polygon:
            contacts = tuple(replace(contact, name=contact_name(
                int(contact.name.rsplit('_', 1)[1]), self.names))
                for contact in region.tracker.contacts)
            self._region = Region(polygon, contacts, float(region.mass_kg),
                                  float(region.gravity_mps2))
        return self._region

    @property
    def rejected_inputs(self) -> int:
        """Return the inputs the stages rejected in all."""
        return sum(dropped.rejected_total for dropped in self.dropped.values())
