# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Chebyshev centre of the contact wrench cones (Samadi et al. 2021).

Find each contact's wrench ``w_i``, a horizontal CoM and the largest ``r`` such that the ball of
radius ``r`` around every ``w_i`` lies in its cone (``U_i w_i + r ||row of U_i|| <= b_i``) while
static equilibrium holds. Two stages make the CoM target unique and continuous:

1. LP: the optimal radius ``r*``.
2. QP: among CoMs reaching ``r >= (1 - radius_tolerance) r*``, the one closest to a reference
   CoM (the nodes pass the measured CoM), so the target does not jump between frames. When
   the solver calls it infeasible (DAQP, on nearly degenerate sets), it is posed again with r
   fixed at its bound.

The published radius is certified: equilibrium of the returned solution is made exact by a
least-norm correction and ``r`` is recomputed as the largest ball that fits around the corrected
wrenches, so an inexact solver can never over-state it. A solve that fails (DAQP cycling on a
nearly degenerate set, or a solution that no correction certifies) is redone by HiGHS's simplex.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field
import time
from typing import Optional, Sequence

from balance_monitor.core.com_radius import ComRadius, NO_BOUND, proven_com_radius
from balance_monitor.core.contact import centroid_m, Contact
from balance_monitor.core.equilibrium import (build_equilibrium, EMPTY_CONTACT_SET,
                                              EquilibriumModel, least_norm_solution)
from balance_monitor.core.qp_backends import (BOUNDS, COST, DEFAULT_SOLVER, FALLBACK_SOLVER,
                                              INFINITY, make_backend, MATRIX, QpBackend,
                                              QpProblem, QpSolution)
from balance_monitor.core.status import Status
import numpy as np

# Weight of |r - r*, w|^2 / 2 next to |delta|^2 / 2 in stage 2's cost (w in units of m g). It
# makes the QP strictly convex, so DAQP needs no proximal iterations: with them, 1 % of the
# bundled recording's target QPs took over 0.9 ms and some hit the iteration limit (the target
# then fell back to an optimal CoM 40 mm away). 1e-6 left DAQP calling 2.6 % of random-reference
# QPs infeasible, 1e-5 0.2 %, 1e-4 none of 4000; the target moves by ~1.5 um per 1e-4.
TARGET_REGULARISATION = 1e-4

# Normalised radius cap (in units of m g) and CoM box around the contacts' centroid [m]: reaching
# either means unbounded.
RADIUS_CAP = 10.0
# A normalised radius above -this is zero to rounding: a cone without interior (friction 0)
# leaves no ball at all, and the solvers' r* and the certified r come out at -1e-17 to -1e-14.
# 1e-9 m g is a micronewton for a 100 kg robot; a set that cannot balance is off by far more.
ZERO_RADIUS_TOLERANCE = 1e-9
COM_BOX_HALF_SIZE_M = 10.0
# What stage 2's certified solution may lose beyond radius_tolerance before stage 1's, when it
# certifies more, is preferred: a share of r*, and a normalised radius (DAQP's primal tolerance
# for QPs, 1e-6 m g: a millinewton for 100 kg). On nearly degenerate sets stage 2's solutions,
# once corrected, kept as little as 1 % of r* (test/stress_core.py --extreme, 11-18 of 3000
# sets a seed, where stage 1's certified all of it); a closer target is worth a small loss.
TARGET_RADIUS_LOSS = 1e-3
TARGET_RADIUS_SLACK = 1e-6

# Unknowns of both stages: (delta_x, delta_y, stacked wrenches, r). With r last, the first
# 6 rows of the stages' matrix without their last column are the equilibrium matrix.
_DELTA = slice(0, 2)
_WRENCHES = slice(2, -1)
_RADIUS = -1
# What a new frame changes in each stage's problem (a new shape gets new problems).
_RADIUS_STAGE_CHANGES = frozenset((MATRIX,))
_TARGET_STAGE_CHANGES = frozenset((MATRIX, BOUNDS, COST))


