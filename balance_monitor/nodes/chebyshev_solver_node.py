# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
chebyshev_solver computes the CoM target and the guaranteed CoM radius of each contact set.

Subscribes ``contacts`` and ``com`` (the measured CoM: the target is the near-optimal CoM
closest to it) and ``robot_description`` (its mass counts while the ``mass`` parameter is 0). On
every contact set (with ``max_solve_rate``, at most that often, unless the contacts changed) it
publishes ``com_target`` (PointStamped, the contacts' stamp),
``chebyshev/radius`` (r [N]) and ``chebyshev/com_radius`` (r_com [m], 0 when no guarantee
holds). An infeasible set publishes both radii as 0 and no target. The work is
:class:`balance_monitor.pipeline.solver_stage.SolverStage`'s.
"""

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.nodes.base import BalanceNode, command_line, run
from balance_monitor.params.specs import SOLVER_PARAMETERS, stage_values
from balance_monitor.pipeline.routes import routes
from balance_monitor.pipeline.solver_stage import build_solver_stage


class ChebyshevSolverNode(BalanceNode):
    """
    The Chebyshev solver node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, **kwargs):
        """Declare parameters, create the solver and subscribe."""
        super().__init__('chebyshev_solver', **kwargs)
        self.declare_specs(SOLVER_PARAMETERS)
        self.stage = build_solver_stage(self.factory, self.lookup())
        self.advertise_outputs()
        self.subscribe_routes(routes(()))
        self.watch_parameters()

    def check_parameters(self, lookup) -> None:
        """Validate the top-level values."""
        stage_values(SOLVER_PARAMETERS, lookup)

    def apply_parameters(self) -> None:
        """Take a new radius tolerance, mass, gravity, solve rate or contact tolerance."""
        self.stage.solver = ChebyshevSolver(self.value('solver'), self.value('radius_tolerance'))
        self.stage.set_weight(self.value('mass'), self.value('gravity'))
        self.stage.solve_rate.max_rate_hz = self.value('max_solve_rate')
        self.stage.contact_tolerance = self.value('contact_tolerance')


def main(args=None) -> int:
    """Run the Chebyshev solver."""
    command_line('chebyshev_solver', __doc__, args)
    return run(lambda: [ChebyshevSolverNode()], 'chebyshev_solver', args)
