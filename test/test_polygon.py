# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The equilibrium polygon against independent feasibility LPs and known shapes."""

import math

from balance_monitor.core import qp_backends
from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.contact import centroid_m, Contact
from balance_monitor.core.margin import margin, signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.core.status import Status
from balance_monitor.tools.bench import scene
from helpers import count_highs, quaternion, random_contact_set
import numpy as np
from oracle import is_balanced, optimal_radius_n, turns_left_at_every_vertex
import pytest
from scipy.spatial import ConvexHull

GRAVITY = 9.81


def _flat(name, x, y, half_length=0.1, half_width=0.05, force=1500.0):
    return Contact(name, (x, y, 0.0), (0, 0, 0, 1), 0.7, half_length, half_width, force)


def test_single_flat_foot_region_is_its_rectangle():
    polygon = PolygonComputer().compute([_flat('foot', 0.2, 0.1)], 90.0, GRAVITY)
    assert polygon.status == 'feasible'
    assert polygon.area_m2 == pytest.approx(0.2 * 0.1, rel=1e-6)
    expected = {(0.3, 0.15), (0.1, 0.15), (0.1, 0.05), (0.3, 0.05)}
    got = {tuple(np.round(v, 6)) for v in polygon.vertices_m}
    assert got == expected


def test_two_flat_feet_region_is_their_convex_hull():
    feet = [_flat('l', 0.0, 0.1), _flat('r', 0.1, -0.1)]
    polygon = PolygonComputer().compute(feet, 90.0, GRAVITY)
    corners = np.vstack([foot.corners_m()[:, :2] for foot in feet])
    hull = ConvexHull(corners)
    assert polygon.area_m2 == pytest.approx(hull.volume, rel=1e-6)
    for corner in corners[hull.vertices]:  # the hull's corners are the polygon's
        assert np.min(np.linalg.norm(polygon.vertices_m - corner, axis=1)) <= 1e-6
    centred = polygon.vertices_m - polygon.vertices_m.mean(0)
    angles = np.unwrap(np.arctan2(centred[:, 1], centred[:, 0]))
    assert np.all(np.diff(angles) > 0)  # counter-clockwise


def _check_against_oracle(contacts, mass, polygon, rng, samples=40):
    low, high = polygon.vertices_m.min(0) - 0.1, polygon.vertices_m.max(0) + 0.1
    decided = 0
    for _ in range(samples):
        point = rng.uniform(low, high)
        distance = signed_distance_m(polygon, point)
        if abs(distance) <= 2.0 * polygon.precision_m + 1e-6:
            continue
        assert is_balanced(contacts, mass, GRAVITY, point) == (distance > 0.0), point
        decided += 1
    return decided


@pytest.mark.slow
def test_random_sets_polygon_matches_independent_feasibility():
    rng = np.random.default_rng(3)
    computer = PolygonComputer()
    checked = 0
    for _ in range(80):
        contacts = random_contact_set(rng, point_probability=0.2)
        mass = float(rng.uniform(30.0, 100.0))
        polygon = computer.compute(contacts, mass, GRAVITY)
        if polygon.status != 'feasible' or polygon.area_m2 < 1e-4:
            continue
        assert polygon.precision_m <= 1e-3
        checked += _check_against_oracle(contacts, mass, polygon, rng) > 0
    assert checked >= 25


def test_scenarios_polygon_and_chebyshev_circle(scenario):
    polygon = PolygonComputer().compute(scenario.contacts, scenario.mass_kg,
                                        scenario.gravity_mps2)
    if scenario.name.startswith('infeasible'):
        assert polygon.status == 'infeasible' and polygon.is_empty
        return
    if scenario.name.startswith('squeeze'):
        assert polygon.status == 'unbounded'
        assert polygon.area_m2 == pytest.approx(400.0, rel=1e-6)  # the +/-10 m clip square
        return
    rng = np.random.default_rng(5)
    assert _check_against_oracle(scenario.contacts, scenario.mass_kg, polygon, rng, 60) > 20
    result = ChebyshevSolver().solve(scenario.contacts, scenario.mass_kg,
                                     scenario.gravity_mps2, (0.0, 0.0))
    margins = margin(polygon, result.com_target_m, result.com_target_m, result.r_com_m)
    assert margins.circle_inside  # the seed paper's claim
    assert 0.0 < margins.conservativeness <= 1.0 + polygon.precision_m / result.r_com_m


