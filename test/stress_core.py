# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Stress the core on random contact sets against oracle.py's independent LPs (not a test).

Run from the repository root: ``.venv/bin/python test/stress_core.py [--sets N] [--seed S]
[--extreme]``. Without ``--extreme`` the sets lie near a humanoid's feet and hands (helpers'
``random_contact_set``); with it they are deliberately ill-conditioned: friction 0.01 to 2,
rectangles 0.1 mm to 0.5 m, exact walls and ceilings, force ceilings from 50 N to none, 1 to
500 kg, up to 22 m from the origin. For each set it checks that

* the polygon is convex and counter-clockwise;
* a feasible Chebyshev target is balanced and inside the polygon, and its r_com circle lies
  inside the polygon (to the polygon's precision), with balanced points on and in it;
* the margin is positive exactly where the oracle balances a CoM, away from the edges;

and counts both statuses. It exits with 1 when a property fails, naming the set.
"""

import argparse
import collections
import math
import sys

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.contact import centroid_m, Contact
from balance_monitor.core.margin import signed_distance_m
from balance_monitor.core.polygon import PolygonComputer
from helpers import quaternion, random_contact_set
import numpy as np
from oracle import is_balanced, turns_left_at_every_vertex

GRAVITY = 9.81
# A point this far inside the r_com circle or the polygon's edge is judged [m]: the oracle's
# LP misjudged points by 0.4 um at the edge of a 0.1 mm rectangle (seed 3, extreme), points
# that it balances with the whole set scaled up 1000 times.
EDGE_TOLERANCE_M = 1e-6
# Random CoMs per set whose margin's sign is checked.
MARGIN_POINTS = 4


def extreme_contact_set(rng: np.random.Generator) -> list:
    """Return 1 to 5 ill-conditioned contacts around a random point up to 22 m away."""
    offset = np.array([1.0, -2.0, 0.0]) * float(rng.choice([0.0, 1.0, 10.0]))
    contacts = []
    for index in range(int(rng.integers(1, 6))):
        kind = int(rng.integers(4))
        if kind == 0:   # a foot on a slope
            position = rng.uniform(-0.3, 0.3, 3) * [1.0, 1.0, 0.05]
            axis, angle = rng.normal(size=3), rng.uniform(0.0, 0.6)
        elif kind == 1:   # an exactly vertical wall
            position = rng.uniform(-1.0, 1.0, 3) * [1.0, 1.0, 0.0] + [0.0, 0.0, 1.0]
            axis = [0.0, 1.0, 0.0] if rng.random() < 0.5 else [1.0, 0.0, 0.0]
            angle = math.pi / 2.0 * float(rng.choice([1.0, -1.0]))
        elif kind == 2:   # a ceiling
            position = rng.uniform(-0.5, 0.5, 3) + [0.0, 0.0, 2.0]
            axis, angle = rng.normal(size=3), rng.uniform(2.5, math.pi)
        else:
            position = rng.uniform(-0.5, 0.5, 3)
            axis, angle = rng.normal(size=3), rng.uniform(0.0, math.pi)
        point = rng.random() < 0.3
        contacts.append(Contact(
            f'c{index}', tuple(position + offset), quaternion(axis, angle),
            float(rng.choice([0.01, 0.1, 0.5, 1.0, 2.0])),
            0.0 if point else float(rng.choice([1e-4, 0.01, 0.1, 0.5])),
            0.0 if point else float(rng.choice([1e-4, 0.01, 0.05, 0.3])),
            float(rng.choice([50.0, 300.0, 1000.0, 1e5, math.inf]))))
    return contacts


def violations(contacts: list, mass_kg: float, reference_xy, rng: np.random.Generator,
               solver: ChebyshevSolver, computer: PolygonComputer, counts: collections.Counter
               ) -> list:
    """Return what fails for one set; count the two statuses."""
    result = solver.solve(contacts, mass_kg, GRAVITY, reference_xy)
    polygon = computer.compute(contacts, mass_kg, GRAVITY)
    counts[f'chebyshev {result.status}, polygon {polygon.status}'] += 1
    failed = []
    if len(polygon.vertices_m) >= 3 and not turns_left_at_every_vertex(polygon.vertices_m):
        failed.append('the polygon is not convex and counter-clockwise')
    if result.status != 'feasible' or polygon.status != 'feasible':
        return failed
    # The oracle works in world coordinates: about the contacts, it stays well conditioned.
    shift = centroid_m(contacts)
    centred = [Contact(contact.name, tuple(np.asarray(contact.position_m) - shift),
                       contact.orientation_xyzw, contact.friction, contact.half_length_m,
                       contact.half_width_m, contact.max_normal_force_n)
               for contact in contacts]
    target = result.com_target_m[:2]
    # Within EDGE_TOLERANCE_M: a target of r = 0 is on the region's boundary (2 nm outside a
    # 0.2 mm triangle, on seed 2).
    if not is_balanced(centred, mass_kg, GRAVITY, target - shift[:2], EDGE_TOLERANCE_M):
        failed.append('the target is not balanced')
    slack_m = polygon.precision_m + EDGE_TOLERANCE_M
    target_margin_m = signed_distance_m(polygon, target)
    if target_margin_m < result.r_com_m - slack_m:
        failed.append(f'the r_com circle ({result.r_com_m:.3g} m) is not inside the polygon '
                      f'(target margin {target_margin_m:.3g} m)')
    if result.r_com_m > 0.0:
        angles = np.concatenate([np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False),
                                 rng.uniform(0.0, 2.0 * math.pi, 4)])
        scales = np.concatenate([np.ones(8), np.sqrt(rng.random(4))])
        judged_m = max(result.r_com_m - EDGE_TOLERANCE_M, 0.0)
        for angle, scale in zip(angles, scales):
            point = target + np.array([math.cos(angle), math.sin(angle)]) * scale * judged_m
            if not is_balanced(centred, mass_kg, GRAVITY, point - shift[:2]):
                failed.append(f'a CoM {scale * judged_m:.4g} m from the target, within '
                              f'r_com ({result.r_com_m:.4g} m), is not balanced')
                break
    # The margin's sign is the oracle's, away from the edges (the polygon's precision).
    low, high = polygon.vertices_m.min(axis=0) - 0.05, polygon.vertices_m.max(axis=0) + 0.05
    for point in rng.uniform(low, high, size=(MARGIN_POINTS, 2)):
        margin_m = signed_distance_m(polygon, point)
        if abs(margin_m) > 2.0 * slack_m and \
                is_balanced(centred, mass_kg, GRAVITY, point - shift[:2]) != (margin_m > 0.0):
            failed.append(f'the margin at {point.round(4).tolist()} is {margin_m:.3g} m, and '
                          'the oracle says otherwise')
            break
    return failed


def stress(sets: int, seed: int, extreme: bool) -> tuple:
    """
    Check ``sets`` random sets.

    :return: ``(failures, counts)``: each failed property as ``(set index, what)``, and how
        often each pair of statuses came.
    """
    rng = np.random.default_rng(seed)
    solver, computer = ChebyshevSolver(), PolygonComputer()
    counts = collections.Counter()
    failures = []
    for index in range(sets):
        if extreme:
            contacts = extreme_contact_set(rng)
            mass_kg = float(rng.choice([1.0, 30.0, 90.0, 500.0]))
        else:
            contacts = random_contact_set(rng, point_probability=0.3)
            mass_kg = float(rng.uniform(20.0, 120.0))
        reference = centroid_m(contacts)[:2] + rng.uniform(-0.4, 0.4, size=2)
        failures += [(index, failure) for failure in
                     violations(contacts, mass_kg, reference, rng, solver, computer, counts)]
    return failures, counts


def main(argv=None) -> int:
    """Run the stress test; return 1 when a property fails."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--sets', type=int, default=500)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--extreme', action='store_true', help='ill-conditioned sets')
    options = parser.parse_args(argv)
    failures, counts = stress(options.sets, options.seed, options.extreme)
    for index, failure in failures:
        print(f'set {index} (seed {options.seed}): {failure}')
    for outcome, count in sorted(counts.items()):
        print(f'{count:6d}  {outcome}')
    print(f'{len(failures)} failed propert{"y" if len(failures) == 1 else "ies"} in '
          f'{options.sets} sets')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
