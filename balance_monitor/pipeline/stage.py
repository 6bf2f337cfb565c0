# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The base of the pipeline's three stages: message in, messages out, without ROS.

Each stage is what one node does: it reads input messages, calls the core and returns the
messages to publish as ``(topic, message)`` pairs. The nodes publish them over DDS; the replay
writes them to a bag. What passes every frame is serialized, as DDS and bags carry it: the
estimator's sensor inputs (joint states, base pose, wrenches; see
:mod:`msg_conversions.sensor_inputs`) and the stages' own per-frame topics (``contacts``,
``com``, ``com_target``, the radii and margins; see :mod:`msg_conversions.serialized`), built
and read as CDR bytes. ``robot_description`` and ``com_commanded`` come as message objects
(rclpy or rosbags); the display outputs ``contacts/frames`` and ``region/markers`` are built
as CDR bytes too, and the polygon (rare) with a message factory. An unusable input raises
:class:`~balance_monitor.core.errors.InputError` (the caller drops it and reports it); the
stage's :class:`~balance_monitor.pipeline.health.Health` says how it is doing, and ``events``
collects what is worth logging (contact switches, a model loaded).
"""

from typing import Callable, Dict, List, Optional, Tuple

from balance_monitor.pipeline.health import ERROR, Health, STALE, WARN
from balance_monitor.robot.robot_model import RobotModel, RobotModelError
from msg_conversions.common import require_frame
from msg_conversions.contacts import read_contacts
from msg_conversions.factory import MessageFactory
from msg_conversions.serialized import PointReading, read_point_stamped

Output = Tuple[str, object]


class Stage:
    """
    What every stage has: a factory, the world frame, health and events.

    :param factory: builds the output messages.
    :param world_frame: frame_id of inputs and outputs.
    """

    def __init__(self, factory: MessageFactory, world_frame: str):
        """Start STALE, waiting for input."""
        self.factory = factory
        self.world_frame = world_frame
        self.health = Health()
        self.events: List[str] = []
        # Latched inputs rejected, until a valid one replaces them: topic -> why. Reported on
        # every health report meanwhile (a latched input is not sent again).
        self.rejected_latched: Dict[str, str] = {}
        # Whether an output that only displays read (contacts/frames, region/markers) is
        # worth building: the nodes make it "does anything subscribe"; the replay writes all.
        self.wanted: Callable[[str], bool] = lambda topic: True

    def reject(self, error: Exception) -> None:
        """Note a dropped input: WARN with the reason."""
        self.health.update(WARN, f'rejected input: {error}')

    def drain_events(self) -> List[str]:
        """Return and forget the events since the last call."""
        events, self.events = self.events, []
        return events

    def take_description(self, urdf: str, in_use: Optional[str],
                         load: Callable[[str], None]) -> None:
        """
        Load a robot_description with ``load`` unless it is the one in use.

        The same URDF again (a looping play publishes it at every start) loads nothing. One
        that ``load`` refuses (RobotModelError) is an ERROR and stays in
        :attr:`rejected_latched` until a good one, or the one in use, comes.
        """
        if urdf != in_use:
            try:
                load(urdf)
            except RobotModelError as error:
                self.health.update(ERROR, f'robot_description rejected: {error}')
                self.rejected_latched['robot_description'] = str(error)
                return
        self.rejected_latched.pop('robot_description', None)


class WeightedStage(Stage):
    """
    A stage that needs m g: from ``mass_kg``, or from robot_description when it is 0.

    :param mass_kg: robot mass [kg]; 0 takes it from robot_description.
    :param gravity_mps2: gravity [m/s^2].
    """

    def __init__(self, factory: MessageFactory, world_frame: str, mass_kg: float,
                 gravity_mps2: float):
        """Keep the mass source."""
        super().__init__(factory, world_frame)
        self.mass_parameter_kg = mass_kg
        self.mass_kg: Optional[float] = mass_kg or None
        self.gravity_mps2 = gravity_mps2
        self._urdf: Optional[str] = None
        self._description_mass_kg: Optional[float] = None
        if self.mass_kg is None:
            self.health.update(STALE, 'waiting for robot_description (or set the mass)')

    def set_weight(self, mass_kg: float, gravity_mps2: float) -> None:
        """Take new parameter values (mass 0: the mass from robot_description, once known)."""
        self.mass_parameter_kg = mass_kg
        self.gravity_mps2 = gravity_mps2
        self.mass_kg = mass_kg or self._description_mass_kg

    def on_robot_description(self, message) -> List[Output]:
        """
        Keep the URDF's mass, used while the mass parameter is 0; a bad URDF is an ERROR.

        A URDF without mass (no link has an ``<inertial>``) leaves the mass to the parameter.
        """
        self.take_description(message.data, self._urdf, self._take_mass)
        return []

    def _take_mass(self, urdf: str) -> None:
        mass = RobotModel(urdf).mass_kg
        self._urdf = urdf
        self._description_mass_kg = mass if mass > 0.0 else None
        if not self.mass_parameter_kg:
            self.mass_kg = self._description_mass_kg
            if self.mass_kg is not None:
                self.events.append(f'mass from robot_description: {mass:.3f} kg')

    def weight(self) -> Optional[Tuple[float, float]]:
        """Return (mass [kg], gravity [m/s^2]), or None (STALE or ERROR) while it is unknown."""
        if self.mass_kg is None:
            if self._urdf is None:
                self.health.update(STALE, 'waiting for robot_description (or set the mass)')
            else:
                self.health.update(ERROR, 'robot_description has no mass (no link has an '
                                          '<inertial>): set the mass parameter')
            return None
        return self.mass_kg, self.gravity_mps2

    def _read_contacts(self, data: bytes) -> Optional[tuple]:
        """Return (stamp, contacts, mass, gravity) of a serialized ``contacts``; None without m."""
        reading = read_contacts(data)
        require_frame(reading.frame_id, self.world_frame, 'contacts')
        weight = self.weight()
        return None if weight is None else (reading.stamp, reading.contacts) + weight

    def _read_point(self, data: bytes, topic: str) -> PointReading:
        """Return a serialized PointStamped, which must be in the world frame."""
        reading = read_point_stamped(data, topic)
        require_frame(reading.frame_id, self.world_frame, topic)
        return reading
