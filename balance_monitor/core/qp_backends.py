# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
One interface over the QP/LP solvers: DAQP (default), HiGHS and OSQP.

A problem is ``minimise 1/2 z'Hz + q'z`` subject to ``lower <= A z <= upper`` (rows whose
``equality`` flag is set hold with ``lower == upper``) and ``z_lower <= z <= z_upper``. A backend
is set up for one problem shape and updated in place while the shape stays the same, so each
solve warm-starts from the previous one: that is what makes the nodes' hot path cheap. A caller
that solves the same problem object again, changed in place, says which parts it changed, so
that a backend refactorises only those.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass
import os
import sys
import time
from typing import Optional

from balance_monitor.core.status import Status
import daqp
import highspy
import numpy as np
import osqp
import scipy.sparse as sparse

INFINITY = 1e30  # DAQP's infinity; every backend maps |bound| >= INFINITY to its own.
PROXIMAL_WEIGHT = 1e-2  # DAQP's eps_prox for QPs (see DaqpBackend._setup)
PROXIMAL_TOLERANCE = 1e-8  # and its eta_prox
PRIMAL_TOLERANCE = 1e-9  # DAQP's primal_tol (see DaqpBackend._setup)
QP_SINGULARITY_TOLERANCE = 1e-13  # and its sing_tol for QPs
LP_PROXIMAL_TOLERANCE = 1e-12  # and its eta_prox for LPs
HIGHS_ITERATION_LIMIT = 10000  # simplex and QP iterations of one HiGHS solve

# The parts of a QpProblem, for QpBackend.solve's ``changed`` (BOUNDS: rows' and variables').
HESSIAN = 'hessian'
COST = 'cost'
MATRIX = 'matrix'
BOUNDS = 'bounds'
EVERYTHING = frozenset((HESSIAN, COST, MATRIX, BOUNDS))


@dataclass
class QpProblem:
    """
    A QP (or LP when ``hessian`` is None) in the form described in the module docstring.

    :ivar hessian: n x n positive semi-definite matrix, or None for an LP.
    :ivar cost: linear cost q, n.
    :ivar matrix: constraint matrix A, m x n, dense.
    :ivar lower: lower bounds of ``A z``, m (``-INFINITY`` for none).
    :ivar upper: upper bounds of ``A z``, m (``INFINITY`` for none).
    :ivar equality: m booleans: rows that are equalities.
    :ivar variable_lower: lower bounds of z, n.
    :ivar variable_upper: upper bounds of z, n.
    """

    hessian: Optional[np.ndarray]
    cost: np.ndarray
    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    equality: np.ndarray
    variable_lower: np.ndarray
    variable_upper: np.ndarray

    @property
    def shape(self) -> tuple:
        """Problem dimensions that a backend's set-up depends on."""
        return (self.matrix.shape, self.hessian is None)


@dataclass
class QpSolution:
    """
    What a backend returns.

    :ivar status: :attr:`~Status.OPTIMAL`, :attr:`~Status.INFEASIBLE`,
        :attr:`~Status.UNBOUNDED` or :attr:`~Status.FAILED`.
    :ivar x: the primal solution (meaningful only when optimal).
    :ivar iterations: solver iterations.
    :ivar solve_time_s: wall time of the call, set-up or update included [s].
    :ivar detail: the solver's own status, for diagnostics.
    """

    status: Status
    x: np.ndarray
    iterations: int
    solve_time_s: float
    detail: str


class SetupFailure(Exception):
    """A backend could not take a problem (its factorisation failed): the solve fails."""