def test_an_ill_conditioned_set_still_gives_a_convex_polygon():
    """
    Friction 0.01 and 0.1 mm wide rectangles: the support LPs are inexact to ~1 um.

    A case found by fuzzing, for the pinned DAQP (constraints.txt); the hull makes any
    polygon convex, so the checks below hold for any solver.
    """
    contacts = [
        Contact('wall', (0.3598205110779229, -0.914472677376361, 1.0),
                (0.7071067811865475, 0.0, 0.0, 0.7071067811865476), 1.0, 0.0, 0.0, 1000.0),
        Contact('ceiling', (0.3172678553890307, 0.33162271086132755, 2.1189676245381577),
                (-0.33919919705009016, -0.32293480863040513, 0.8775707799354471,
                 0.10259892932632873), 0.01, 0.5, 0.0001, 100000.0),
        Contact('slope', (0.12385661272597781, 0.05780482933290432, 0.0029180286279385406),
                (-0.19221429635114753, -0.03968220219852286, -0.14365948374409188,
                 0.9699695561394129), 0.1, 0.0001, 0.05, math.inf),
        Contact('rail', (0.9525064978035054, 0.15338904478179627, 1.0),
                (0.7071067811865475, 0.0, 0.0, 0.7071067811865476), 0.01, 0.1, 0.0001, 1000.0),
        Contact('board', (0.07645659075312305, -0.27456983653019146, 0.013358914391932661),
                (-0.1289563890227491, -0.024406694295833566, -0.2076759207038256,
                 0.9693530187519827), 0.5, 0.5, 0.3, 50.0),
    ]
    polygon = PolygonComputer().compute(contacts, 90.0, GRAVITY)
    assert polygon.status == 'feasible'
    # Every turn is to the left: a micrometre back-step among the support points made one
    # edge face outwards, and every CoM inside read as outside (-0.44 m for this target).
    assert turns_left_at_every_vertex(polygon.vertices_m)
    target = ChebyshevSolver().solve(contacts, 90.0, GRAVITY, (0.18754098, 0.00894046))
    assert is_balanced(contacts, 90.0, GRAVITY, target.com_target_m[:2])
    assert signed_distance_m(polygon, target.com_target_m) > 0.4
    assert _check_against_oracle(contacts, 90.0, polygon, np.random.default_rng(2)) > 20


def test_a_set_the_pinned_daqp_cycled_on_is_empty():
    """
    500 kg on four sloped feet whose force ceilings (1650 N) cannot hold it: empty region.

    A case found by fuzzing: the pinned DAQP (constraints.txt) cycles on the first support LP
    (exitflag -2), which made the region a solver failure; HiGHS, redoing it, finds it empty.
    The fallback itself is tested below with a solver made to fail.
    """
    contacts = [
        Contact('c0', (0.25244862937079726, 0.03710081425714562, 0.18623936990357892),
                (-0.1267913601497667, -0.24845440179065034, 0.1497410109334434,
                 0.9485631190737139), 1.0, 0.01, 0.01, 50.0),
        Contact('c1', (-0.29616185111759247, -0.21391389648933146, 0.0023411548116957976),
                (-0.0003479134351195412, -0.09481062249052873, 0.028834066292625336,
                 0.995077595688011), 0.01, 0.01, 0.3, 1000.0),
        Contact('c2', (0.04060714518830111, -0.2810671258148026, 0.0121249461720054),
                (-6.324831998750358e-05, -0.07305096306156432, -0.016648993360766147,
                 0.9971892316985284), 2.0, 0.1, 0.0001, 300.0),
        Contact('c3', (-0.23818495670461548, -0.19991199897170658, 0.008145551518341069),
                (0.030518358305592144, -0.09351263316310146, 0.06115699488127751,
                 0.9932692682361245), 2.0, 0.01, 0.0001, 300.0),
    ]
    assert optimal_radius_n(contacts, 500.0, GRAVITY) < 0.0   # the oracle: nothing balances
    polygon = PolygonComputer().compute(contacts, 500.0, GRAVITY)
    assert polygon.status == 'infeasible'
    assert polygon.is_empty
    assert polygon.message.startswith('no CoM position is balanced: the region is empty')
    assert PolygonComputer('highs').compute(contacts, 500.0, GRAVITY).message == \
        'no CoM position is balanced: the region is empty'


