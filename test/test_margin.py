# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Signed distances on polygons whose distances are known in closed form."""

import warnings

from balance_monitor.core.margin import margin, signed_distance_m
from balance_monitor.core.polygon import EquilibriumPolygon
import numpy as np
import pytest

SQUARE = EquilibriumPolygon(
    'feasible', np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]]), precision_m=0.0)


@pytest.mark.parametrize('point, expected', [
    ((0.0, 0.0), 1.0), ((0.5, 0.0), 0.5), ((0.9, 0.8), 0.1), ((1.0, 0.3), 0.0),
    ((2.0, 0.0), -1.0), ((2.0, 2.0), -np.sqrt(2.0)), ((0.0, -4.0), -3.0),
])
def test_square(point, expected):
    assert signed_distance_m(SQUARE, point) == pytest.approx(expected)


def test_segment_and_point_have_no_inside():
    segment = EquilibriumPolygon('feasible', np.array([[0.0, 0.0], [2.0, 0.0]]))
    assert signed_distance_m(segment, (1.0, 0.0)) == pytest.approx(0.0)
    assert signed_distance_m(segment, (1.0, 0.5)) == pytest.approx(-0.5)
    assert signed_distance_m(segment, (3.0, 0.0)) == pytest.approx(-1.0)
    point = EquilibriumPolygon('feasible', np.array([[1.0, 1.0]]))
    assert signed_distance_m(point, (1.0, 2.0)) == pytest.approx(-1.0)


ONE_POINT = EquilibriumPolygon('feasible', np.array([[1.0, 1.0]]))


@pytest.mark.parametrize('polygon', [SQUARE, ONE_POINT], ids=['square', 'point'])
def test_a_com_1e200_m_away_is_that_far_outside_not_infinitely(polygon):
    # Its offsets' squares overflow: the margin came out -inf.
    assert signed_distance_m(polygon, (3e200, 4e200)) == pytest.approx(-5e200)


def test_a_com_1e306_m_from_a_millimetre_segment_is_measured_without_overflow():
    # Its projection onto the segment overflowed (1e303 m^2 / 1e-6 m^2) before being clipped.
    segment = EquilibriumPolygon('feasible', np.array([[0.0, 0.0], [1e-3, 0.0]]))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        assert signed_distance_m(segment, (1e306, 0.0)) == pytest.approx(-1e306)
        assert signed_distance_m(segment, (-1e306, 1e306)) == pytest.approx(-np.sqrt(2) * 1e306)


def test_empty_region_has_no_margin():
    empty = EquilibriumPolygon('infeasible')
    result = margin(empty, (0.0, 0.0), (0.0, 0.0), 0.1)
    assert result.distance_m is None and result.circle_inside is None


def test_circle_inside_and_conservativeness():
    inside = margin(SQUARE, (0.5, 0.0), (0.0, 0.0), 0.5)
    assert inside.distance_m == pytest.approx(0.5)
    assert inside.circle_inside and inside.conservativeness == pytest.approx(0.5)
    crossing = margin(SQUARE, (0.0, 0.0), (0.8, 0.0), 0.5)
    assert not crossing.circle_inside and crossing.conservativeness == pytest.approx(2.5)


def test_unbounded_region_makes_no_circle_claim():
    clipped = EquilibriumPolygon('unbounded', SQUARE.vertices_m * 10.0)
    result = margin(clipped, (0.0, 0.0), (0.0, 0.0), 100.0)
    assert result.distance_m == pytest.approx(10.0)
    assert result.circle_inside is None and result.conservativeness is None


def _brute_force_signed_distance(vertices: np.ndarray, point: np.ndarray) -> float:
    """Distance to the closest segment, signed by a winding test, one edge at a time."""
    distances, inside = [], True
    for start, end in zip(vertices, np.roll(vertices, -1, axis=0)):
        edge, offset = end - start, point - start
        t = min(1.0, max(0.0, float(offset @ edge) / float(edge @ edge)))
        distances.append(float(np.linalg.norm(offset - t * edge)))
        inside &= edge[0] * offset[1] - edge[1] * offset[0] >= 0.0
    return min(distances) if inside else -min(distances)


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull (monotone chain), collinear points dropped."""
    ordered = sorted(map(tuple, points))

    def turns_left(a, b, c) -> bool:
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0.0

    def half(sequence):
        chain = []
        for candidate in sequence:
            while len(chain) >= 2 and not turns_left(chain[-2], chain[-1], candidate):
                chain.pop()
            chain.append(candidate)
        return chain[:-1]

    return np.array(half(ordered) + half(ordered[::-1]))


def test_random_convex_polygons_against_segment_distances():
    rng = np.random.default_rng(11)
    for _ in range(200):
        hull = _convex_hull(rng.normal(size=(rng.integers(3, 30), 2)) * rng.uniform(0.05, 1.0))
        polygon = EquilibriumPolygon('feasible', hull)
        for point in rng.normal(size=(20, 2)) * 0.6:
            assert signed_distance_m(polygon, point) == pytest.approx(
                _brute_force_signed_distance(hull, point), abs=1e-12)