class QpBackend(ABC):
    """A solver, set up once per problem shape and warm-started while the shape holds."""

    name: str = ''
    exact: bool = True

    def __init__(self):
        """Start without a set-up problem."""
        self._shape = None
        self._problem = None

    def solve(self, problem: QpProblem, changed: frozenset = EVERYTHING) -> QpSolution:
        """
        Solve a problem, reusing the previous set-up when the shape is unchanged.

        :param problem: the problem.
        :param changed: the parts (:data:`HESSIAN`, :data:`COST`, :data:`MATRIX`,
            :data:`BOUNDS`) changed in place since this backend last solved this same problem
            object; ignored (everything is taken) for another object.
        """
        start = time.perf_counter()
        shape = problem.shape
        try:
            if shape != self._shape:
                self._shape = None
                self._setup(problem)
                self._shape = shape
            else:
                self._update(problem, changed if problem is self._problem else EVERYTHING)
        except SetupFailure as failure:
            self._shape = None   # the solver's state is unknown: set up afresh next time
            return QpSolution(Status.FAILED, np.full(problem.matrix.shape[1], np.nan), 0,
                              time.perf_counter() - start, str(failure))
        self._problem = problem
        status, x, iterations, detail = self._solve()
        return QpSolution(status, x, int(iterations), time.perf_counter() - start, detail)

    def reset(self) -> None:
        """Forget the set-up problem: the next solve sets up afresh, without a warm start."""
        self._shape = None
        self._problem = None

    @abstractmethod
    def _setup(self, problem: QpProblem) -> None:
        """Set up a problem of a new shape."""

    @abstractmethod
    def _update(self, problem: QpProblem, changed: frozenset) -> None:
        """Replace the changed parts of a problem of the set-up shape."""

    @abstractmethod
    def _solve(self) -> tuple:
        """Return ``(status, x as a float array, iterations, detail)``."""


class DaqpBackend(QpBackend):
    """DAQP, a dual active-set solver: exact, warm-started from the last active set."""

    name = 'daqp'
    _STATUS = {-1: Status.INFEASIBLE, -3: Status.UNBOUNDED}

    def __init__(self):
        """Start without a set-up problem."""
        super().__init__()
        self._zeros = np.zeros((0, 0))

    def _zero_hessian(self, size: int) -> np.ndarray:
        if len(self._zeros) != size:
            self._zeros = np.zeros((size, size))
        return self._zeros

    def _setup(self, problem):
        self._model = daqp.Model()
        # DAQP's default primal tolerance, 1e-6, is coarser than the optimal radius of nearly
        # degenerate contact sets (~1e-7 m g): their Chebyshev solutions then failed the
        # certification, on 56 of 9000 fuzzed sets (test/stress_core.py --extreme, seeds
        # 1-3); 1e-9 leaves 2, for no measurable cost.
        #
        # An LP is solved by proximal iterations, which stopped short of the optimum on nearly
        # degenerate sets: the Chebyshev r* came out lower than HiGHS's by over 1e-6 m g on 39
        # of 3000 (--extreme, seed 11; 170 times lower on one). Stopping only when a step is
        # under 1e-12 leaves none, for one more iteration a solve.
        #
        # DAQP's default singularity tolerance (3.7e-11) is coarser than the pivots of the
        # Chebyshev target QP on nearly degenerate sets (its Hessian is 1e-4 on the wrenches):
        # DAQP called it infeasible on 293 of 1367 feasible sets (--extreme, seed 11), whose
        # targets fell back to stage 1's optimum (25 more came out unbounded: their fallback
        # target was at the 10 m box). 1e-13 leaves 120; 1e-12, 1e-14 and 1e-16 left 128 to
        # 139.
        settings = {'primal_tol': PRIMAL_TOLERANCE, 'eta_prox': LP_PROXIMAL_TOLERANCE} \
            if problem.hessian is None else {'sing_tol': QP_SINGULARITY_TOLERANCE}
        if problem.hessian is not None and not _positive_definite(problem.hessian):
            # A semi-definite Hessian needs DAQP's proximal iterations. On the Chebyshev target
            # QP, before it was regularised, DAQP's default setting failed on 7 of 1000 jittered
            # scenes and this one on none; the tighter tolerance made repeated solves agree to
            # 1e-9 m. (Slow, though: see chebyshev.TARGET_REGULARISATION.)
            settings.update(eps_prox=PROXIMAL_WEIGHT, eta_prox=PROXIMAL_TOLERANCE)
        self._model.settings = settings
        # DAQP takes the variable bounds first, then the rows', in one array.
        self._upper = np.concatenate([problem.variable_upper, problem.upper])
        self._lower = np.concatenate([problem.variable_lower, problem.lower])
        hessian = problem.hessian if problem.hessian is not None else \
            self._zero_hessian(problem.matrix.shape[1])
        sense = np.zeros(len(self._upper), dtype=np.int32)
        sense[problem.matrix.shape[1]:][problem.equality] = 5
        exitflag, _ = self._model.setup(np.ascontiguousarray(hessian), problem.cost,
                                        np.ascontiguousarray(problem.matrix), self._upper,
                                        self._lower, sense)
        _check_daqp('set-up', exitflag)

    def _update(self, problem, changed):
        # Passing only what changed spares DAQP refactorising the rest: the polygon's LPs change
        # only the cost, the Chebyshev stages only the grasp rows and one bound.
        parts = {}
        if HESSIAN in changed and problem.hessian is not None:
            parts['H'] = np.ascontiguousarray(problem.hessian)
        if COST in changed:
            parts['f'] = problem.cost
        if MATRIX in changed:
            parts['A'] = np.ascontiguousarray(problem.matrix)
        if BOUNDS in changed:
            variables = len(problem.variable_upper)
            self._upper[:variables], self._upper[variables:] = \
                problem.variable_upper, problem.upper
            self._lower[:variables], self._lower[variables:] = \
                problem.variable_lower, problem.lower
            parts['bupper'], parts['blower'] = self._upper, self._lower
        if parts:
            _check_daqp('update', self._model.update(**parts))

    def _solve(self):
        x, _, exitflag, info = self._model.solve()
        status = Status.OPTIMAL if exitflag >= 1 else \
            self._STATUS.get(exitflag, Status.FAILED)
        return status, x, info['iterations'], f'daqp exitflag {exitflag}'


