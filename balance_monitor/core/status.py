# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The statuses of a QP solve, a Chebyshev solve and an equilibrium polygon.

A :class:`Status` is a string (it compares equal to its value), so that JSON output,
diagnostics and callers comparing with ``'feasible'`` see the same text as before.
"""

from enum import StrEnum


class Status(StrEnum):
    """
    One status; which of them a computation returns its docstring says.

    A QP solve (:class:`~balance_monitor.core.qp_backends.QpSolution`) is ``optimal``,
    ``infeasible``, ``unbounded`` or ``failed``; a Chebyshev result or a polygon is
    ``feasible``, ``infeasible``, ``unbounded`` or ``solver_failure``.
    """

    OPTIMAL = 'optimal'
    FEASIBLE = 'feasible'
    INFEASIBLE = 'infeasible'
    UNBOUNDED = 'unbounded'
    FAILED = 'failed'
    SOLVER_FAILURE = 'solver_failure'