@dataclass
class ChebyshevResult:
    """
    Outcome of one Chebyshev solve.

    :ivar status: :attr:`~Status.FEASIBLE`, :attr:`~Status.INFEASIBLE` (no balancing wrench),
        :attr:`~Status.UNBOUNDED` (the radius reached its cap, internal forces without a
        ceiling, or the target the CoM box) or :attr:`~Status.SOLVER_FAILURE`.
    :ivar radius_n: certified Chebyshev radius r [N] (0 unless feasible or unbounded).
    :ivar r_cwc_n: ``l r`` [N], the ball radius in the Minkowski sum of the cones.
    :ivar com_radius: the proven CoM radius and which bound gives it.
    :ivar com_target_m: the CoM target (x, y, z = the given CoM height) [m], world frame.
    :ivar wrenches: contact name -> wrench in the contact frame at its centre [N, N m] (a
        mapping computed when first read: the nodes never read it).
    :ivar optimal_radius_n: the solver's stage-1 optimum r* (uncertified) [N].
    :ivar solver: the backend that solved it: the fallback's when it redid a failed solve.
    :ivar iterations: solver iterations, both stages.
    :ivar solve_time_s: wall time of the whole solve, set-up and certification included [s].
    :ivar target_is_closest: False when stage 2 failed and the target is stage 1's optimal
        CoM (still certified, but not the one closest to the reference); ``message`` says why.
    :ivar message: why, when not feasible or not closest.
    """

    status: Status
    radius_n: float = 0.0
    r_cwc_n: float = 0.0
    com_radius: ComRadius = field(default_factory=lambda: ComRadius(0.0, NO_BOUND))
    com_target_m: Optional[np.ndarray] = None
    wrenches: Mapping = field(default_factory=dict)
    optimal_radius_n: float = 0.0
    solver: str = DEFAULT_SOLVER
    iterations: int = 0
    solve_time_s: float = 0.0
    target_is_closest: bool = True
    message: str = ''

    @property
    def r_com_m(self) -> float:
        """Return the proven CoM radius [m] (0 when no guarantee holds)."""
        return self.com_radius.radius_m

    @property
    def ok(self) -> bool:
        """Whether a target and radius were found."""
        return self.status in (Status.FEASIBLE, Status.UNBOUNDED)


def certify(model: EquilibriumModel, unknowns: np.ndarray) -> tuple:
    """
    Make equilibrium exact by a least-norm correction, then return the ball that fits.

    :param model: the equilibrium model.
    :param unknowns: ``(delta_x, delta_y, stacked normalised wrenches)``, delta the CoM
        offset from the model's reference point [m].
    :return: ``(delta_m, stacked, radius)`` corrected, with the normalised radius of the
        largest ball around every corrected wrench inside its cone (negative: outside).
    """
    matrix = model.equilibrium_matrix
    residual = matrix @ unknowns - model.equilibrium_rhs()
    corrected = unknowns - least_norm_solution(matrix, residual, model.equilibrium_gram)
    delta, stacked = corrected[_DELTA], corrected[_DELTA.stop:]
    return delta, stacked, float((model.cone_bound - model.cone_matrix @ stacked).min())


