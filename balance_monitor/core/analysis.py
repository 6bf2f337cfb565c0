# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Analysis of one contact set: Chebyshev centre, equilibrium polygon and margins together."""

from dataclasses import dataclass
from typing import Optional

from balance_monitor.core.chebyshev import ChebyshevResult, ChebyshevSolver
from balance_monitor.core.contact import centroid_m
from balance_monitor.core.margin import Margin, margin
from balance_monitor.core.polygon import DEFAULT_PRECISION_M, EquilibriumPolygon, PolygonComputer
from balance_monitor.core.qp_backends import DEFAULT_SOLVER
from balance_monitor.core.scenario import Scenario
import numpy as np


@dataclass(frozen=True)
class Analysis:
    """
    Everything known about one contact set.

    :ivar scenario: the input.
    :ivar status: the region's status (``feasible``, ``infeasible``, ``unbounded``,
        ``solver_failure``).
    :ivar chebyshev: the Chebyshev solve.
    :ivar polygon: the equilibrium polygon.
    :ivar margin: margins of the given CoM (or of the target) and of the circle.
    """

    scenario: Scenario
    status: str
    chebyshev: ChebyshevResult
    polygon: EquilibriumPolygon
    margin: Margin


def analyze(scenario: Scenario, com_xy=None, precision_m: float = DEFAULT_PRECISION_M,
            solver: str = DEFAULT_SOLVER) -> Analysis:
    """
    Analyse a scenario.

    :param scenario: the contact set and robot.
    :param com_xy: a CoM to evaluate [m]; it is also the Chebyshev reference. Default: none,
        the reference is the contacts' centroid and the margin is the target's.
    :param precision_m: polygon precision [m].
    :param solver: QP backend for both computations.
    """
    reference = centroid_m(scenario.contacts)[:2] if com_xy is None else \
        np.asarray(com_xy, float)
    chebyshev = ChebyshevSolver(solver).solve(scenario.contacts, scenario.mass_kg,
                                              scenario.gravity_mps2, reference,
                                              scenario.com_height_m)
    polygon = PolygonComputer(solver, precision_m).compute(scenario.contacts, scenario.mass_kg,
                                                           scenario.gravity_mps2)
    target: Optional[np.ndarray] = chebyshev.com_target_m[:2] if chebyshev.ok else None
    evaluated = reference if com_xy is not None else (target if target is not None
                                                      else reference)
    margins = margin(polygon, evaluated, target, chebyshev.r_com_m)
    return Analysis(scenario, polygon.status, chebyshev, polygon, margins)


def _round(value, digits: int = 9):
    if value is None:
        return None
    return round(float(value), digits)


def analysis_to_dict(analysis: Analysis) -> dict:
    """
    Return the analysis as the JSON object that ``balance-monitor analyze --json`` prints.

    Lengths in metres, forces in newtons, moments in newton metres, times in milliseconds.
    """
    polygon = analysis.polygon
    chebyshev = analysis.chebyshev
    margins = analysis.margin
    polygon_object = None
    if not polygon.is_empty:
        polygon_object = {
            'vertices': [[_round(x), _round(y)] for x, y in polygon.vertices_m],
            'area': _round(polygon.area_m2),
            'precision': _round(polygon.precision_m, 12),
        }
    chebyshev_object = {
        'status': chebyshev.status,
        'radius': _round(chebyshev.radius_n),
        'r_cwc': _round(chebyshev.r_cwc_n),
        'r_com': _round(chebyshev.r_com_m),
        'r_com_bound': chebyshev.com_radius.bound,
        'com': None if chebyshev.com_target_m is None else
        [_round(value) for value in chebyshev.com_target_m],
        'wrenches': {name: [_round(value) for value in wrench]
                     for name, wrench in chebyshev.wrenches.items()},
        'solver': chebyshev.solver,
    }
    return {
        'name': analysis.scenario.name,
        'status': analysis.status,
        'polygon': polygon_object,
        'chebyshev': chebyshev_object,
        'margin': {
            'com': [_round(value) for value in margins.com_m],
            'distance': _round(margins.distance_m),
            'circle_inside': margins.circle_inside,
            'conservativeness': _round(margins.conservativeness),
        },
        'timing_ms': {
            'chebyshev': _round(chebyshev.solve_time_s * 1e3, 4),
            'polygon': _round(polygon.compute_time_s * 1e3, 4),
        },
    }


def analysis_summary(analysis: Analysis) -> str:
    """Return a short human-readable summary of an analysis."""
    chebyshev, polygon, margins = analysis.chebyshev, analysis.polygon, analysis.margin
    scenario = analysis.scenario
    count = len(scenario.contacts)
    lines = [f'{scenario.name}: {analysis.status}'
             f' ({count} contact{"" if count == 1 else "s"}, m = {scenario.mass_kg:g} kg)']
    if polygon.is_empty:
        lines.append(f'  region: empty ({polygon.message or polygon.status})')
    else:
        lines.append(f'  region: {len(polygon.vertices_m)} vertices, area {polygon.area_m2:.4f}'
                     f' m^2, precision {polygon.precision_m * 1e3:.3f} mm'
                     + (f' ({polygon.message})' if polygon.message else ''))
    if chebyshev.ok:
        x, y, z = chebyshev.com_target_m
        lines.append(f'  Chebyshev: r = {chebyshev.radius_n:.3f} N,'
                     f' r_cwc = {chebyshev.r_cwc_n:.3f} N,'
                     f' r_com = {chebyshev.r_com_m * 1e3:.1f} mm'
                     f' ({chebyshev.com_radius.bound})')
        lines.append(f'  CoM target: ({x:.4f}, {y:.4f}, {z:.4f}) m')
    else:
        lines.append(f'  Chebyshev: {chebyshev.status} ({chebyshev.message})')
    if margins.distance_m is not None:
        x, y = margins.com_m
        lines.append(f'  margin of ({x:.4f}, {y:.4f}):'
                     f' {margins.distance_m * 1e3:.1f} mm;'
                     f' circle inside: {margins.circle_inside};'
                     ' conservativeness: ' + ('n/a' if margins.conservativeness is None
                                              else f'{margins.conservativeness:.3f}'))
    lines.append(f'  time: Chebyshev {chebyshev.solve_time_s * 1e3:.3f} ms, polygon'
                 f' {polygon.compute_time_s * 1e3:.3f} ms')
    return '\n'.join(lines)
