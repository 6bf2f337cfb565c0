# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The Chebyshev centre: certified radius, proven r_com, unique target, conditioning."""

import math
import re

from balance_monitor.core import chebyshev, qp_backends
from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.com_radius import (LEAST_NORM_REDISTRIBUTION, NO_BOUND,
                                             SURFACE_MOMENT_SHARE)
from balance_monitor.core.contact import Contact
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from balance_monitor.core.qp_backends import SOLVER_NAMES
from balance_monitor.tools.bench import scene
from helpers import (count_highs, make_daqp_fail, quaternion, RADIUS_STAGE_CYCLES_500_KG,
                     random_contact_set)
import numpy as np
from oracle import is_balanced, optimal_radius_n, radius_at_com_n
import pytest

MASS_KG, GRAVITY = 90.0, 9.81


def flat_foot(name, x, y, half_length=0.1, half_width=0.05):
    return Contact(name, (x, y, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, half_length, half_width, 1500.0)


def point_foot(name, x, y):
    return Contact(name, (x, y, 0.0), (0.0, 0.0, 0.0, 1.0), 0.6, 0.0, 0.0, 1000.0)


def circle_points(centre, radius, count=24):
    angles = np.linspace(0.0, 2.0 * math.pi, count, endpoint=False)
    return [centre[:2] + radius * np.array([math.cos(a), math.sin(a)]) for a in angles]


def assert_circle_balanced(contacts, mass_kg, gravity, result):
    # A hair inside the circle: the guarantee is for the closed disc, the LP has a tolerance.
    for point in circle_points(result.com_target_m, result.r_com_m * (1.0 - 1e-6)):
        assert is_balanced(contacts, mass_kg, gravity, point), (point, result.r_com_m)


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_scenarios_radius_certified_and_circle_balanced(scenario, solver):
    result = ChebyshevSolver(solver).solve(scenario.contacts, scenario.mass_kg,
                                           scenario.gravity_mps2, (0.0, 0.0, 0.9))
    if scenario.name.startswith('infeasible'):
        assert result.status == 'infeasible'
        assert result.radius_n == 0.0 and result.r_com_m == 0.0
        return
    assert result.ok, result.message
    if result.status == 'feasible':
        truth = optimal_radius_n(scenario.contacts, scenario.mass_kg, scenario.gravity_mps2)
        assert result.radius_n <= truth * (1.0 + 1e-9)
        if solver != 'osqp':  # the exact solvers reach the optimum to 0.1 %
            assert result.radius_n >= truth * (1.0 - 1e-3)
    assert_circle_balanced(scenario.contacts, scenario.mass_kg, scenario.gravity_mps2, result)


def test_scenario_expected_figures(scenario):
    """Regression figures of the bundled scenarios (checked once against the oracle)."""
    expected = {  # r [N], r_com [m], bound
        'double_support_flat': (22.045, 0.0499, SURFACE_MOMENT_SHARE),
        'single_support': (44.090, 0.0499, SURFACE_MOMENT_SHARE),
        'hand_on_wall': (11.738, 0.0414, LEAST_NORM_REDISTRIBUTION),
        'slope_and_board': (10.610, 0.0370, LEAST_NORM_REDISTRIBUTION),
        'point_contacts': (37.854, 0.0690, LEAST_NORM_REDISTRIBUTION),
        'infeasible_wall_only': (0.0, 0.0, NO_BOUND),
    }
    centroid = np.mean([c.position_m for c in scenario.contacts], axis=0)
    result = ChebyshevSolver().solve(scenario.contacts, scenario.mass_kg,
                                     scenario.gravity_mps2, centroid)
    if scenario.name == 'squeeze_between_walls':  # no ceiling: the radius reaches its cap
        assert result.status == 'unbounded' and 'cap' in result.message
        cap_n = 10.0 * scenario.mass_kg * scenario.gravity_mps2
        assert result.radius_n == pytest.approx(cap_n, rel=2e-4)
        return
    radius, com_radius, bound = expected[scenario.name]
    assert result.radius_n == pytest.approx(radius, abs=2e-3)
    assert result.r_com_m == pytest.approx(com_radius, abs=1e-4)
    assert result.com_radius.bound == bound


@pytest.mark.slow
def test_random_mixed_sets_r_com_is_a_guarantee():
    rng = np.random.default_rng(7)
    checked = bounds_seen = 0
    seen = set()
    solver = ChebyshevSolver()
    for _ in range(400):
        contacts = random_contact_set(rng)
        mass = float(rng.uniform(30.0, 100.0))
        result = solver.solve(contacts, mass, GRAVITY, rng.uniform(-0.2, 0.2, size=2))
        if result.status != 'feasible':
            continue
        checked += 1
        seen.add(result.com_radius.bound)
        if result.r_com_m > 0.0:
            bounds_seen += 1
            assert_circle_balanced(contacts, mass, GRAVITY, result)
    assert checked >= 150 and bounds_seen >= 100
    assert seen == {SURFACE_MOMENT_SHARE, LEAST_NORM_REDISTRIBUTION, NO_BOUND}


@pytest.mark.slow
def test_random_sets_radius_never_exceeds_the_optimum_for_any_solver():
    rng = np.random.default_rng(11)
    solvers = {name: ChebyshevSolver(name) for name in SOLVER_NAMES}
    compared = 0
    for _ in range(60):
        contacts = random_contact_set(rng)
        results = {name: s.solve(contacts, MASS_KG, GRAVITY, (0.0, 0.0)) for name, s in
                   solvers.items()}
        if results['daqp'].status != 'feasible':
            continue
        truth = optimal_radius_n(contacts, MASS_KG, GRAVITY)
        compared += 1
        for name, result in results.items():
            assert result.radius_n <= truth * (1.0 + 1e-9) + 1e-9, name
        assert results['daqp'].radius_n >= truth * (1.0 - 1e-3)
        assert results['highs'].radius_n >= truth * (1.0 - 1e-3)
    assert compared >= 20


def test_point_contacts_do_not_get_the_paper_radius():
    """Four point feet: l r / (m g) over-states the distance to the edge; ours does not."""
    contacts = [point_foot(f'p{i}', x, y) for i, (x, y) in
                enumerate([(0.3, 0.15), (0.3, -0.15), (-0.3, 0.15), (-0.3, -0.15)])]
    result = ChebyshevSolver().solve(contacts, 30.0, GRAVITY, (0.0, 0.0))
    polygon = PolygonComputer().compute(contacts, 30.0, GRAVITY)
    true_margin = signed_distance_m(polygon, result.com_target_m)
    paper_radius = len(contacts) * result.radius_n / (30.0 * GRAVITY)
    assert paper_radius > 2.0 * true_margin  # the naive formula is wrong here
    assert 0.0 < result.r_com_m <= true_margin
    assert result.com_radius.bound == LEAST_NORM_REDISTRIBUTION


def test_two_point_contacts_give_no_radius():
    contacts = [point_foot('a', 0.3, 0.2), point_foot('b', -0.3, -0.2)]
    result = ChebyshevSolver().solve(contacts, MASS_KG, GRAVITY, (0.0, 0.0))
    assert result.status == 'feasible' and result.radius_n > 0.0
    assert result.r_com_m == 0.0 and result.com_radius.bound == NO_BOUND
    naive = 2 * result.radius_n / (MASS_KG * GRAVITY)
    assert naive > 0.2  # what l r / (m g) would have claimed for a segment-shaped region


def test_target_is_the_near_optimal_com_closest_to_the_reference():
    """Double support: a whole region of CoMs reaches the optimal radius; pick the closest."""
    contacts = [flat_foot('left', 0.0, 0.1), flat_foot('right', 0.0, -0.1)]
    solver = ChebyshevSolver()
    optimum = optimal_radius_n(contacts, MASS_KG, GRAVITY)
    previous = None
    for y in np.linspace(-0.3, 0.3, 31):
        reference = np.array([0.12, y])
        result = solver.solve(contacts, MASS_KG, GRAVITY, reference)
        target = result.com_target_m[:2]
        assert radius_at_com_n(contacts, MASS_KG, GRAVITY, target) >= optimum * (1.0 - 1e-3)
        # One step of 2 mm towards the reference leaves the near-optimal set.
        step = (reference - target) / np.linalg.norm(reference - target)
        closer = target + 0.002 * step
        assert radius_at_com_n(contacts, MASS_KG, GRAVITY, closer) < optimum * (1.0 - 1e-4)
        if previous is not None:  # continuous: 20 mm reference steps, no larger target steps
            assert np.linalg.norm(target - previous) <= 0.0201
        previous = target


@pytest.mark.slow
def test_daqp_target_stage_converges_and_agrees_with_highs():
    """A stream of jittered scenes (warm starts): DAQP's closest CoM on every frame."""
    rng = np.random.default_rng(0)
    scenes = [scene(3, rng) for _ in range(300)]
    daqp_solver, highs_solver = ChebyshevSolver('daqp'), ChebyshevSolver('highs')
    reference = np.array([0.0, 0.0, 0.9])
    compared = 0
    for contacts in [scenes[0]] + scenes:
        first = daqp_solver.solve(contacts, 90.0, GRAVITY, reference)
        assert first.target_is_closest, first.message
        second = highs_solver.solve(contacts, 90.0, GRAVITY, reference)
        if second.target_is_closest:   # HiGHS's QP sometimes reports a solve error
            compared += 1
            assert np.linalg.norm(first.com_target_m - second.com_target_m) < 5e-5
    assert compared >= 250


@pytest.mark.parametrize('distance_m', [100.0, 1e4, 1e6])
def test_a_reference_far_from_the_contacts_only_picks_the_closest_end_of_the_optimal_set(
        distance_m):
    """
    A measured CoM far away (a wrong frame, a bad estimate) must not change what balances.

    Moments were summed about the reference, with the CoM bounded to 10 m around it: from
    100 m away, double support came out infeasible.
    """
    contacts = [flat_foot('left', 0.0, 0.1), flat_foot('right', 0.0, -0.1)]
    optimum_n = optimal_radius_n(contacts, MASS_KG, GRAVITY)
    for direction in ((1.0, 0.0), (-0.6, 0.8)):
        near = ChebyshevSolver().solve(contacts, MASS_KG, GRAVITY, np.multiply(direction, 0.3))
        far = ChebyshevSolver().solve(contacts, MASS_KG, GRAVITY,
                                      np.multiply(direction, distance_m))
        assert far.status == 'feasible' and far.target_is_closest, far.message
        # Stage 2 may give up radius_tolerance (1e-4) of r* to get closer; the certification
        # (its solution at DAQP's QP tolerance, made exact) a little more.
        assert optimum_n * (1.0 - 2e-4) <= far.radius_n <= optimum_n * (1.0 + 1e-9)
        # The near-optimal set is the segment y = 0, |x| < 0.049 m: its end towards the
        # reference (stage 2's regularisation moves it by a few um).
        np.testing.assert_allclose(far.com_target_m[:2], near.com_target_m[:2], atol=1e-5)
        assert abs(far.com_target_m[0]) == pytest.approx(0.049, abs=1e-3)


def test_highs_stops_at_its_iteration_limit_instead_of_running_for_minutes():
    """A fuzzed contact 85 000 km away, half as wide as 1e-300 m: HiGHS's QP never converged."""
    contacts = [
        flat_foot('left', -0.008829074096794787, 0.08500143773402735),
        Contact('far', (-8808007200.244549, -84984675457.42145, -75077.09942622398),
                (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 1e-300, 2000.0),
        Contact('tiny', (5.112516426590153e-301, 2.5006026943179618e-301, 1e-300),
                quaternion([0, 1, 0], -math.pi / 2), 0.5, 0.03, 0.03, 150.0),
    ]
    result = ChebyshevSolver('highs').solve(contacts, 90.0, GRAVITY, (0.0, 0.0, 0.9))
    assert 'highs Iteration limit reached' in result.message, result.message
    assert result.iterations <= 2 * qp_backends.HIGHS_ITERATION_LIMIT + 200


def test_reference_inside_the_optimal_set_is_its_own_target():
    contacts = [flat_foot('left', 0.0, 0.1), flat_foot('right', 0.0, -0.1)]
    # The near-optimal set is the segment y = 0, |x| < 0.049 m between the feet.
    result = ChebyshevSolver().solve(contacts, MASS_KG, GRAVITY, (0.03, 0.0))
    # Stage 2's regularisation (TARGET_REGULARISATION) shifts the target by 1.5 um here.
    np.testing.assert_allclose(result.com_target_m[:2], [0.03, 0.0], atol=2e-6)


@pytest.mark.parametrize('count', [1, 2, 3, 4])
def test_target_stage_never_falls_back_on_a_stream_of_random_references(count):
    """With a weight of 1e-6 instead, DAQP called 41 of 1600 such target QPs infeasible."""
    rng = np.random.default_rng(10 + count)
    solver = ChebyshevSolver()
    for _ in range(250):
        reference = (rng.uniform(-0.2, 0.3), rng.uniform(-0.2, 0.2), 0.9)
        result = solver.solve(scene(count, rng), MASS_KG, GRAVITY, reference)
        assert result.ok and result.target_is_closest, result.message


def test_repeated_solves_give_the_same_target():
    contacts = [flat_foot('left', 0.0, 0.1), flat_foot('right', 0.05, -0.1)]
    solver = ChebyshevSolver()
    first = solver.solve(contacts, MASS_KG, GRAVITY, (0.02, 0.01))
    for _ in range(5):
        again = solver.solve(contacts, MASS_KG, GRAVITY, (0.02, 0.01))
        np.testing.assert_allclose(again.com_target_m, first.com_target_m, atol=1e-7)


@pytest.mark.parametrize('solver', ['daqp', 'highs'])
def test_translating_the_scene_by_100_m_translates_the_answer(solver):
    offset = np.array([100.0, -100.0, 3.0])

    def board_scene(shift):
        return [
            Contact('left', tuple(np.array([0.0, 0.12, 0.0]) + shift), (0, 0, 0, 1), 0.7, 0.1,
                    0.05, 1500.0),
            Contact('right', tuple(np.array([0.25, -0.12, 0.07]) + shift),
                    quaternion([0, 1, 0], -0.26), 0.7, 0.1, 0.05, 1500.0),
            Contact('hand', tuple(np.array([0.65, 0.35, 1.0]) + shift),
                    quaternion([0, 1, 0], -0.78), 0.5, 0.05, 0.04, 300.0),
        ]

    near = ChebyshevSolver(solver).solve(board_scene(0.0), MASS_KG, GRAVITY, (0.2, 0.1))
    far = ChebyshevSolver(solver).solve(board_scene(offset), MASS_KG, GRAVITY,
                                        (100.2, -99.9))
    # Equal to within the stage-2 band (r may lose up to radius_tolerance = 1e-4).
    assert far.radius_n == pytest.approx(near.radius_n, rel=2e-4)
    assert far.r_com_m == pytest.approx(near.r_com_m, rel=2e-4)
    if near.target_is_closest and far.target_is_closest:
        np.testing.assert_allclose(far.com_target_m[:2] - offset[:2], near.com_target_m[:2],
                                   atol=1e-5)
    else:  # HiGHS's QP stage sometimes stops infeasible; the result must say so
        assert solver == 'highs' and 'target stage failed' in (near.message + far.message)
    near_polygon = PolygonComputer(solver).compute(board_scene(0.0), MASS_KG, GRAVITY)
    far_polygon = PolygonComputer(solver).compute(board_scene(offset), MASS_KG, GRAVITY)
    assert far_polygon.area_m2 == pytest.approx(near_polygon.area_m2, rel=1e-6)
    moved_back = far_polygon.vertices_m - offset[:2]
    assert len(moved_back) == len(near_polygon.vertices_m)
    # The same polygon, whichever vertex it starts at.
    start = int(np.argmin(np.linalg.norm(moved_back - near_polygon.vertices_m[0], axis=1)))
    np.testing.assert_allclose(np.roll(moved_back, -start, axis=0), near_polygon.vertices_m,
                               atol=1e-6)


def test_a_target_stage_solution_that_fails_certification_falls_back_to_stage_one():
    """
    Ill-conditioned (a 0.1 mm wide foot, 1 kg): DAQP's stage-2 optimum is 0.04 N off.

    A case found by fuzzing, for the pinned DAQP (constraints.txt); a more exact release may
    need another.
    """
    contacts = [
        Contact('strip', (0.12375647361459663, 0.2620802559602505, 0.01208010726501145),
                (0.1219753181557665, 0.014347983143470707, 0.12774250384524038,
                 0.9841737701503038), 0.5, 0.0001, 0.05, 100000.0),
        Contact('foot', (0.0932463943053059, 0.16807517366134989, -0.007704885547048218),
                (-0.25159379350571864, -0.02091901174695511, -0.12775808974592967,
                 0.9591354589010895), 1.0, 0.1, 0.01, 300.0),
        Contact('wall', (-0.9439885411685427, 0.682240421752129, 1.0),
                (0.0, -0.7071067811865475, 0.0, 0.7071067811865476), 0.5, 0.0, 0.0, 1000.0),
    ]
    result = ChebyshevSolver('daqp').solve(contacts, 1.0, GRAVITY,
                                           (0.2398850872616447, -0.056422110361288635))
    assert result.status == 'feasible' and not result.target_is_closest
    assert re.search(r'target stage failed \(violates the cones by [0-9.e-]+ N after '
                     r'correction\): the target is an optimal CoM', result.message)
    assert result.radius_n == pytest.approx(optimal_radius_n(contacts, 1.0, GRAVITY), rel=1e-3)
    assert is_balanced(contacts, 1.0, GRAVITY, result.com_target_m[:2])


# 500 kg on four contacts, nearly degenerate (r* = 0.1 mN): a case found by fuzzing, for the
# pinned DAQP (constraints.txt) at its default primal tolerance (1e-6).
NEARLY_DEGENERATE_500_KG = (
    [Contact('c0', (9.657881002826263, -20.223812878094797, 6.92040590522154),
             (0.8221249046698412, -0.4995840605990314, 0.23442876717410374,
              0.1398912457526128), 0.01, 0.0001, 0.0001, 50.0),
     Contact('c1', (9.782313973334366, -19.96641137713948, 5.002209299961977),
             (0.003924526997519048, -0.08850766780056546, -0.09045471671433877,
              0.9919520830425627), 2.0, 0.01, 0.05, 100000.0),
     Contact('c2', (9.799949905915492, -19.75067815765117, 4.989717556655413),
             (0.0039034510334900155, 0.063384855971011, 0.1526735599383482,
              0.9862342050442761), 2.0, 0.1, 0.0001, 50.0),
     Contact('c3', (9.894466529424495, -20.212189580103203, 7.462895658127541),
             (0.02327419553680696, 0.6071481380464926, 0.7906003024672014,
              0.07603033623206966), 1.0, 0.1, 0.05, 100000.0)],
    (9.816970919135938, -19.89865061985726))
# What DAQP's solution of that set fails by at 1e-6, both stages.
DAQP_NOT_CERTIFIED = (r'solution violates the cones by [0-9.e-]+ N after correction \(radius '
                      r'stage: daqp exitflag 1; target stage: violates the cones by [0-9.e-]+ N '
                      r'after correction\)')


def test_a_set_whose_daqp_solutions_never_certify_is_computed_by_the_fallback(monkeypatch):
    """At DAQP's default tolerance neither stage's optimum passes the check; HiGHS's does."""
    contacts, reference = NEARLY_DEGENERATE_500_KG
    with monkeypatch.context() as patch:
        patch.setattr(qp_backends, 'PRIMAL_TOLERANCE', 1e-6)
        result = ChebyshevSolver('daqp').solve(contacts, 500.0, GRAVITY, reference)
    # HiGHS's stage-1 optimum lies at the CoM box: the region is unbounded, as the polygon says.
    assert result.status == 'unbounded' and result.solver == 'highs'
    assert PolygonComputer().compute(contacts, 500.0, GRAVITY).status == 'unbounded'
    assert re.search(rf'computed with highs: daqp failed \({DAQP_NOT_CERTIFIED}\)$',
                     result.message), result.message
    assert 0.0 < result.radius_n <= optimal_radius_n(contacts, 500.0, GRAVITY) * (1.0 + 1e-9)
    assert radius_at_com_n(contacts, 500.0, GRAVITY, result.com_target_m[:2]) >= \
        result.radius_n * (1.0 - 1e-6)
    # The package's tighter tolerance certifies DAQP's own solution.
    certified = ChebyshevSolver('daqp').solve(contacts, 500.0, GRAVITY, reference)
    assert certified.status == 'feasible' and certified.solver == 'daqp'
    assert 0.0 < certified.radius_n < 1e-3
    assert is_balanced(contacts, 500.0, GRAVITY, certified.com_target_m[:2])


def test_a_solve_that_the_fallback_fails_too_is_a_solver_failure_that_says_why(monkeypatch):
    contacts, reference = NEARLY_DEGENERATE_500_KG
    with monkeypatch.context() as patch:
        patch.setattr(qp_backends, 'PRIMAL_TOLERANCE', 1e-6)
        patch.setattr(qp_backends, 'HIGHS_ITERATION_LIMIT', 0)
        result = ChebyshevSolver('daqp').solve(contacts, 500.0, GRAVITY, reference)
    assert result.status == 'solver_failure' and not result.ok and result.solver == 'daqp'
    assert result.com_target_m is None and result.radius_n == 0.0 and result.r_com_m == 0.0
    assert re.fullmatch(rf'{DAQP_NOT_CERTIFIED}; highs failed too \(radius stage did not '
                        r'converge \(highs Iteration limit reached\)\)', result.message), \
        result.message
    assert 0.0 < result.optimal_radius_n < 1e-3   # what DAQP's stage 1 claimed, uncertified


# Nearly degenerate sets found by test/stress_core.py --extreme (seed 11, sets 16, 2874 and
# 2668 of 3000; seed 1, set 159), for the pinned DAQP (constraints.txt).
OPTIMUM_BEYOND_THE_BOX_1_KG = (
    [Contact('c0', (0.7031558099399147, -2.265730019673667, 0.010966356125731477),
             (0.0037350338278955117, 0.04221669386759331, -0.0497481027682049,
              0.9978621781349158), 0.01, 0.0001, 0.0001, math.inf),
     Contact('c1', (1.18107022035273, -1.702741200199489, 1.7481110853058288),
             (0.7880996169116227, -0.5543989810861067, 0.2674013591091896,
              0.006105468122795922), 2.0, 0.1, 0.05, 100000.0),
     Contact('c2', (0.8991130396989915, -1.7116997151373787, -0.0015441327115217895),
             (-0.06085973784950934, 0.04534833631241486, -0.19189278261608933,
              0.9784767655301987), 2.0, 0.5, 0.0001, math.inf),
     Contact('c3', (1.4216249699129067, -1.8298937828283623, 2.4752157608898995),
             (0.1583674187317176, 0.9510650800472696, -0.2631966496709175,
              0.033503698317316526), 0.01, 0.5, 0.01, 300.0),
     Contact('c4', (1.2079561178729525, -1.873185841186816, 0.0035978681999064236),
             (-0.0307803252851651, -0.2574484875062417, 0.11217534564444111,
              0.9592651039653419), 1.0, 0.5, 0.01, 1000.0)],
    (1.0412130051726816, -1.892417833314529))
TARGET_QP_NEAR_SINGULAR_30_KG = (
    [Contact('c0', (0.3183576054959416, -1.164133617248492, 1.0),
             (-0.7071067811865475, -0.0, -0.0, 0.7071067811865476), 0.1, 0.01, 0.05,
             math.inf),
     Contact('c1', (1.167486490373507, -1.7095623357269778, -0.40911347324510516),
             (0.5782032071318463, 0.3984878108674403, -0.5064287337756125,
              0.5004182785020472), 1.0, 0.1, 0.3, 1000.0),
     Contact('c2', (0.854222295869772, -1.5940739217021263, 1.593678387485093),
             (0.6061391379304386, 0.16486564266662065, -0.7356412684446668,
              0.2534691095541798), 2.0, 0.0, 0.0, math.inf),
     Contact('c3', (1.4504153849658081, -1.7965767739173133, 0.0054247816038643926),
             (-0.5589380622286685, 0.21134169962341648, -0.3853846462380085,
              0.703136973168352), 0.01, 0.0001, 0.0001, 1000.0),
     Contact('c4', (0.5660282059917325, -1.2492324349511572, 1.0),
             (-0.0, -0.7071067811865475, -0.0, 0.7071067811865476), 1.0, 0.1, 0.0001,
             300.0)],
    (0.7206864172352545, -1.7941444947878344))
SHRUNK_TARGET_90_KG = (
    [Contact('c0', (0.5331156090417497, 0.9284919105635465, 1.0),
             (0.0, 0.7071067811865475, 0.0, 0.7071067811865476), 0.1, 0.01, 0.01, 100000.0),
     Contact('c1', (0.13612833755445808, -0.07823732866873812, 0.008267477851816757),
             (-0.0193784491706107, -0.1796533588206782, 0.1765375416142978,
              0.9675658338185422), 0.1, 0.0001, 0.01, math.inf),
     Contact('c2', (0.08820814572325164, -0.3483441006397573, 2.1901470738587765),
             (-0.30938674825050155, -0.8464064007700318, -0.35516447950323593,
              0.24846375438219706), 1.0, 0.5, 0.05, 100000.0)],
    (0.1048889563030781, 0.24945761359769691))
TARGET_LOSES_RADIUS_90_KG = (
    [Contact('c0', (1.1982808896213006, -1.813339072559099, 0.006687754044284367),
             (-0.2030243736794293, -0.21082245883759673, 0.03811537980110991,
              0.9554486968772119), 1.0, 0.0001, 0.0001, 100000.0),
     Contact('c1', (0.736078817563192, -1.9550358563212238, -0.011535237929044664),
             (0.07186460087098435, 0.14123548598193952, 0.03229575725163209,
              0.986835852968792), 2.0, 0.0001, 0.3, 100000.0),
     Contact('c2', (1.2330961375136982, -2.1657002294109517, 2.244333671874702),
             (-0.9862610093718471, -0.0911068324746958, 0.016924167305233336,
              0.1367564953860605), 0.5, 0.5, 0.05, 50.0)],
    (0.7523562664184766, -1.6175938213303924))


def test_daqps_lp_reaches_the_optimum_of_a_nearly_degenerate_set(monkeypatch):
    """At DAQP's own proximal tolerance its r* was 170 times too low, its target 10 m off."""
    contacts, reference = OPTIMUM_BEYOND_THE_BOX_1_KG
    exact = ChebyshevSolver('highs').solve(contacts, 1.0, GRAVITY, reference)
    result = ChebyshevSolver('daqp').solve(contacts, 1.0, GRAVITY, reference)
    assert result.optimal_radius_n == pytest.approx(exact.optimal_radius_n, rel=1e-6)
    assert result.radius_n == pytest.approx(exact.optimal_radius_n, rel=1e-3)
    # The optimal CoMs run on past the 10 m box (without it, the oracle's r* is larger):
    # unbounded, and said so.
    assert optimal_radius_n(contacts, 1.0, GRAVITY) > 1.2 * result.radius_n
    assert result.status == 'unbounded'
    assert result.message.startswith('the target reached the 10 m box around the contacts: '
                                     'balanced CoMs reach beyond it'), result.message
    with monkeypatch.context() as patch:
        patch.setattr(qp_backends, 'LP_PROXIMAL_TOLERANCE', -1.0)   # DAQP's default
        coarse = ChebyshevSolver('daqp').solve(contacts, 1.0, GRAVITY, reference)
    assert coarse.optimal_radius_n < exact.optimal_radius_n / 100.0


def test_a_nearly_singular_target_qp_still_gives_the_closest_target(monkeypatch):
    """At DAQP's default singularity tolerance it called the QP infeasible: a target 0.62 m off."""
    contacts, reference = TARGET_QP_NEAR_SINGULAR_30_KG
    result = ChebyshevSolver('daqp').solve(contacts, 30.0, GRAVITY, reference)
    assert result.status == 'feasible' and result.target_is_closest, result.message
    # The reference is itself (almost) a near-optimal CoM: the target lies on it.
    assert np.hypot(*(result.com_target_m[:2] - reference)) < 1e-3
    assert radius_at_com_n(contacts, 30.0, GRAVITY, result.com_target_m[:2]) >= \
        result.radius_n * (1.0 - 1e-6)
    assert result.radius_n >= (1.0 - 2e-4) * optimal_radius_n(contacts, 30.0, GRAVITY)
    with monkeypatch.context() as patch:
        patch.setattr(qp_backends, 'QP_SINGULARITY_TOLERANCE', 3.7e-11)   # DAQP's default
        coarse = ChebyshevSolver('daqp').solve(contacts, 30.0, GRAVITY, reference)
    assert not coarse.target_is_closest and 'daqp exitflag -1' in coarse.message
    assert np.hypot(*(coarse.com_target_m[:2] - reference)) > 0.5


def test_a_target_qp_called_infeasible_is_solved_with_the_cones_shrunk(monkeypatch):
    """DAQP calls stage 2 infeasible; posed with r fixed, it gives the closest target."""
    contacts, reference = SHRUNK_TARGET_90_KG
    result = ChebyshevSolver('daqp').solve(contacts, 90.0, GRAVITY, reference)
    assert result.status == 'feasible' and result.target_is_closest, result.message
    assert not result.message
    optimum_n = optimal_radius_n(contacts, 90.0, GRAVITY)
    assert (1.0 - 2e-4) * optimum_n <= result.radius_n <= optimum_n * (1.0 + 1e-9)
    assert radius_at_com_n(contacts, 90.0, GRAVITY, result.com_target_m[:2]) >= \
        result.radius_n * (1.0 - 1e-6)
    # As close as HiGHS's QP (unregularised) gets: 1.00 m against its 1.03 m.
    exact = ChebyshevSolver('highs').solve(contacts, 90.0, GRAVITY, reference)
    distance_m = np.hypot(*(result.com_target_m[:2] - reference))
    assert distance_m <= np.hypot(*(exact.com_target_m[:2] - reference)) + 1e-4
    with monkeypatch.context() as patch:   # the same problem again fails the same way
        patch.setattr(chebyshev._StageProblems, 'shrunk_target', lambda self: self.target)
        unshrunk = ChebyshevSolver('daqp').solve(contacts, 90.0, GRAVITY, reference)
    assert not unshrunk.target_is_closest and 'daqp exitflag -1' in unshrunk.message
    assert np.hypot(*(unshrunk.com_target_m[:2] - reference)) > distance_m + 2.0


def test_a_target_whose_correction_costs_radius_gives_way_to_stage_1():
    """Stage 2's solution, made exact, kept 82 % of r*: stage 1's keeps all of it."""
    contacts, reference = TARGET_LOSES_RADIUS_90_KG
    weight_n = 90.0 * GRAVITY
    result = ChebyshevSolver('daqp').solve(contacts, 90.0, GRAVITY, reference)
    assert result.status == 'feasible' and not result.target_is_closest
    match = re.search(r'target stage failed \(certifies only r = ([0-9.e-]+) N of r\* = '
                      r'([0-9.e-]+) N after correction\): the target is an optimal CoM',
                      result.message)
    assert match, result.message
    lost_n, optimum_n = (float(value) for value in match.groups())
    assert lost_n < 0.9 * optimum_n
    assert optimum_n == pytest.approx(optimal_radius_n(contacts, 90.0, GRAVITY), rel=1e-4)
    assert result.radius_n == pytest.approx(optimum_n, rel=1e-5)
    assert radius_at_com_n(contacts, 90.0, GRAVITY, result.com_target_m[:2]) >= \
        result.radius_n - 1e-6 * weight_n


def test_a_set_the_pinned_daqp_cycled_on_has_its_optimal_radius():
    """
    500 kg on three tiny rectangles and a wall: the optimum, whichever solver found it.

    The pinned DAQP (constraints.txt) cycles on its radius stage there, so HiGHS redoes it;
    the tests below reach the fallback by making the solver fail.
    """
    contacts, reference = RADIUS_STAGE_CYCLES_500_KG
    result = ChebyshevSolver('daqp').solve(contacts, 500.0, GRAVITY, reference)
    assert result.status == 'feasible', result.message
    optimum_n = optimal_radius_n(contacts, 500.0, GRAVITY)
    assert 0.0 < result.radius_n <= optimum_n * (1.0 + 1e-9)
    assert result.radius_n >= optimum_n * (1.0 - 1e-6)
    assert radius_at_com_n(contacts, 500.0, GRAVITY, result.com_target_m[:2]) >= \
        result.radius_n * (1.0 - 1e-6)
    assert 'computed with' not in ChebyshevSolver('highs').solve(contacts, 500.0, GRAVITY,
                                                                 reference).message


@pytest.mark.parametrize('how', ['status', 'setup'])
def test_a_failing_solver_is_redone_by_highs_with_the_same_answer(monkeypatch, how):
    contacts, reference = scene(4), (0.1, 0.0, 0.9)
    normal = ChebyshevSolver('daqp').solve(contacts, MASS_KG, GRAVITY, reference)
    exact = ChebyshevSolver('highs').solve(contacts, MASS_KG, GRAVITY, reference)
    assert normal.status == exact.status == 'feasible' and normal.solver == 'daqp'
    make_daqp_fail(monkeypatch, how)
    result = ChebyshevSolver('daqp').solve(contacts, MASS_KG, GRAVITY, reference)
    assert result.status == 'feasible' and result.ok and result.solver == 'highs'
    assert result.message == ('computed with highs: daqp failed (radius stage did not converge '
                              '(daqp made to fail))')
    assert result.target_is_closest
    # HiGHS's own answer, and the primary's.
    assert result.radius_n == pytest.approx(exact.radius_n, rel=1e-12)
    np.testing.assert_allclose(result.com_target_m, exact.com_target_m, atol=1e-12)
    assert result.radius_n == pytest.approx(normal.radius_n, rel=1e-6)
    assert np.linalg.norm(result.com_target_m - normal.com_target_m) < 5e-5


def test_the_fallback_backends_are_made_once_over_many_fallbacks(monkeypatch):
    rng = np.random.default_rng(4)
    frames = [(scene(count, rng), (0.1 + 0.001 * index, 0.0, 0.9))
              for index, count in enumerate([4, 4, 2, 2, 4, 1, 3, 3, 4, 2] * 2)]
    # Cold, as before: what a new HiGHS solver gives on each frame.
    expected = [ChebyshevSolver('highs').solve(contacts, MASS_KG, GRAVITY, reference)
                for contacts, reference in frames]
    backends, instances = count_highs(monkeypatch)
    make_daqp_fail(monkeypatch, 'status')
    solver = ChebyshevSolver('daqp')
    assert (backends, instances) == ([], [])   # none before a fallback
    made = None
    for (contacts, reference), cold in zip(frames, expected):
        result = solver.solve(contacts, MASS_KG, GRAVITY, reference)
        assert result.solver == 'highs' and result.status == cold.status == 'feasible'
        assert result.radius_n == pytest.approx(cold.radius_n, rel=1e-12)
        np.testing.assert_allclose(result.com_target_m, cold.com_target_m, atol=1e-12)
        made = made or (len(backends), len(instances))
    # Stage 1's and stage 2's, each with one HiGHS instance, however many fallbacks and shapes.
    assert made == (len(backends), len(instances)) == (2, 2)


def test_infeasible_set_is_a_status_not_an_exception():
    wall = Contact('hand', (0.6, 0.3, 1.2), quaternion([0, 1, 0], -math.pi / 2), 0.5, 0.05, 0.05,
                   300.0)
    result = ChebyshevSolver().solve([wall], MASS_KG, GRAVITY, (0.0, 0.0))
    assert result.status == 'infeasible' and not result.ok
    assert 'balance' in result.message and result.com_target_m is None


def test_no_contact_is_infeasible_too():
    # A robot lifted off the ground, or with every force sensor below its threshold.
    result = ChebyshevSolver().solve([], MASS_KG, GRAVITY, (0.0, 0.0, 0.9))
    assert result.status == 'infeasible' and not result.ok
    assert result.radius_n == 0.0 and result.r_com_m == 0.0 and result.com_target_m is None
    assert result.message == 'the contact set is empty: no wrench can balance gravity'


@pytest.mark.parametrize('mass_kg, gravity_mps2', [(0.0, 9.81), (-90.0, 9.81), (90.0, 0.0),
                                                   (math.nan, 9.81), (90.0, math.inf)])
def test_a_weight_that_is_not_positive_and_finite_is_refused(mass_kg, gravity_mps2):
    foot = Contact('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
    expected = f'mass and gravity must be positive and finite, got {mass_kg} kg and ' \
        f'{gravity_mps2} m/s'
    with pytest.raises(ValueError, match=re.escape(expected)):
        ChebyshevSolver().solve([foot], mass_kg, gravity_mps2, (0.0, 0.0))
    with pytest.raises(ValueError, match=re.escape(expected)):
        PolygonComputer().compute([foot], mass_kg, gravity_mps2)


@pytest.mark.parametrize('solver', ['daqp', 'highs'])
def test_a_frictionless_contact_leaves_no_ball_but_a_balanced_target(solver):
    # Friction 0: the hand's cone has no interior, so no ball fits (r = 0) and there is no
    # guarantee, but the set balances and the target is the balanced CoM nearest the
    # reference. The solvers' r* and the certified r come out at -1e-14 there: not a failure.
    feet = [Contact(name, (0.0, y_m, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
            for name, y_m in (('left', 0.1), ('right', -0.1))]
    wall = Contact('hand', (0.5, 0.2, 1.2), quaternion([0, 1, 0], -math.pi / 2), 0.0, 0.03,
                   0.03, 150.0)
    reference = (0.3, 0.4)
    result = ChebyshevSolver(solver).solve(feet + [wall], MASS_KG, GRAVITY, reference)
    assert result.status == 'feasible' and result.ok and result.message == ''
    assert result.radius_n == 0.0 and result.r_com_m == 0.0
    assert result.com_radius.bound == NO_BOUND
    target = result.com_target_m[:2]
    assert is_balanced(feet + [wall], MASS_KG, GRAVITY, target)
    polygon = PolygonComputer(solver).compute(feet + [wall], MASS_KG, GRAVITY)
    assert signed_distance_m(polygon, reference) < 0.0   # outside: the target is on the edge
    assert np.linalg.norm(target - reference) == pytest.approx(
        -signed_distance_m(polygon, reference), abs=polygon.precision_m + 1e-4)


def test_result_reports_wrenches_that_balance_gravity():
    contacts = [flat_foot('left', 0.0, 0.1), flat_foot('right', 0.0, -0.1)]
    result = ChebyshevSolver().solve(contacts, MASS_KG, GRAVITY, (0.0, 0.03))
    total = sum(w[2] for w in result.wrenches.values())
    assert total == pytest.approx(MASS_KG * GRAVITY, rel=1e-9)
    assert set(result.wrenches) == {'left', 'right'}
    assert result.solve_time_s > 0.0 and result.iterations > 0