def test_a_set_that_balances_at_one_point_is_that_point_not_an_empty_region():
    """
    1 kg on three point contacts that balance it with the CoM above one of them only.

    A case found by fuzzing: the pinned DAQP called the region empty, while the Chebyshev
    solver found that point (r = 0); HiGHS, the fallback, finds it (the fallback on an empty
    region is tested below with a solver made to find none).
    """
    contacts = [
        Contact('slope', (0.8370440088462914, -2.37404431065639, -0.3273929558274522),
                (-0.19622840790418564, 0.06977589664021154, 0.0008756131859228657,
                 0.9780720676315175), 0.5, 0.0, 0.0, math.inf),
        Contact('ice', (1.0546160426990294, -2.1345829042929267, 0.0065268280643303485),
                (-0.008066859865716133, -0.009836717683591222, 0.016771157573515747,
                 0.99977842196697), 0.01, 0.0, 0.0, 50.0),
        Contact('wall', (1.3882075897313608, -2.919669527579922, 1.0),
                (0.0, 0.7071067811865475, 0.0, 0.7071067811865476), 0.5, 0.0001, 0.0001, 300.0),
    ]
    polygon = PolygonComputer().compute(contacts, 1.0, GRAVITY)
    assert polygon.status == 'feasible'
    (point,) = polygon.vertices_m
    assert is_balanced(contacts, 1.0, GRAVITY, point)
    for step in ((1e-3, 0.0), (0.0, 1e-3), (-1e-3, 0.0), (0.0, -1e-3)):
        assert not is_balanced(contacts, 1.0, GRAVITY, point + step)
    target = ChebyshevSolver().solve(contacts, 1.0, GRAVITY, (1.0, -2.4))
    assert target.radius_n == 0.0
    assert np.linalg.norm(target.com_target_m[:2] - point) < 1e-6


def test_two_point_contacts_give_a_segment():
    contacts = [Contact(n, (x, y, 0.0), (0, 0, 0, 1), 0.6, 0.0, 0.0, 1000.0)
                for n, x, y in (('a', 0.3, 0.2), ('b', -0.3, -0.2))]
    polygon = PolygonComputer().compute(contacts, 50.0, GRAVITY)
    assert polygon.status == 'feasible' and len(polygon.vertices_m) == 2
    assert polygon.area_m2 == 0.0
    ends = {tuple(np.round(v, 6)) for v in polygon.vertices_m}
    assert ends == {(0.3, 0.2), (-0.3, -0.2)}
    assert signed_distance_m(polygon, (0.0, 0.0)) == pytest.approx(0.0, abs=1e-6)
    assert signed_distance_m(polygon, (0.0, 0.1)) < -0.05


def test_one_point_contact_gives_a_point():
    contact = Contact('a', (0.3, 0.2, 0.0), (0, 0, 0, 1), 0.6, 0.0, 0.0, 1000.0)
    polygon = PolygonComputer().compute([contact], 50.0, GRAVITY)
    assert len(polygon.vertices_m) == 1
    np.testing.assert_allclose(polygon.vertices_m[0], [0.3, 0.2], atol=1e-6)


def test_no_contact_gives_an_empty_region():
    polygon = PolygonComputer().compute([], 90.0, GRAVITY)
    assert polygon.status == 'infeasible' and polygon.is_empty
    assert 'contact set is empty' in polygon.message
    assert signed_distance_m(polygon, (0.0, 0.0)) is None


def test_the_contacts_centroid_is_their_mean_and_does_not_overflow():
    np.testing.assert_allclose(centroid_m([_flat('l', 0.2, 0.1), _flat('r', 0.0, -0.3)]),
                               [0.1, -0.1, 0.0])
    # A plain mean sums first: 2 x 1.7e308 is inf, and the polygon's vertices were NaN.
    far = [_flat('l', 1.7e308, 0.1), _flat('r', 1.7e308, -0.1)]
    assert centroid_m(far).tolist() == [1.7e308, 0.0, 0.0]
    assert np.isfinite(PolygonComputer().compute(far, 90.0, GRAVITY).vertices_m).all()


def test_force_ceilings_shrink_the_region():
    """With a low ceiling each foot must carry at least m g - f_max: the region shrinks."""
    generous = PolygonComputer().compute([_flat('l', 0, 0.1), _flat('r', 0, -0.1)], 90.0,
                                         GRAVITY)
    tight = PolygonComputer().compute([_flat('l', 0, 0.1, force=600.0),
                                       _flat('r', 0, -0.1, force=600.0)], 90.0, GRAVITY)
    assert tight.area_m2 < generous.area_m2 * 0.9
    # The CoM above one foot would need 883 N on it.
    assert signed_distance_m(tight, (0.0, 0.1)) < 0.0 < signed_distance_m(generous, (0.0, 0.1))