class ChebyshevSolver:
    """
    Chebyshev-centre solver, set up once per contact-set shape and warm-started after.

    :param solver: QP backend name (``daqp``, ``highs`` or ``osqp``).
    :param radius_tolerance: relative loss of r allowed to pick the CoM closest to the
        reference (stage 2).
    """

    def __init__(self, solver: str = DEFAULT_SOLVER, radius_tolerance: float = 1e-4):
        """Create the two stages' backends (the fallback's when first needed)."""
        if not 0.0 <= radius_tolerance < 1e-3:
            raise ValueError(f'radius_tolerance must be in [0, 1e-3), got {radius_tolerance}')
        self.solver = solver
        self.radius_tolerance = radius_tolerance
        self._stages = _Stages(solver)
        self._fallback_stages: Optional[_Stages] = None
        self._stage_problems: Optional[_StageProblems] = None

    def solve(self, contacts: Sequence[Contact], mass_kg: float, gravity_mps2: float,
              reference_com_m, com_height_m: Optional[float] = None) -> ChebyshevResult:
        """
        Solve for one contact set.

        :param contacts: the active contacts, world frame (none: ``infeasible``).
        :param mass_kg: robot mass [kg].
        :param gravity_mps2: gravity along -z [m/s^2].
        :param reference_com_m: reference CoM (x, y[, z]) [m]: the target is the near-optimal
            CoM closest to it. Moments are summed about the contacts' centroid, so a reference
            far from the contacts (or a robot far from the origin) conditions nothing.
        :param com_height_m: z of the returned target [m]; default the reference's z, else 0.
        :raises ContactRangeError: contacts whose equilibrium overflows double precision.
        :raises ValueError: a mass or gravity that is not positive and finite, or a reference
            of another size.
        """
        start = time.perf_counter()
        reference = np.asarray(reference_com_m, dtype=float)
        if reference.shape == (2,):
            reference = np.append(reference, 0.0)
        elif reference.shape != (3,):
            raise ValueError('reference_com_m must have 2 or 3 components, got shape '
                             f'{reference.shape}')
        if com_height_m is None:
            com_height_m = float(reference[2])
        if contacts:
            model = build_equilibrium(contacts, mass_kg, gravity_mps2, centroid_m(contacts))
            reference_xy_m = tuple(reference[:2].tolist())
            result = self._solve_model(self._stages, model, reference_xy_m, com_height_m)
            if result.status == Status.SOLVER_FAILURE and self.solver != FALLBACK_SOLVER:
                result = self._fallback(model, reference_xy_m, com_height_m, result)
        else:
            result = _failure(self.solver, Status.INFEASIBLE, EMPTY_CONTACT_SET, 0)
        result.solve_time_s = time.perf_counter() - start
        return result

    def _problems(self, model: EquilibriumModel) -> '_StageProblems':
        problems = self._stage_problems
        if problems is None or not problems.fits(model):
            problems = self._stage_problems = _StageProblems(model)
        else:
            problems.set_grasp(model.grasp)
        return problems

    def _solve_model(self, stages: '_Stages', model: EquilibriumModel, reference_xy_m: tuple,
                     com_height_m: float) -> ChebyshevResult:
        """Solve both stages with one solver's backends, certify, and return the result."""
        problems = self._problems(model)
        first = stages.radius.solve(problems.radius, _RADIUS_STAGE_CHANGES)
        failure = _radius_stage_failure(stages.solver, model, first)
        if failure is not None:
            return failure
        optimal_radius = max(float(first.x[_RADIUS]), 0.0)
        second, target_iterations = self._target_stage(stages, problems, model, optimal_radius,
                                                       reference_xy_m)
        iterations = first.iterations + target_iterations
        certified = self._certified(model, first, second, optimal_radius)
        if not certified.radius >= -ZERO_RADIUS_TOLERANCE:
            return _failure(stages.solver, Status.SOLVER_FAILURE,
                            f'solution violates the cones by '
                            f'{-certified.radius * model.weight_n:.3g} N after correction '
                            f'(radius stage: {first.detail}; target stage: '
                            f'{certified.target_failure})', iterations,
                            optimal_radius * model.weight_n)
        return self._result(stages.solver, model, certified, optimal_radius, iterations,
                            com_height_m)

    def _target_stage(self, stages: '_Stages', problems: '_StageProblems',
                      model: EquilibriumModel, optimal_radius: float,
                      reference_xy_m: tuple) -> tuple:
        """
        Solve stage 2: the CoM closest to the reference among those reaching near ``r*``.

        :param optimal_radius: stage 1's normalised ``r*``, at least 0.
        :return: ``(solution, iterations)``, the iterations of its posing without r included.
        """
        # |delta - offset|^2 / 2, offset the reference's from the centroid, is
        # |delta|^2 / 2 - offset . delta + const.
        target = problems.target
        target.variable_lower[_RADIUS] = (1.0 - self.radius_tolerance) * optimal_radius
        target.cost[_RADIUS] = -TARGET_REGULARISATION * optimal_radius
        centre_x, centre_y = model.reference_m[:2].tolist()
        reference_x, reference_y = reference_xy_m
        target.cost[_DELTA] = (centre_x - reference_x, centre_y - reference_y)
        solution = stages.target.solve(target, _TARGET_STAGE_CHANGES)
        iterations = solution.iterations
        if solution.status == Status.INFEASIBLE:   # it is not: stage 1's solution satisfies it
            solution = stages.shrunk_target().solve(problems.shrunk_target())
            iterations += solution.iterations
        return solution, iterations

    def _certified(self, model: EquilibriumModel, first: QpSolution, second: QpSolution,
                   optimal_radius: float) -> '_Certified':
        """Certify stage 2's solution, or stage 1's when stage 2's failed or certifies less."""
        target_is_closest = second.status == Status.OPTIMAL
        target_failure = '' if target_is_closest else second.detail
        delta, stacked, radius = certify(model, (second.x if target_is_closest
                                                 else first.x)[:_RADIUS])
        violates = not radius >= -ZERO_RADIUS_TOLERANCE   # NaN too
        kept = (1.0 - self.radius_tolerance - TARGET_RADIUS_LOSS) * optimal_radius - \
            TARGET_RADIUS_SLACK
        if target_is_closest and (violates or radius < kept):
            # An inexact stage-2 solution (seen on ill-conditioned sets): once corrected it
            # violates the cones, or keeps less of r* than stage 2 may give up, and stage 1's
            # may certify more.
            first_certified = certify(model, first.x[:_RADIUS])
            if violates or first_certified[2] > radius:
                target_is_closest = False
                target_failure = (
                    f'violates the cones by {-radius * model.weight_n:.3g} N after correction'
                    if violates else f'certifies only r = {radius * model.weight_n:.6g} N of '
                    f'r* = {optimal_radius * model.weight_n:.6g} N after correction')
                delta, stacked, radius = first_certified
        return _Certified(delta, stacked, radius, target_is_closest, target_failure)

    def _result(self, solver: str, model: EquilibriumModel, certified: '_Certified',
                optimal_radius: float, iterations: int, com_height_m: float) -> ChebyshevResult:
        """Return the result of a certified solution: feasible, or unbounded at a cap."""
        delta_x, delta_y = certified.delta.tolist()
        radius = min(max(certified.radius, 0.0), RADIUS_CAP)
        capped = max(optimal_radius, radius) >= RADIUS_CAP * (1.0 - 1e-6)
        boxed = max(abs(delta_x), abs(delta_y)) >= COM_BOX_HALF_SIZE_M * (1.0 - 1e-6)
        unbounded = capped or boxed
        centre_x, centre_y = model.reference_m[:2].tolist()
        radius_n = radius * model.weight_n
        target_is_closest = certified.target_is_closest
        return ChebyshevResult(
            status=Status.UNBOUNDED if unbounded else Status.FEASIBLE,
            radius_n=radius_n,
            r_cwc_n=len(model.contacts) * radius_n,
            com_radius=proven_com_radius(model, radius_n),
            com_target_m=np.array([centre_x + delta_x, centre_y + delta_y, com_height_m]),
            wrenches=_ContactWrenches(model, certified.stacked),
            optimal_radius_n=optimal_radius * model.weight_n,
            solver=solver,
            iterations=iterations,
            target_is_closest=target_is_closest,
            message='' if target_is_closest and not unbounded else _joined(
                'radius reached its cap: internal forces are unbounded' if capped else '',
                f'the target reached the {COM_BOX_HALF_SIZE_M:g} m box around the contacts: '
                'balanced CoMs reach beyond it' if boxed else '',
                '' if target_is_closest else f'target stage failed '
                f'({certified.target_failure}): the target is an optimal CoM, not the one '
                'closest to the reference'),
        )

    def _fallback(self, model: EquilibriumModel, reference_xy_m: tuple, com_height_m: float,
                  failed: ChebyshevResult) -> ChebyshevResult:
        """Redo a failed solve with the fallback solver; keep its result unless it fails too."""
        # Cold, as the polygon's fallback: a basis kept from another set made HiGHS fail there.
        # Failures are rare (2 in 9000 fuzzed degenerate sets), so its milliseconds are too.
        if self._fallback_stages is None:
            self._fallback_stages = _Stages(FALLBACK_SOLVER)
        else:
            self._fallback_stages.reset()
        result = self._solve_model(self._fallback_stages, model, reference_xy_m, com_height_m)
        result.iterations += failed.iterations
        if result.status == Status.SOLVER_FAILURE:
            failed.iterations = result.iterations
            failed.message = f'{failed.message}; {FALLBACK_SOLVER} failed too ({result.message})'
            return failed
        result.message = _joined(result.message, f'computed with {FALLBACK_SOLVER}: '
                                                 f'{self.solver} failed ({failed.message})')
        return result