class HighsBackend(QpBackend):
    """HiGHS (simplex for LPs, active set for QPs), warm-started from the last basis."""

    name = 'highs'
    _STATUS = {
        highspy.HighsModelStatus.kOptimal: Status.OPTIMAL,
        highspy.HighsModelStatus.kInfeasible: Status.INFEASIBLE,
        highspy.HighsModelStatus.kUnbounded: Status.UNBOUNDED,
        highspy.HighsModelStatus.kUnboundedOrInfeasible: Status.INFEASIBLE,
    }

    def __init__(self):
        """Start without a HiGHS instance: the first set-up creates it."""
        super().__init__()
        self._highs: Optional[highspy.Highs] = None

    def _setup(self, problem):
        # One instance for the backend's life: creating one swaps standard output's file
        # descriptor, process-wide, to hide its banner. Loading a model clears the basis.
        if self._highs is None:
            self._highs = _silent_highs()
            self._highs.setOptionValue('presolve', 'off')
            # HiGHS's own limits are 2^31 iterations: on a contact set with a lever of 1e11 m
            # its QP ran for minutes. These problems take at most a few hundred.
            self._highs.setOptionValue('simplex_iteration_limit', HIGHS_ITERATION_LIMIT)
            self._highs.setOptionValue('qp_iteration_limit', HIGHS_ITERATION_LIMIT)
        self._load(problem)

    def _update(self, problem, changed):
        basis = self._highs.getBasis()
        self._load(problem)
        if basis.valid:
            self._highs.setBasis(basis)

    def _load(self, problem):
        model = highspy.HighsModel()
        lp = model.lp_
        rows, cols = problem.matrix.shape
        lp.num_col_, lp.num_row_ = cols, rows
        lp.col_cost_ = problem.cost
        lp.col_lower_ = _highs_bounds(problem.variable_lower)
        lp.col_upper_ = _highs_bounds(problem.variable_upper)
        lp.row_lower_ = _highs_bounds(problem.lower)
        lp.row_upper_ = _highs_bounds(problem.upper)
        columns = sparse.csc_matrix(problem.matrix)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = columns.indptr
        lp.a_matrix_.index_ = columns.indices
        lp.a_matrix_.value_ = columns.data
        if problem.hessian is not None:
            triangle = sparse.csc_matrix(np.tril(problem.hessian))
            model.hessian_.dim_ = cols
            model.hessian_.format_ = highspy.HessianFormat.kTriangular
            model.hessian_.start_ = triangle.indptr
            model.hessian_.index_ = triangle.indices
            model.hessian_.value_ = triangle.data
        self._highs.passModel(model)

    def _solve(self):
        self._highs.run()
        model_status = self._highs.getModelStatus()
        status = self._STATUS.get(model_status, Status.FAILED)
        info = self._highs.getInfo()
        iterations = info.simplex_iteration_count + max(info.qp_iteration_count, 0)
        return (status, np.array(self._highs.getSolution().col_value), iterations,
                f'highs {self._highs.modelStatusToString(model_status)}')


