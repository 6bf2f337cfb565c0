# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The region's outputs: the polygon (PolygonStamped) and the RViz markers (MarkerArray).

Markers follow the seed paper's Fig. 2, drawn in the horizontal plane of the lowest contact:
namespace ``region`` (the polygon, closed LINE_STRIP), ``chebyshev_circle`` (the r_com circle
around the target), ``contacts`` (rectangles, or spheres for point contacts, at their real
poses) and ``com`` (id 0 target green, 1 commanded yellow, 2 measured blue). Nothing with NaN
or Inf is ever built; a missing item is a DELETE, and ``contacts`` gets a DELETEALL first when
its count changes. The markers are built as CDR bytes, the polygon with a message factory.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional, Sequence, Tuple

from balance_monitor.core.contact import Contact
from balance_monitor.core.polygon import EquilibriumPolygon
from msg_conversions.cdr import CdrWriter
from msg_conversions.common import header, Stamp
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


class _Marker(NamedTuple):
    """One visualization_msgs/Marker, by the fields this package sets."""

    ns: str
    marker_id: int
    shape: int
    action: int = _ADD
    points: np.ndarray = np.zeros((0, 3))   # k x 3 [m]
    centre: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: Tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)


def _encoded_marker_tail() -> bytes:
    """Return a Marker's fields after ``points``, all empty (colours, texture, text, mesh)."""
    writer = CdrWriter()
    writer.uint32(0)   # colors
    writer.string('')   # texture_resource
    writer.header(Stamp(0, 0), '')   # texture: header, format, data
    writer.string('')
    writer.uint8_sequence(b'')
    writer.uint32(0)   # uv_coordinates
    writer.string('')   # text
    writer.string('')   # mesh_resource
    writer.string('')   # mesh_file: filename, data
    writer.uint8_sequence(b'')
    writer.uint8(False)   # mesh_use_embedded_materials
    return writer.body()


# The same bytes in every marker (no field in it is wider than 4 bytes: it encodes the same
# wherever it starts on a 4-byte boundary).
_MARKER_TAIL = _encoded_marker_tail()
_LIFETIME_SEC = int(LIFETIME_S)
_LIFETIME_NANOSEC = int(round((LIFETIME_S - _LIFETIME_SEC) * 1e9))
_CIRCLE_ANGLES = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_SEGMENTS, endpoint=False)
_UNIT_CIRCLE = np.column_stack([np.cos(_CIRCLE_ANGLES), np.sin(_CIRCLE_ANGLES)])


def _at_height(points_xy: np.ndarray, height_m: float) -> np.ndarray:
    return np.column_stack([points_xy, np.full(len(points_xy), height_m)])


class MarkerBuilder:
    """
    Builds the serialized MarkerArray, remembering the contact count for DELETEALL on a change.

    Built as CDR bytes (see :class:`msg_conversions.cdr.CdrWriter`), like the per-frame topics:
    ~0.1 ms for three contacts, where a message factory and rosbags' serializer took ~0.5 ms.

    :param frame_id: the world frame.
    """

    def __init__(self, frame_id: str):
        """Start with no contacts drawn."""
        self.frame_id = frame_id
        self._contact_count: Optional[int] = None

    def build(self, stamp: Stamp, scene: MarkerScene) -> bytes:
        """Return the serialized visualization_msgs/MarkerArray of a scene."""
        height = plane_height_m(scene.contacts)
        markers = []
        if self._contact_count != len(scene.contacts):
            markers.append(_Marker('contacts', 0, _LINE_STRIP, action=_DELETEALL))
            self._contact_count = len(scene.contacts)
        polygon = scene.polygon
        vertices = np.zeros((0, 2)) if polygon is None else polygon.vertices_m
        markers.append(self._line('region', 0, _at_height(vertices, height), REGION_RGBA))
        circle = np.zeros((0, 2))
        if scene.target_m is not None and scene.com_radius_m > 0.0:
            circle = np.asarray(scene.target_m[:2]) + scene.com_radius_m * _UNIT_CIRCLE
        markers.append(self._line('chebyshev_circle', 0, _at_height(circle, height),
                                  CIRCLE_RGBA))
        for index, contact in enumerate(scene.contacts):
            if contact.is_point:
                markers.append(self._sphere('contacts', index, contact.position_m,
                                            _POINT_CONTACT_DIAMETER_M, CONTACT_RGBA))
            else:
                markers.append(self._line('contacts', index, contact.corners_m(),
                                          CONTACT_RGBA))
        for index, (com, rgba) in enumerate(((scene.target_m, TARGET_RGBA),
                                             (scene.commanded_m, COMMANDED_RGBA),
                                             (scene.com_m, MEASURED_RGBA))):
            centre = None if com is None else (com[0], com[1], height)
            markers.append(self._sphere('com', index, centre, _COM_DIAMETER_M, rgba))
        writer = CdrWriter()
        writer.uint32(len(markers))
        for marker in markers:
            self._write(writer, stamp, marker)
        return writer.getvalue()

    def _write(self, writer: CdrWriter, stamp: Stamp, marker: _Marker) -> None:
        writer.header(stamp, self.frame_id)
        writer.string(marker.ns)
        writer.int32s((marker.marker_id, marker.shape, marker.action))
        writer.float64s((*marker.centre, 0.0, 0.0, 0.0, 1.0))   # pose
        writer.float64s(marker.scale)
        writer.float32s(marker.rgba)
        writer.int32s((_LIFETIME_SEC,))
        writer.uint32(_LIFETIME_NANOSEC)
        writer.uint8(False)   # frame_locked
        writer.uint32(len(marker.points))
        writer.float64_array(marker.points)
        writer.raw(_MARKER_TAIL)

    def _line(self, ns: str, marker_id: int, vertices: np.ndarray, rgba) -> _Marker:
        """Return a closed LINE_STRIP through k x 3 vertices (a sphere for one, else DELETE)."""
        finite = bool(np.isfinite(vertices).all())
        if len(vertices) < 2 or not finite:
            if len(vertices) == 1 and finite:
                return self._sphere(ns, marker_id, vertices[0], _LINE_WIDTH_M * 2, rgba)
            return _Marker(ns, marker_id, _LINE_STRIP, action=_DELETE)
        if len(vertices) > 2:
            vertices = np.vstack([vertices, vertices[:1]])   # closed
        return _Marker(ns, marker_id, _LINE_STRIP, points=vertices,
                       scale=(_LINE_WIDTH_M, 0.0, 0.0), rgba=rgba)

    def _sphere(self, ns: str, marker_id: int, centre, diameter_m: float, rgba) -> _Marker:
        if centre is None or not np.isfinite(centre).all():
            return _Marker(ns, marker_id, _SPHERE, action=_DELETE)
        return _Marker(ns, marker_id, _SPHERE, centre=tuple(float(value) for value in centre),
                       scale=(diameter_m,) * 3, rgba=rgba)