class _Stages:
    """
    One solver's backends: stage 1's, stage 2's, and stage 2's posed without r.

    The last is made when first needed and set up afresh at each use, as stage 2 is posed so
    only when its solver called it infeasible.
    """

    def __init__(self, solver: str):
        self.solver = solver
        self.radius = make_backend(solver)
        self.target = make_backend(solver)
        self._shrunk_target: Optional[QpBackend] = None

    def shrunk_target(self) -> QpBackend:
        """Return the backend of stage 2 posed without r, without a set-up problem."""
        if self._shrunk_target is None:
            self._shrunk_target = make_backend(self.solver)
        else:
            self._shrunk_target.reset()
        return self._shrunk_target

    def reset(self) -> None:
        """Make the next solve of each stage cold."""
        self.radius.reset()
        self.target.reset()


@dataclass
class _Certified:
    """
    A certified solution of the stages.

    :ivar delta: the CoM offset from the contacts' centroid, x and y [m].
    :ivar stacked: the stacked normalised wrenches.
    :ivar radius: the normalised radius of the largest ball around them in the cones.
    :ivar target_is_closest: whether it is stage 2's (else stage 1's) solution.
    :ivar target_failure: why stage 2's was not kept ('' when it was).
    """

    delta: np.ndarray
    stacked: np.ndarray
    radius: float
    target_is_closest: bool
    target_failure: str


