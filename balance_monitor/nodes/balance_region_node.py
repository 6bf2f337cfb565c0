# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
balance_region publishes the static-equilibrium polygon, the CoM margins and RViz markers.

Subscribes ``contacts`` (the polygon is recomputed only when the set changes beyond
``contact_tolerance``), ``com`` (``region/margin`` on every message), ``com_target`` and
``chebyshev/com_radius`` (``region/target_margin``), ``com_commanded`` (drawn, and
``region/commanded_margin``) and
``robot_description`` (its mass counts while ``mass`` is 0). Publishes ``region/polygon``
(PolygonStamped, transient-local), the margins (Float64 [m], positive inside) and
``region/markers`` at most at ``markers_rate``. The work is
:class:`balance_monitor.pipeline.region_stage.RegionStage`'s.
"""

from balance_monitor.nodes.base import BalanceNode, command_line, run
from balance_monitor.params.specs import REGION_PARAMETERS, stage_values
from balance_monitor.pipeline.region_stage import build_region_stage, build_region_tracker
from balance_monitor.pipeline.routes import routes


class BalanceRegionNode(BalanceNode):
    """
    The balance region node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, **kwargs):
        """Declare parameters, create the polygon computer and subscribe."""
        super().__init__('balance_region', **kwargs)
        self.declare_specs(REGION_PARAMETERS)
        self.stage = build_region_stage(self.factory, self.lookup())
        self.advertise_outputs()
        self.subscribe_routes(routes(()))
        self.watch_parameters()

    def check_parameters(self, lookup) -> None:
        """Validate the top-level values."""
        stage_values(REGION_PARAMETERS, lookup)

    def apply_parameters(self) -> None:
        """Take new values: the polygon is recomputed on the next contact set."""
        self.stage.tracker = build_region_tracker(stage_values(REGION_PARAMETERS,
                                                               self.lookup()))
        self.stage.markers_rate_hz = self.value('markers_rate')
        self.stage.input_timeout_s = self.value('input_timeout_s')
        self.stage.set_weight(self.value('mass'), self.value('gravity'))


def main(args=None) -> int:
    """Run the balance region node."""
    command_line('balance_region', __doc__, args)
    return run(lambda: [BalanceRegionNode()], 'balance_region', args)