def test_unbounded_squeeze_is_reported_and_clipped():
    walls = [Contact('a', (0.0, 0.4, 1.0), quaternion([1, 0, 0], math.pi / 2), 0.8, 0.05, 0.05),
             Contact('b', (0.0, -0.4, 1.0), quaternion([1, 0, 0], -math.pi / 2), 0.8, 0.05,
                     0.05)]
    polygon = PolygonComputer(clip_half_size_m=3.0).compute(walls, 60.0, GRAVITY)
    assert polygon.status == 'unbounded' and 'unbounded' in polygon.message
    assert polygon.area_m2 == pytest.approx(36.0, rel=1e-6)


def test_precision_is_honoured():
    contacts = scene(3)  # feet on flat ground and a slope, a hand on a wall
    vertex_counts = []
    for precision in (1e-2, 1e-3, 1e-4):
        polygon = PolygonComputer(precision_m=precision).compute(contacts, 90.0, GRAVITY)
        assert polygon.status == 'feasible' and polygon.precision_m <= precision
        vertex_counts.append(len(polygon.vertices_m))
    assert vertex_counts[0] < vertex_counts[2]  # finer precision, more vertices


def test_invalid_precision_is_rejected():
    with pytest.raises(ValueError, match='precision'):
        PolygonComputer(precision_m=0.0)


def _make_daqp_return(monkeypatch, status):
    """Make every DAQP solve return a status without a solution."""
    def solve(backend, problem, changed=qp_backends.EVERYTHING):
        return qp_backends.QpSolution(status, np.full(problem.matrix.shape[1], np.nan), 0, 0.0,
                                      f'daqp made to return {status}')
    monkeypatch.setattr(qp_backends.DaqpBackend, 'solve', solve)


def _assert_same_region(polygon, other, within_m):
    for vertex in polygon.vertices_m:
        assert abs(signed_distance_m(other, vertex)) <= within_m
    for vertex in other.vertices_m:
        assert abs(signed_distance_m(polygon, vertex)) <= within_m


@pytest.mark.parametrize('how', ['status', 'setup'])
def test_a_failing_solver_is_redone_by_highs_with_the_same_region(monkeypatch, how):
    contacts = scene(3)
    normal = PolygonComputer('daqp').compute(contacts, 90.0, GRAVITY)
    exact = PolygonComputer('highs').compute(contacts, 90.0, GRAVITY)
    assert normal.status == exact.status == 'feasible' and normal.message == ''
    if how == 'status':
        _make_daqp_return(monkeypatch, Status.FAILED)
        detail = 'daqp made to return failed'
    else:
        def setup(backend, problem):
            raise qp_backends.SetupFailure('daqp made to fail')
        monkeypatch.setattr(qp_backends.DaqpBackend, '_setup', setup)
        detail = 'daqp made to fail'
    polygon = PolygonComputer('daqp').compute(contacts, 90.0, GRAVITY)
    assert polygon.status == 'feasible'
    assert polygon.message == f'computed with highs: daqp failed (LP failed ({detail}))'
    np.testing.assert_allclose(polygon.vertices_m, exact.vertices_m, atol=1e-12)
    assert polygon.linear_programs == exact.linear_programs + 1   # the failed one too
    _assert_same_region(polygon, normal, 2e-3)   # both within 1 mm of the region


def test_a_region_the_solver_finds_empty_is_searched_again_by_highs(monkeypatch):
    contacts = scene(2)
    exact = PolygonComputer('highs').compute(contacts, 90.0, GRAVITY)
    _make_daqp_return(monkeypatch, Status.INFEASIBLE)
    polygon = PolygonComputer('daqp').compute(contacts, 90.0, GRAVITY)
    assert polygon.status == 'feasible' and polygon.message == \
        'computed with highs: daqp found it empty'
    np.testing.assert_allclose(polygon.vertices_m, exact.vertices_m, atol=1e-12)


def test_the_fallback_backend_is_made_once_over_many_fallbacks(monkeypatch):
    rng = np.random.default_rng(4)
    frames = [scene(count, rng) for count in [4, 4, 2, 3, 1, 4, 2, 3] * 2]
    # Cold, as before: what a new HiGHS computer gives on each frame.
    expected = [PolygonComputer('highs').compute(contacts, 90.0, GRAVITY) for contacts in frames]
    backends, instances = count_highs(monkeypatch)
    _make_daqp_return(monkeypatch, Status.FAILED)
    computer = PolygonComputer('daqp')
    assert (backends, instances) == ([], [])   # none before a fallback
    for contacts, cold in zip(frames, expected):
        polygon = computer.compute(contacts, 90.0, GRAVITY)
        assert polygon.status == cold.status and 'computed with highs' in polygon.message
        np.testing.assert_allclose(polygon.vertices_m, cold.vertices_m, atol=1e-12)
    assert (len(backends), len(instances)) == (1, 1)