def _radius_stage_failure(solver: str, model: EquilibriumModel,
                          first: QpSolution) -> Optional[ChebyshevResult]:
    """Return the result of a stage 1 that found no ball (or failed), else None."""
    if first.status == Status.INFEASIBLE:
        return _failure(solver, Status.INFEASIBLE, 'no contact wrenches balance gravity',
                        first.iterations)
    if first.status != Status.OPTIMAL:
        return _failure(solver, Status.SOLVER_FAILURE,
                        f'radius stage did not converge ({first.detail})', first.iterations)
    optimal_radius = float(first.x[_RADIUS])
    if optimal_radius < -ZERO_RADIUS_TOLERANCE:
        return _failure(solver, Status.INFEASIBLE, 'no contact wrenches balance gravity',
                        first.iterations, optimal_radius * model.weight_n)
    return None


def _failure(solver: str, status: Status, message: str, iterations: int,
             optimal_radius_n: float = 0.0) -> ChebyshevResult:
    return ChebyshevResult(status=status, solver=solver, iterations=iterations,
                           optimal_radius_n=optimal_radius_n, message=message)


class _ContactWrenches(Mapping):
    """The certified wrenches by contact name, unpacked on first access."""

    def __init__(self, model: EquilibriumModel, stacked: np.ndarray):
        self._model = model
        self._stacked = stacked
        self._wrenches: Optional[dict] = None

    def _unpacked(self) -> dict:
        if self._wrenches is None:
            self._wrenches = self._model.contact_wrenches(self._stacked)
        return self._wrenches

    def __getitem__(self, name: str) -> np.ndarray:
        return self._unpacked()[name]

    def __iter__(self):
        return iter(self._unpacked())

    def __len__(self) -> int:
        return len(self._model.contacts)

    def __repr__(self) -> str:
        return repr(self._unpacked())


