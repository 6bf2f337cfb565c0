# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Balance margins: signed distances of a horizontal CoM to the equilibrium polygon.

The margin is the seed paper's sigma: positive inside (distance to the nearest edge), negative
outside (minus the distance to the polygon). A point or a segment has no inside: the margin is
minus the distance to it, zero on it.
"""

from dataclasses import dataclass
import math
from typing import Optional

from balance_monitor.core.polygon import EquilibriumPolygon
from balance_monitor.core.status import Status
import numpy as np

# A margin under this is thin: a small push or model error would take the CoM out [m].
DEFAULT_THIN_MARGIN_M = 0.02
_AREA_EPSILON_M2 = 1e-12
_INSIDE_TOLERANCE_M = 1e-9


def _boundary_distance(vertices: np.ndarray, edges: np.ndarray, point: np.ndarray) -> float:
    offsets = point - vertices
    length_sq = np.einsum('ij,ij->i', edges, edges)
    # The projection's parameter along each edge, clipped to [0, 1] before dividing: a CoM
    # 1e306 m from an edge 1e-3 m long would overflow the quotient.
    along = np.clip(np.einsum('ij,ij->i', offsets, edges), 0.0, length_sq)
    nearest = offsets - (along / np.where(length_sq > 0.0, length_sq, 1.0))[:, None] * edges
    # hypot: squares overflow for a CoM 1e154 m away, and the margin came out -inf.
    return float(np.min(np.hypot(nearest[:, 0], nearest[:, 1])))


def signed_distance_m(polygon: EquilibriumPolygon, point_xy) -> Optional[float]:
    """
    Return the signed distance of a horizontal CoM to the polygon [m], positive inside.

    :param polygon: the equilibrium polygon.
    :param point_xy: the CoM's x and y in the world frame [m].
    :return: the margin, or None when the region is empty.
    """
    if polygon.is_empty:
        return None
    point = np.asarray(point_xy, dtype=float)[:2]
    vertices = polygon.vertices_m
    if len(vertices) == 1:
        return -math.hypot(*(point - vertices[0]).tolist())
    if len(vertices) >= 3 and polygon.area_m2 > _AREA_EPSILON_M2:
        # The region is convex: inside it, the distance to the boundary is the smallest
        # distance to an edge's line (the ball of that radius lies in every edge's half-plane
        # and touches the nearest line on the boundary).
        nearest_line = min((polygon.inward_normals @ point - polygon.line_offsets_m).tolist())
        if nearest_line >= 0.0:
            return nearest_line
    return -_boundary_distance(vertices, polygon.edges_m, point)


@dataclass(frozen=True)
class Margin:
    """
    Margins of a CoM and of the Chebyshev circle.

    :ivar com_m: the CoM whose margin is given, x y [m].
    :ivar distance_m: signed distance of ``com_m`` to the polygon [m] (None when empty).
    :ivar target_distance_m: signed distance of the CoM target (None when empty or no target).
    :ivar circle_inside: whether the r_com circle around the target lies inside the polygon
        (None when empty or unbounded: a clipped region's box edges are not real edges).
    :ivar conservativeness: ``r_com / target margin`` (1 = the circle touches an edge; None when
        the target margin is not positive, or the region is unbounded).
    """

    com_m: np.ndarray
    distance_m: Optional[float]
    target_distance_m: Optional[float]
    circle_inside: Optional[bool]
    conservativeness: Optional[float]


def margin(polygon: EquilibriumPolygon, com_xy, target_xy=None,
           com_radius_m: float = 0.0) -> Margin:
    """
    Return the margins of a CoM and of the Chebyshev circle around a target.

    The circle is inside when the target's margin is at least r_com, to within the polygon's
    precision (the polygon is an inner approximation, so a circle that touches an edge of the
    true region may cross the computed one by that much).

    :param polygon: the equilibrium polygon.
    :param com_xy: the CoM [m].
    :param target_xy: the Chebyshev CoM target [m], or None.
    :param com_radius_m: the proven CoM radius r_com around the target [m].
    """
    com = np.asarray(com_xy, dtype=float)[:2]
    distance = signed_distance_m(polygon, com)
    target_distance = circle_inside = conservativeness = None
    if target_xy is not None:
        target_distance = signed_distance_m(polygon, target_xy)
    if target_distance is not None and polygon.status != Status.UNBOUNDED:
        circle_inside = target_distance >= com_radius_m - polygon.precision_m - \
            _INSIDE_TOLERANCE_M
        if target_distance > 0.0:
            conservativeness = com_radius_m / target_distance
    return Margin(com, distance, target_distance, circle_inside, conservativeness)
