# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The Chebyshev solver's stage: contacts and CoM in, the CoM target and radii out."""


from typing import List, Optional

from balance_monitor.core.chebyshev import ChebyshevResult, ChebyshevSolver
from balance_monitor.core.contact import centroid_m
from balance_monitor.params.specs import SOLVER_PARAMETERS, stage_values
from balance_monitor.pipeline.health import ERROR, OK, STALE, WARN
from balance_monitor.pipeline.rate_limit import RateLimit
from balance_monitor.pipeline.region_tracker import contact_sets_differ
from balance_monitor.pipeline.stage import Output, WeightedStage
from msg_conversions.factory import MessageFactory
from msg_conversions.serialized import float64_cdr, point_stamped_cdr
import numpy as np


class SolverStage(WeightedStage):
    """
    chebyshev_solver: CoM target and radii of each contact set.

    :param solver: the Chebyshev solver (kept: warm-started between frames).
    :param max_solve_rate_hz: largest rate of the solves, by the contacts' stamps, but for
        contacts that changed since the last solve (one came or went or moved more than
        ``contact_tolerance``, or m g changed) and the first contacts after the first ``com``,
        solved at once (0: every contact set) [Hz].
    :param contact_tolerance: see
        :func:`~balance_monitor.pipeline.region_tracker.contact_sets_differ`.
    """

    def __init__(self, factory: MessageFactory, world_frame: str, solver: ChebyshevSolver,
                 mass_kg: float, gravity_mps2: float, max_solve_rate_hz: float = 0.0,
                 contact_tolerance: float = 0.0):
        """Start without a reference CoM."""
        super().__init__(factory, world_frame, mass_kg, gravity_mps2)
        self.solver = solver
        self.solve_rate = RateLimit(max_solve_rate_hz)
        self.reference_m: Optional[np.ndarray] = None
        self.result: Optional[ChebyshevResult] = None
        self.contact_tolerance = contact_tolerance
        # (the contacts, (mass, gravity), whether a reference CoM was known) at the last solve.
        self._solved: Optional[tuple] = None

    def on_com(self, data: bytes) -> List[Output]:
        """Keep the measured CoM (a serialized PointStamped) as the next solve's reference."""
        self.reference_m = self._read_point(data, 'com').point_m
        return []

    def on_contacts(self, data: bytes) -> List[Output]:
        """
        Solve; publish target and radii (radii 0 and no target when infeasible).

        Before the first ``com`` (the reference that makes the target unique, and its height)
        only the radii are published: they do not depend on it. Contacts that come sooner after
        the last solve than ``max_solve_rate`` allows give nothing, unless they changed (see
        :meth:`_changed_since_solve`).
        """
        read = self._read_contacts(data)
        if read is None:
            return []
        stamp, contacts, mass_kg, gravity_mps2 = read
        solved = (contacts, (mass_kg, gravity_mps2), self.reference_m is not None)
        if self.solve_rate.held_back(stamp.seconds, due=self._changed_since_solve(solved)):
            return []
        self._solved = solved
        reference = self.reference_m
        if reference is None:
            reference = centroid_m(contacts) if contacts else np.zeros(3)
        result = self.result = self.solver.solve(contacts, mass_kg, gravity_mps2, reference)
        self.health.values = {'status': result.status, 'radius_n': f'{result.radius_n:.3f}',
                              'com_radius_m': f'{result.r_com_m:.4f}',
                              'com_radius_bound': result.com_radius.bound,
                              'solve_time_us': f'{result.solve_time_s * 1e6:.0f}'}
        if not result.ok:
            self.health.update(ERROR, f'{result.status}: {result.message}')
            return self._radii(0.0, 0.0)
        radii = self._radii(result.radius_n, result.r_com_m)
        if self.reference_m is None:
            self.health.update(STALE, 'waiting for com (the measured CoM, reference of the '
                                      'target): radii published, no target yet')
            return radii
        if not result.message:   # feasible, the closest target, by the chosen solver
            self.health.update(OK, f'r = {result.radius_n:.1f} N, r_com = {result.r_com_m:.4f} m')
        else:
            self.health.update(WARN, f'{result.status}: {result.message}')
        return [('com_target', point_stamped_cdr(stamp, self.world_frame,
                                                 result.com_target_m))] + radii

    def _changed_since_solve(self, solved: tuple) -> bool:
        """
        Whether a solve is due whatever the rate: the last solve's answer is not for this one.

        So it is when a contact came or went, or moved more than ``contact_tolerance`` (as the
        region's polygon is recomputed), when m g changed, and at the first contacts after the
        first ``com`` (the first target).

        :param solved: ``(contacts, (mass, gravity), whether a reference CoM is known)``.
        """
        if not self.solve_rate.max_rate_hz or self._solved is None:
            return True
        contacts, weight, has_reference = solved
        solved_contacts, solved_weight, had_reference = self._solved
        return (weight, has_reference) != (solved_weight, had_reference) or \
            contact_sets_differ(solved_contacts, contacts, self.contact_tolerance)

    def _radii(self, radius_n: float, com_radius_m: float) -> List[Output]:
        return [('chebyshev/radius', float64_cdr(radius_n)),
                ('chebyshev/com_radius', float64_cdr(com_radius_m))]


def build_solver_stage(factory: MessageFactory, lookup) -> SolverStage:
    """Return the solver stage for parameter values; raise ConfigError if invalid."""
    values = stage_values(SOLVER_PARAMETERS, lookup)
    return SolverStage(factory, values['world_frame'],
                       ChebyshevSolver(values['solver'], values['radius_tolerance']),
                       values['mass'], values['gravity'], values['max_solve_rate'],
                       values['contact_tolerance'])
