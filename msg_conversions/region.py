# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The region's outputs: the polygon (PolygonStamped) and the RViz markers (MarkerArray).

Markers follow the seed paper's Fig. 2, drawn in the horizontal plane of the lowest contact:
namespace ``region`` (the polygon, closed LINE_STRIP), ``chebyshev_circle`` (the r_com circle
around the target), ``contacts`` (rectangles, or spheres for point contacts, at their real
poses) and ``com`` (id 0 target green, 1 commanded yellow, 2 measured blue). Nothing with NaN
or Inf is ever built; a missing item is a DELETE, and ``contacts`` gets a DELETEALL first when
its count changes.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

from balance_monitor.contact import Contact
from balance_monitor.polygon import EquilibriumPolygon
from msg_conversions.common import header, point, pose, Stamp
from msg_conversions.factory import MessageFactory
import numpy as np

_LINE_STRIP = 4
_SPHERE = 2
_ADD, _DELETE, _DELETEALL = 0, 2, 3
_CIRCLE_SEGMENTS = 64
_LINE_WIDTH_M = 0.01
_COM_DIAMETER_M = 0.04
_POINT_CONTACT_DIAMETER_M = 0.03
LIFETIME_S = 1.0

REGION_RGBA = (0.1, 0.4, 0.9, 1.0)
CIRCLE_RGBA = (0.1, 0.7, 0.2, 1.0)
CONTACT_RGBA = (0.4, 0.4, 0.4, 1.0)
TARGET_RGBA = (0.1, 0.7, 0.2, 1.0)
COMMANDED_RGBA = (0.95, 0.75, 0.1, 1.0)
MEASURED_RGBA = (0.1, 0.3, 0.9, 1.0)


def polygon_stamped(factory: MessageFactory, stamp: Stamp, frame_id: str,
                    polygon: EquilibriumPolygon, height_m: float):
    """Return the polygon as a PolygonStamped (float32 points, not closed; empty if empty)."""
    points = [factory.make('geometry_msgs/msg/Point32', x=float(x), y=float(y),
                           z=float(height_m)) for x, y in polygon.vertices_m]
    return factory.make('geometry_msgs/msg/PolygonStamped',
                        header=header(factory, stamp, frame_id),
                        polygon=factory.make('geometry_msgs/msg/Polygon', points=points))


@dataclass(frozen=True)
class MarkerScene:
    """
    What the markers show, world frame.

    :ivar polygon: the equilibrium polygon (None before the first contact set).
    :ivar contacts: the active contacts.
    :ivar com_m: the measured CoM [m], or None.
    :ivar target_m: the CoM target [m], or None.
    :ivar commanded_m: the commanded CoM [m], or None.
    :ivar com_radius_m: r_com around the target [m].
    """

    polygon: Optional[EquilibriumPolygon]
    contacts: Sequence[Contact]
    com_m: Optional[np.ndarray]
    target_m: Optional[np.ndarray]
    commanded_m: Optional[np.ndarray]
    com_radius_m: float


def plane_height_m(contacts: Sequence[Contact]) -> float:
    """Return the height of the plane the region is drawn in: the lowest contact [m]."""
    return min((contact.position_m[2] for contact in contacts), default=0.0)


class MarkerBuilder:
    """
    Builds the MarkerArray, remembering the contact count to send DELETEALL on a change.

    :param factory: message factory.
    :param frame_id: the world frame.
    """

    def __init__(self, factory: MessageFactory, frame_id: str):
        """Start with no contacts drawn."""
        self.factory = factory
        self.frame_id = frame_id
        self._contact_count: Optional[int] = None

    def build(self, stamp: Stamp, scene: MarkerScene):
        """Return the MarkerArray of a scene."""
        self._header = header(self.factory, stamp, self.frame_id)
        height = plane_height_m(scene.contacts)
        markers = []
        if self._contact_count != len(scene.contacts):
            markers.append(self._marker('contacts', 0, _LINE_STRIP, action=_DELETEALL))
            self._contact_count = len(scene.contacts)
        polygon = scene.polygon
        vertices = [] if polygon is None else [(x, y, height) for x, y in polygon.vertices_m]
        markers.append(self._line('region', 0, vertices, REGION_RGBA, closed=True))
        circle = []
        if scene.target_m is not None and scene.com_radius_m > 0.0:
            angles = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_SEGMENTS, endpoint=False)
            circle = [(scene.target_m[0] + scene.com_radius_m * math.cos(angle),
                       scene.target_m[1] + scene.com_radius_m * math.sin(angle), height)
                      for angle in angles]
        markers.append(self._line('chebyshev_circle', 0, circle, CIRCLE_RGBA, closed=True))
        for index, contact in enumerate(scene.contacts):
            if contact.is_point:
                markers.append(self._sphere('contacts', index, contact.position_m,
                                            _POINT_CONTACT_DIAMETER_M, CONTACT_RGBA))
            else:
                markers.append(self._line('contacts', index, contact.corners_m(),
                                          CONTACT_RGBA, closed=True))
        for index, (com, rgba) in enumerate(((scene.target_m, TARGET_RGBA),
                                             (scene.commanded_m, COMMANDED_RGBA),
                                             (scene.com_m, MEASURED_RGBA))):
            centre = None if com is None else (com[0], com[1], height)
            markers.append(self._sphere('com', index, centre, _COM_DIAMETER_M, rgba))
        return self.factory.make('visualization_msgs/msg/MarkerArray', markers=markers)

    def _marker(self, ns: str, marker_id: int, shape: int, action: int = _ADD, points=(),
                centre=(0.0, 0.0, 0.0), scale=(0.0, 0.0, 0.0), rgba=(0.0, 0.0, 0.0, 0.0)):
        factory = self.factory
        sec = int(LIFETIME_S)
        return factory.make(
            'visualization_msgs/msg/Marker', header=self._header, ns=ns, id=marker_id,
            type=shape, action=action, pose=pose(factory, centre, (0.0, 0.0, 0.0, 1.0)),
            scale=factory.make('geometry_msgs/msg/Vector3', x=float(scale[0]),
                               y=float(scale[1]), z=float(scale[2])),
            color=factory.make('std_msgs/msg/ColorRGBA', r=float(rgba[0]), g=float(rgba[1]),
                               b=float(rgba[2]), a=float(rgba[3])),
            lifetime=factory.make('builtin_interfaces/msg/Duration', sec=sec,
                                  nanosec=int((LIFETIME_S - sec) * 1e9)),
            points=[point(factory, xyz) for xyz in points])

    def _line(self, ns: str, marker_id: int, vertices, rgba, closed: bool):
        vertices = [tuple(vertex) for vertex in vertices]
        if len(vertices) < 2 or not np.isfinite(vertices).all():
            if len(vertices) == 1 and np.isfinite(vertices).all():
                return self._sphere(ns, marker_id, vertices[0], _LINE_WIDTH_M * 2, rgba)
            return self._marker(ns, marker_id, _LINE_STRIP, action=_DELETE)
        if closed and len(vertices) > 2:
            vertices.append(vertices[0])
        return self._marker(ns, marker_id, _LINE_STRIP, points=vertices,
                            scale=(_LINE_WIDTH_M, 0.0, 0.0), rgba=rgba)

    def _sphere(self, ns: str, marker_id: int, centre, diameter_m: float, rgba):
        if centre is None or not np.isfinite(centre).all():
            return self._marker(ns, marker_id, _SPHERE, action=_DELETE)
        return self._marker(ns, marker_id, _SPHERE, centre=centre,
                            scale=(diameter_m,) * 3, rgba=rgba)
