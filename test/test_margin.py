# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Signed distances on polygons whose distances are known in closed form."""

from balance_monitor.margin import margin, signed_distance_m
from balance_monitor.polygon import EquilibriumPolygon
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