def _joined(*messages: str) -> str:
    return '; '.join(message for message in messages if message)


class _StageProblems:
    """
    The two stages' problems for one contact-set shape and weight; poses change only the grasp.

    Unknowns: ``(delta_x, delta_y, stacked wrenches, r)``, delta the CoM's offset from the
    contacts' centroid. Stage 1 maximises r; stage 2 (the same constraints, sharing the
    matrix) minimises ``|delta - offset|^2 / 2``, offset the reference CoM's (its linear cost
    term is set per solve), with r bounded below,
    plus ``TARGET_REGULARISATION (|r - r*|^2 + |w|^2) / 2``: among the solutions that reach
    the closest CoM it prefers the smallest wrenches and r nearest r*. The term moves the CoM
    by micrometres (1.5 um on double support; tests compare with HiGHS's exact QP).
    """

    def __init__(self, model: EquilibriumModel):
        """Build both problems of a model."""
        self._cone_matrix = model.cone_matrix
        self._weight_n = model.weight_n
        size = model.wrench_count + 3
        cone_rows = len(model.cone_bound)
        matrix = np.zeros((6 + cone_rows, size))
        matrix[0:6, :_RADIUS] = model.equilibrium_matrix
        matrix[6:, _RADIUS] = 1.0  # unit rows: U w + r <= b
        matrix[6:, _WRENCHES] = model.cone_matrix
        lower = np.concatenate([model.equilibrium_rhs(), np.full(cone_rows, -INFINITY)])
        upper = np.concatenate([model.equilibrium_rhs(), model.cone_bound])
        equality = np.zeros(len(lower), dtype=bool)
        equality[:6] = True
        variable_lower = np.full(size, -INFINITY)
        variable_upper = np.full(size, INFINITY)
        variable_lower[_DELTA], variable_upper[_DELTA] = -COM_BOX_HALF_SIZE_M, COM_BOX_HALF_SIZE_M
        variable_lower[_RADIUS], variable_upper[_RADIUS] = -RADIUS_CAP, RADIUS_CAP
        cost = np.zeros(size)
        cost[_RADIUS] = -1.0
        self.radius = QpProblem(None, cost, matrix, lower, upper, equality, variable_lower,
                                variable_upper)
        hessian = np.diag(np.full(size, TARGET_REGULARISATION))
        hessian[_DELTA, _DELTA] = np.eye(2)
        self.target = QpProblem(hessian, np.zeros(size), matrix, lower, upper, equality,
                                variable_lower.copy(), variable_upper)

    def shrunk_target(self) -> QpProblem:
        """
        Return stage 2 as set, r fixed at its lower bound: the cones shrunk by it, r's column 0.

        The same closest CoM (the regularisation of r aside), posed without r: on nearly
        degenerate sets DAQP called stage 2 infeasible on 177 of 3000 (test/stress_core.py
        --extreme, seed 11), and solved this form of 104 of them.
        """
        target = self.target
        radius = float(target.variable_lower[_RADIUS])
        matrix = target.matrix.copy()
        matrix[6:, _RADIUS] = 0.0
        upper = target.upper.copy()
        upper[6:] -= radius
        variable_lower, variable_upper = target.variable_lower.copy(), target.variable_upper.copy()
        variable_lower[_RADIUS] = variable_upper[_RADIUS] = radius
        cost = target.cost.copy()
        cost[_RADIUS] = 0.0
        return QpProblem(target.hessian, cost, matrix, target.lower, upper, target.equality,
                         variable_lower, variable_upper)

    def fits(self, model: EquilibriumModel) -> bool:
        """Whether a model has this shape (the same cached cone blocks) and weight."""
        return model.cone_matrix is self._cone_matrix and model.weight_n == self._weight_n

    def set_grasp(self, grasp: np.ndarray) -> None:
        """Write a new grasp matrix (new contact poses) into both problems (one shared matrix)."""
        self.radius.matrix[0:6, _WRENCHES] = grasp
