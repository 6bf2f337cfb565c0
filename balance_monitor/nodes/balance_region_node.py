# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
balance_region: the static-equilibrium polygon, the margins and the RViz markers.

Subscribes ``contacts`` (the polygon is recomputed only when the set changes beyond
``contact_tolerance``), ``com`` (``region/margin`` on every message), ``com_target`` and
``chebyshev/com_radius`` (``region/target_margin``), ``com_commanded`` (drawn only) and, while
``mass`` is 0, ``robot_description``. Publishes ``region/polygon`` (PolygonStamped,
transient-local), the margins (Float64 [m], positive inside) and ``region/markers`` at most at
``markers_rate``.
"""

from typing import Optional

from balance_monitor.config import REGION_PARAMETERS, stage_values
from balance_monitor.equilibrium import EmptyContactSetError
from balance_monitor.nodes.base import BalanceNode, LATCHED_QOS, OUTPUT_QOS, run, SENSOR_QOS
from balance_monitor.polygon import FEASIBLE, PolygonComputer, STATUS_UNBOUNDED
from balance_monitor.region_tracker import RegionTracker
from geometry_msgs.msg import PointStamped, PolygonStamped
from msg_conversions.common import float64, MessageError, read_point, require_frame, Stamp
from msg_conversions.contacts import contacts_from_cloud
from msg_conversions.diagnostics import ERROR, WARN
from msg_conversions.region import (MarkerBuilder, MarkerScene, plane_height_m,
                                    polygon_stamped)
import numpy as np
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray


class BalanceRegionNode(BalanceNode):
    """
    The balance region node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, **kwargs):
        """Declare parameters, create the polygon computer and subscribe."""
        super().__init__('balance_region', **kwargs)
        self.declare_specs(REGION_PARAMETERS)
        stage_values(REGION_PARAMETERS, self.lookup())
        self.world_frame = self.get_parameter('world_frame').value
        self.tracker = self._make_tracker()
        self.markers = MarkerBuilder(self.factory, self.world_frame)
        self.com_m: Optional[np.ndarray] = None
        self.target_m: Optional[np.ndarray] = None
        self.commanded_m: Optional[np.ndarray] = None
        self.com_radius_m = 0.0
        self._markers_stamp_s: Optional[float] = None
        self.track_mass()
        self._polygon = self.create_publisher(PolygonStamped, 'region/polygon', LATCHED_QOS)
        self._margin = self.create_publisher(Float64, 'region/margin', OUTPUT_QOS)
        self._target_margin = self.create_publisher(Float64, 'region/target_margin', OUTPUT_QOS)
        self._markers = self.create_publisher(MarkerArray, 'region/markers', OUTPUT_QOS)
        self.create_subscription(PointCloud2, 'contacts', self.on_contacts, SENSOR_QOS)
        self.create_subscription(PointStamped, 'com', self.on_com, SENSOR_QOS)
        self.create_subscription(PointStamped, 'com_target', self.on_target, SENSOR_QOS)
        self.create_subscription(Float64, 'chebyshev/com_radius', self.on_com_radius, SENSOR_QOS)
        self.create_subscription(PointStamped, 'com_commanded', self.on_commanded, SENSOR_QOS)
        self.watch_parameters()

    def _make_tracker(self) -> RegionTracker:
        return RegionTracker(PolygonComputer(self.get_parameter('solver').value,
                                             self.get_parameter('precision').value),
                             self.get_parameter('contact_tolerance').value)

    def check_parameters(self, lookup) -> None:
        """Validate the top-level values."""
        stage_values(REGION_PARAMETERS, lookup)

    def apply_parameters(self) -> None:
        """Take a new precision, tolerance or mass: the polygon is recomputed on the next set."""
        super().apply_parameters()
        self.tracker = self._make_tracker()

    def _point(self, message: PointStamped, topic: str) -> np.ndarray:
        require_frame(message, self.world_frame, topic)
        return read_point(message, topic)

    def on_contacts(self, message: PointCloud2) -> None:
        """Recompute the polygon when the contact set changed; publish it then."""
        stamp = Stamp.of(message)
        try:
            require_frame(message, self.world_frame, 'contacts')
            contacts, _ = contacts_from_cloud(message)
        except MessageError as error:
            self.reject(error)
            return
        weight = self.weight()
        if weight is None:
            return
        self.input_received()
        try:
            changed = self.tracker.update(contacts, weight[0], weight[1])
        except EmptyContactSetError as error:
            self.health.update(ERROR, str(error))
            return
        polygon = self.tracker.polygon
        if changed:
            self._polygon.publish(polygon_stamped(self.factory, stamp, self.world_frame,
                                                  polygon, plane_height_m(contacts)))
        self.health.values = {'status': polygon.status, 'vertices': str(len(polygon.vertices_m)),
                              'area_m2': f'{polygon.area_m2:.4f}',
                              'compute_time_ms': f'{polygon.compute_time_s * 1e3:.2f}'}
        if polygon.status == FEASIBLE:
            self.healthy(f'region of {len(contacts)} contacts, {polygon.area_m2:.4f} m^2')
        elif polygon.status == STATUS_UNBOUNDED:
            self.health.update(WARN, polygon.message or 'unbounded region (clipped)')
        else:
            self.health.update(ERROR, f'{polygon.status}: {polygon.message}')

    def on_com(self, message: PointStamped) -> None:
        """Publish the measured CoM's margin, and the markers at most at markers_rate."""
        try:
            self.com_m = self._point(message, 'com')
        except MessageError as error:
            self.reject(error)
            return
        result = self.tracker.margin(self.com_m)
        if result is not None and result.distance_m is not None:
            self._margin.publish(float64(self.factory, result.distance_m))
            self.health.values['margin_m'] = f'{result.distance_m:.4f}'
        stamp = Stamp.of(message)
        period = 1.0 / self.get_parameter('markers_rate').value
        if self._markers_stamp_s is None or \
                not 0.0 <= stamp.seconds - self._markers_stamp_s < period:
            self._markers_stamp_s = stamp.seconds
            self._markers.publish(self.markers.build(stamp, MarkerScene(
                self.tracker.polygon, self.tracker.contacts, self.com_m, self.target_m,
                self.commanded_m, self.com_radius_m)))

    def on_target(self, message: PointStamped) -> None:
        """Publish the target's margin."""
        try:
            self.target_m = self._point(message, 'com_target')
        except MessageError as error:
            self.reject(error)
            return
        result = self.tracker.margin(self.target_m)
        if result is not None and result.distance_m is not None:
            self._target_margin.publish(float64(self.factory, result.distance_m))

    def on_com_radius(self, message: Float64) -> None:
        """Keep r_com for the circle."""
        value = float(message.data)
        if not np.isfinite(value) or value < 0.0:
            self.reject(MessageError(f'chebyshev/com_radius: {value} is not a radius'))
            return
        self.com_radius_m = value

    def on_commanded(self, message: PointStamped) -> None:
        """Keep the commanded CoM for the markers."""
        try:
            self.commanded_m = self._point(message, 'com_commanded')
        except MessageError as error:
            self.reject(error)


def main(args=None) -> int:
    """Run the balance region node."""
    return run(BalanceRegionNode, args)