class OsqpBackend(QpBackend):
    """OSQP (ADMM): inexact, at its default tolerances; callers certify what it returns."""

    name = 'osqp'
    exact = False
    _STATUS = {'solved': Status.OPTIMAL, 'primal infeasible': Status.INFEASIBLE,
               'dual infeasible': Status.UNBOUNDED}

    def _arrays(self, problem: QpProblem) -> tuple:
        cols = problem.matrix.shape[1]
        matrix = np.vstack([problem.matrix, np.eye(cols)])
        lower = _osqp_bounds(np.concatenate([problem.lower, problem.variable_lower]))
        upper = _osqp_bounds(np.concatenate([problem.upper, problem.variable_upper]))
        hessian = problem.hessian if problem.hessian is not None else np.zeros((cols, cols))
        return hessian, matrix, lower, upper

    def _setup(self, problem):
        hessian, matrix, lower, upper = self._arrays(problem)
        # Every entry is stored (zeros too) so that in-place updates keep the pattern.
        self._hessian_entries = np.nonzero(np.triu(np.ones_like(hessian)).T)
        self._matrix_entries = np.nonzero(np.ones_like(matrix).T)
        self._solver = osqp.OSQP()
        self._solver.setup(_csc(hessian, self._hessian_entries), problem.cost,
                           _csc(matrix, self._matrix_entries), lower, upper,
                           verbose=False, polishing=True)

    def _update(self, problem, changed):
        hessian, matrix, lower, upper = self._arrays(problem)
        self._solver.update(q=problem.cost, l=lower, u=upper,
                            Px=hessian.T[self._hessian_entries],
                            Ax=matrix.T[self._matrix_entries])

    def _solve(self):
        result = self._solver.solve(raise_error=False)
        status_text = str(result.info.status)
        return (self._STATUS.get(status_text, Status.FAILED), np.asarray(result.x, dtype=float),
                result.info.iter, f'osqp {status_text}')


def _positive_definite(matrix: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True


def _check_daqp(step: str, exitflag: int) -> None:
    # A DAQP model whose set-up or update failed is left unusable: its next solve raised
    # RuntimeError, or called a problem infeasible. -6, its "overdetermined initial active
    # set", came from contradictory or nearly dependent equality rows (fuzzed contacts with a
    # rectangle 1e300 m long, or a reference CoM 1e12 m away when moments were summed there).
    if exitflag < 0:
        raise SetupFailure(f'daqp {step} exitflag {exitflag}')


def _silent_highs() -> highspy.Highs:
    """Return a HiGHS instance without the banner its constructor prints on standard output."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, 'w') as devnull:
            os.dup2(devnull.fileno(), 1)
            highs = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    highs.setOptionValue('output_flag', False)
    return highs


def _with_infinity(values: np.ndarray, infinity: float) -> np.ndarray:
    mapped = np.array(values, dtype=float)
    mapped[values >= INFINITY] = infinity
    mapped[values <= -INFINITY] = -infinity
    return mapped


def _highs_bounds(values: np.ndarray) -> np.ndarray:
    return _with_infinity(values, highspy.kHighsInf)


def _osqp_bounds(values: np.ndarray) -> np.ndarray:
    return _with_infinity(values, np.inf)


def _csc(matrix: np.ndarray, entries: tuple) -> sparse.csc_matrix:
    """Return a CSC matrix storing ``matrix`` at ``entries`` (column, row pairs), zeros kept."""
    cols, rows = entries
    return sparse.csc_matrix((matrix[rows, cols], (rows, cols)), shape=matrix.shape)


BACKENDS = {backend.name: backend for backend in (DaqpBackend, HighsBackend, OsqpBackend)}
SOLVER_NAMES = tuple(BACKENDS)
DEFAULT_SOLVER = 'daqp'
# Redoes what the chosen solver failed (polygon and Chebyshev) or found empty (polygon): a
# simplex, which does not cycle, at milliseconds where DAQP takes tens of microseconds.
FALLBACK_SOLVER = 'highs'


def make_backend(name: str) -> QpBackend:
    """
    Return a new backend by name.

    :param name: one of :data:`SOLVER_NAMES`.
    :raises ValueError: for an unknown name.
    """
    try:
        return BACKENDS[name]()
    except KeyError:
        raise ValueError(f'unknown solver {name!r}; choose one of {", ".join(SOLVER_NAMES)}') \
            from None
