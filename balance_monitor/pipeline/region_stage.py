# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The balance region's stage: contacts and CoMs in, the polygon, margins and markers out."""


from typing import List, Optional, Tuple

from balance_monitor.core.margin import Margin
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.core.status import Status
from balance_monitor.params.specs import REGION_PARAMETERS, stage_values
from balance_monitor.pipeline.health import ERROR, OK, STALE, WARN
from balance_monitor.pipeline.region_tracker import RegionTracker
from balance_monitor.pipeline.stage import Output, WeightedStage
from msg_conversions.common import MessageError, read_point, require_frame
from msg_conversions.factory import MessageFactory
from msg_conversions.region import MarkerBuilder, MarkerScene, plane_height_m, polygon_stamped
from msg_conversions.serialized import float64_cdr, read_float64
import numpy as np


class RegionStage(WeightedStage):
    """
    balance_region: polygon (recomputed when the contacts change), margins, markers.

    :param tracker: the polygon cache.
    :param markers_rate_hz: largest rate of ``region/markers`` (by input stamps) [Hz].
    :param input_timeout_s: the commanded CoM or the target is no longer drawn when none came
        for this long, by the measured CoM's stamps (the controller stopped sending it, the
        solver finds none) [s].
    """

    def __init__(self, factory: MessageFactory, world_frame: str, tracker: RegionTracker,
                 mass_kg: float, gravity_mps2: float, markers_rate_hz: float,
                 input_timeout_s: float):
        """Start with nothing known."""
        super().__init__(factory, world_frame, mass_kg, gravity_mps2)
        self.tracker = tracker
        self.markers_rate_hz = markers_rate_hz
        self.input_timeout_s = input_timeout_s
        self.markers = MarkerBuilder(world_frame)
        self.com_m: Optional[np.ndarray] = None
        self.target_m: Optional[np.ndarray] = None
        self.commanded_m: Optional[np.ndarray] = None
        # The measured CoM's stamp when the commanded CoM (its own stamp may be unset) and the
        # target last came.
        self._commanded_at_s: Optional[float] = None
        self._target_at_s: Optional[float] = None
        self._com_stamp_s: Optional[float] = None
        self.com_radius_m = 0.0
        self.margin: Optional[Margin] = None
        # The polygon last judged, and what it alone says (see _judge).
        self._region_health: tuple = (None, STALE, '')
        self._markers_stamp_s: Optional[float] = None

    def on_contacts(self, data: bytes) -> List[Output]:
        """
        Recompute the polygon when the contact set changed, and publish it then.

        No contact gives an empty region (ERROR): an empty polygon is published, so that the
        latched one is not the last set's, and no margin until contacts return.
        """
        read = self._read_contacts(data)
        if read is None:
            return []
        stamp, contacts, mass_kg, gravity_mps2 = read
        changed = self.tracker.update(contacts, mass_kg, gravity_mps2)
        polygon = self.tracker.polygon
        if polygon.is_empty:   # no region (no contact, or none balances): no target to show
            self.target_m = None
        self.health.values = {'status': polygon.status, 'vertices': str(len(polygon.vertices_m)),
                              'area_m2': f'{polygon.area_m2:.4f}',
                              'compute_time_ms': f'{polygon.compute_time_s * 1e3:.2f}'}
        self._judge()
        if not changed:
            return []
        return [('region/polygon', polygon_stamped(self.factory, stamp, self.world_frame,
                                                   polygon, plane_height_m(contacts)))]

    def on_com(self, data: bytes) -> List[Output]:
        """Publish the measured CoM's margin, and the markers at most at markers_rate."""
        reading = self._read_point(data, 'com')
        self.com_m = reading.point_m
        stamp = reading.stamp
        self._com_stamp_s = stamp.seconds
        self.commanded_m, self._commanded_at_s = self._aged(self.commanded_m,
                                                            self._commanded_at_s, stamp.seconds)
        self.target_m, self._target_at_s = self._aged(self.target_m, self._target_at_s,
                                                      stamp.seconds)
        outputs: List[Output] = []
        self.margin = self.tracker.margin(self.com_m, self.target_m, self.com_radius_m)
        if self.margin is not None and self.margin.distance_m is not None:
            outputs.append(('region/margin', float64_cdr(self.margin.distance_m)))
            self.health.values['margin_m'] = f'{self.margin.distance_m:.4f}'
            self._judge()
        if (self._markers_stamp_s is None or not 0.0 <= stamp.seconds - self._markers_stamp_s
                < 1.0 / self.markers_rate_hz) and self.wanted('region/markers'):
            self._markers_stamp_s = stamp.seconds
            outputs.append(('region/markers', self.markers.build(stamp, MarkerScene(
                self.tracker.polygon, self.tracker.contacts, self.com_m, self.target_m,
                self.commanded_m, self.com_radius_m))))
        return outputs

    def _aged(self, point_m: Optional[np.ndarray], came_at_s: Optional[float],
              now_s: float) -> tuple:
        """Return ``(point, when it came)``, the point None once it is input_timeout_s old."""
        if point_m is None:
            return None, came_at_s
        if came_at_s is None:   # it came before the first measured CoM
            return point_m, now_s
        if abs(now_s - came_at_s) > self.input_timeout_s:
            return None, came_at_s
        return point_m, came_at_s

    def _judge(self) -> None:
        """Set the health from the region and the measured CoM's last margin."""
        polygon = self.tracker.polygon
        if self._region_health[0] is not polygon:   # worded once per polygon, not per frame
            self._region_health = (polygon, *self._region_verdict(polygon))
        _, level, message = self._region_health
        distance_m = None if self.margin is None else self.margin.distance_m
        if level == OK and distance_m is not None and distance_m < 0.0:
            level, message = WARN, (f'the measured CoM is {-distance_m * 1e3:.1f} mm outside '
                                    'the region: statically unbalanced')
        self.health.update(level, message)

    def _region_verdict(self, polygon) -> Tuple[int, str]:
        """Return the level and reason a polygon alone gives."""
        if polygon.status == Status.FEASIBLE:
            return OK, (f'region of {len(self.tracker.contacts)} contacts, '
                        f'{polygon.area_m2:.4f} m^2')
        if polygon.status == Status.UNBOUNDED:
            return WARN, polygon.message or 'unbounded region (clipped)'
        return ERROR, f'{polygon.status}: {polygon.message}'

    def on_target(self, data: bytes) -> List[Output]:
        """Publish the target's margin (the target a serialized PointStamped)."""
        target = self._read_point(data, 'com_target').point_m
        outputs = self._margin_output('region/target_margin', target)
        if outputs:
            self.target_m, self._target_at_s = target, self._com_stamp_s
        return outputs

    def on_com_radius(self, data: bytes) -> List[Output]:
        """Keep r_com (a serialized Float64) for the circle."""
        value = read_float64(data, 'chebyshev/com_radius')
        if not np.isfinite(value) or value < 0.0:
            raise MessageError(f'chebyshev/com_radius: {value} is not a radius')
        self.com_radius_m = value
        return []

    def on_commanded(self, message) -> List[Output]:
        """
        Publish the commanded CoM's margin; keep it for the markers.

        It is drawn until ``input_timeout_s`` of measured-CoM stamps pass without one.
        """
        require_frame(message.header.frame_id, self.world_frame, 'com_commanded')
        self.commanded_m = read_point(message, 'com_commanded')
        self._commanded_at_s = self._com_stamp_s
        return self._margin_output('region/commanded_margin', self.commanded_m)

    def _margin_output(self, topic: str, point_m) -> List[Output]:
        """Return a point's margin on ``topic``; nothing without a region (none yet, empty)."""
        result = self.tracker.margin(point_m)
        if result is None or result.distance_m is None:
            return []
        return [(topic, float64_cdr(result.distance_m))]


def build_region_tracker(values: dict) -> RegionTracker:
    """Return the polygon cache for validated region parameters."""
    return RegionTracker(PolygonComputer(values['solver'], values['precision']),
                         values['contact_tolerance'])


def build_region_stage(factory: MessageFactory, lookup) -> RegionStage:
    """Return the region stage for parameter values; raise ConfigError if invalid."""
    values = stage_values(REGION_PARAMETERS, lookup)
    return RegionStage(factory, values['world_frame'], build_region_tracker(values),
                       values['mass'], values['gravity'], values['markers_rate'],
                       values['input_timeout_s'])
