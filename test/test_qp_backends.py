# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Each backend on small problems with known answers, including in-place updates."""

from balance_monitor.core import qp_backends
from balance_monitor.core.qp_backends import (BOUNDS, COST, INFINITY, make_backend, MATRIX,
                                              QpProblem, SOLVER_NAMES)
from balance_monitor.core.status import Status
import numpy as np
import pytest


def _problem(hessian) -> QpProblem:
    """Minimise (1/2) z'Hz - z_1 with z_0 + z_1 = 1, 0 <= z_1 <= 0.5 (row), z free (bounds)."""
    return QpProblem(hessian=hessian, cost=np.array([0.0, -1.0]),
                     matrix=np.array([[1.0, 1.0], [0.0, 1.0]]),
                     lower=np.array([1.0, 0.0]), upper=np.array([1.0, 0.5]),
                     equality=np.array([True, False]),
                     variable_lower=np.full(2, -INFINITY), variable_upper=np.full(2, INFINITY))


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_semi_definite_qp_then_lp_after_updates(solver):
    backend = make_backend(solver)
    # Semi-definite: only z_0 is penalised; the optimum pushes z_1 to its bound 0.5.
    problem = _problem(np.diag([1.0, 0.0]))
    solution = backend.solve(problem)
    assert solution.status == Status.OPTIMAL
    np.testing.assert_allclose(solution.x, [0.5, 0.5], atol=1e-3 if solver == 'osqp' else 1e-7)
    # Update in place: a new bound and a new cost, same shape.
    problem.upper[1] = 0.25
    problem.cost[1] = 1.0
    solution = backend.solve(problem, frozenset((BOUNDS, COST)))
    assert solution.status == Status.OPTIMAL
    np.testing.assert_allclose(solution.x, [1.0, 0.0], atol=1e-3 if solver == 'osqp' else 1e-7)


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_lp_changed_in_its_cost_only(solver):
    backend = make_backend(solver)
    problem = _problem(None)
    problem.variable_lower[:] = -2.0
    problem.variable_upper[:] = 2.0
    for cost, expected in (([0.0, -1.0], [0.5, 0.5]), ([0.0, 1.0], [1.0, 0.0]),
                           ([1.0, 0.0], [0.5, 0.5])):
        problem.cost[:] = cost
        solution = backend.solve(problem, frozenset((COST,)))
        assert solution.status == Status.OPTIMAL
        np.testing.assert_allclose(solution.x, expected, atol=1e-3 if solver == 'osqp' else 1e-7)


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_matrix_changed_in_place(solver):
    backend = make_backend(solver)
    problem = _problem(np.eye(2))
    assert backend.solve(problem).status == Status.OPTIMAL
    # z_0 + 2 z_1 = 1: minimising |z|^2 / 2 - z_1 gives z = (-1/5, 3/5), above the bound 0.5,
    # so z_1 = 0.5 and z_0 = 0.
    problem.matrix[0, 1] = 2.0
    solution = backend.solve(problem, frozenset((MATRIX,)))
    assert solution.status == Status.OPTIMAL
    np.testing.assert_allclose(solution.x, [0.0, 0.5], atol=1e-3 if solver == 'osqp' else 1e-7)


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_another_problem_of_the_same_shape_is_taken_whole(solver):
    backend = make_backend(solver)
    assert backend.solve(_problem(np.eye(2))).status == Status.OPTIMAL
    other = _problem(np.eye(2))
    other.lower[0] = other.upper[0] = 2.0
    other.upper[1] = 0.25
    # Declared as a cost change only, but it is another object: its bounds must be taken too.
    solution = backend.solve(other, frozenset((COST,)))
    assert solution.status == Status.OPTIMAL
    np.testing.assert_allclose(solution.x, [1.75, 0.25], atol=1e-3 if solver == 'osqp' else 1e-7)


def test_a_daqp_factorisation_that_fails_is_a_failed_solve_and_the_next_one_starts_afresh():
    # x0 + x1 = 1 and x0 + x1 = 0.5: DAQP cannot factorise contradictory equality rows (its
    # exitflag -6). Its model was then unusable: the next solve raised RuntimeError.
    contradictory = (np.array([[1.0, 1.0], [1.0, 1.0]]), np.array([1.0, 0.5]))
    consistent = (np.array([[1.0, 1.0], [1.0, -1.0]]), np.array([1.0, 1.0]))   # x = (1, 0)
    problem = QpProblem(hessian=None, cost=np.array([0.0, -1.0]), matrix=np.zeros((2, 2)),
                        lower=np.zeros(2), upper=np.zeros(2), equality=np.ones(2, dtype=bool),
                        variable_lower=np.full(2, -2.0), variable_upper=np.full(2, 2.0))
    backend = make_backend('daqp')
    for step, (matrix, bound) in (('set-up', contradictory), ('', consistent),
                                  ('update', contradictory), ('', consistent)):
        problem.matrix[:] = matrix
        problem.lower[:] = problem.upper[:] = bound
        solution = backend.solve(problem, frozenset((MATRIX, BOUNDS)))
        if step:
            assert (solution.status, solution.detail) == \
                (Status.FAILED, f'daqp {step} exitflag -6')
        else:
            assert solution.status == Status.OPTIMAL
            np.testing.assert_allclose(solution.x, [1.0, 0.0], atol=1e-9)


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_a_status_is_its_string(solver):
    solution = make_backend(solver).solve(_problem(np.eye(2)))
    assert solution.status is Status.OPTIMAL and solution.status == 'optimal'
    assert f'{solution.status}' == 'optimal'


@pytest.mark.parametrize('solver', SOLVER_NAMES)
def test_a_reset_backend_solves_afresh(solver):
    backend = make_backend(solver)
    problem = _problem(np.eye(2))
    backend.solve(problem)
    problem.upper[1] = 0.25
    backend.reset()
    # Declared unchanged, but a reset backend takes the whole problem.
    solution = backend.solve(problem, frozenset())
    assert solution.status == Status.OPTIMAL
    np.testing.assert_allclose(solution.x, [0.75, 0.25], atol=1e-3 if solver == 'osqp' else 1e-7)


def test_highs_is_created_once_per_backend_and_starts_cold_after_a_reset(monkeypatch):
    created = []
    silent_highs = qp_backends._silent_highs
    monkeypatch.setattr(qp_backends, '_silent_highs',
                        lambda: created.append(silent_highs()) or created[-1])
    backend = make_backend('highs')
    lp, qp = _problem(None), _problem(np.eye(2))
    lp.variable_lower[:], lp.variable_upper[:] = -2.0, 2.0
    first = backend.solve(lp)
    assert first.status == Status.OPTIMAL and first.iterations > 0
    lp.cost[1] = -2.0
    # Warm: the same basis is optimal for the new cost.
    assert backend.solve(lp, frozenset((COST,))).iterations == 0
    for _ in range(3):   # new shapes (QP, LP) and resets: the same instance
        assert backend.solve(qp).status == Status.OPTIMAL
        backend.reset()
        cold = backend.solve(lp)
        assert cold.status == Status.OPTIMAL and cold.iterations == first.iterations
    assert len(created) == 1
