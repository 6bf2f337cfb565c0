# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
chebyshev_solver: the CoM target and the guaranteed CoM radius of each contact set.

Subscribes ``contacts`` and ``com`` (the measured CoM: the target is the near-optimal CoM
closest to it) and, while the ``mass`` parameter is 0, ``robot_description``. On every contact
set it publishes ``com_target`` (PointStamped, the contacts' stamp), ``chebyshev/radius`` (r
[N]) and ``chebyshev/com_radius`` (r_com [m], 0 when no guarantee holds). An infeasible set
publishes both radii as 0 and no target.
"""

from typing import Optional

from balance_monitor.chebyshev import ChebyshevSolver, FEASIBLE
from balance_monitor.config import SOLVER_PARAMETERS, stage_values
from balance_monitor.equilibrium import EmptyContactSetError
from balance_monitor.nodes.base import BalanceNode, OUTPUT_QOS, run, SENSOR_QOS
from geometry_msgs.msg import PointStamped
from msg_conversions.common import (float64, MessageError, point_stamped, read_point,
                                    require_frame, Stamp)
from msg_conversions.contacts import contacts_from_cloud
from msg_conversions.diagnostics import ERROR, WARN
import numpy as np
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64


class ChebyshevSolverNode(BalanceNode):
    """
    The Chebyshev solver node.

    :param kwargs: passed to :class:`rclpy.node.Node`.
    """

    def __init__(self, **kwargs):
        """Declare parameters, create the solver and subscribe."""
        super().__init__('chebyshev_solver', **kwargs)
        self.declare_specs(SOLVER_PARAMETERS)
        stage_values(SOLVER_PARAMETERS, self.lookup())
        self.world_frame = self.get_parameter('world_frame').value
        self.solver = self._make_solver()
        self.reference_m: Optional[np.ndarray] = None
        self.track_mass()
        self._target = self.create_publisher(PointStamped, 'com_target', OUTPUT_QOS)
        self._radius = self.create_publisher(Float64, 'chebyshev/radius', OUTPUT_QOS)
        self._com_radius = self.create_publisher(Float64, 'chebyshev/com_radius', OUTPUT_QOS)
        self.create_subscription(PointStamped, 'com', self.on_com, SENSOR_QOS)
        self.create_subscription(PointCloud2, 'contacts', self.on_contacts, SENSOR_QOS)
        self.watch_parameters()

    def _make_solver(self) -> ChebyshevSolver:
        return ChebyshevSolver(self.get_parameter('solver').value,
                               self.get_parameter('radius_tolerance').value)

    def check_parameters(self, lookup) -> None:
        """Validate the top-level values."""
        stage_values(SOLVER_PARAMETERS, lookup)

    def apply_parameters(self) -> None:
        """Take a new radius tolerance or mass."""
        super().apply_parameters()
        self.solver = self._make_solver()

    def on_com(self, message: PointStamped) -> None:
        """Keep the measured CoM as the reference of the next solve."""
        try:
            require_frame(message, self.world_frame, 'com')
            self.reference_m = read_point(message, 'com')
        except MessageError as error:
            self.reject(error)

    def on_contacts(self, message: PointCloud2) -> None:
        """Solve for one contact set and publish target and radii."""
        stamp = Stamp.of(message)
        try:
            require_frame(message, self.world_frame, 'contacts')
            contacts, _ = contacts_from_cloud(message)
        except MessageError as error:
            self.reject(error)
            return
        weight = self.weight()
        if weight is None:
            return
        self.input_received()
        reference = self.reference_m
        if reference is None:
            reference = np.mean([contact.position_m for contact in contacts], axis=0) \
                if contacts else np.zeros(3)
        try:
            result = self.solver.solve(contacts, weight[0], weight[1], reference)
        except EmptyContactSetError as error:
            self.health.update(ERROR, str(error))
            self._publish_radii(0.0, 0.0)
            return
        self.health.values = {'status': result.status, 'radius_n': f'{result.radius_n:.3f}',
                              'com_radius_m': f'{result.r_com_m:.4f}',
                              'com_radius_bound': result.com_radius.bound,
                              'solve_time_us': f'{result.solve_time_s * 1e6:.0f}'}
        if not result.ok:
            self.health.update(ERROR, f'{result.status}: {result.message}')
            self._publish_radii(0.0, 0.0)
            return
        self._target.publish(point_stamped(self.factory, stamp, self.world_frame,
                                           result.com_target_m))
        self._publish_radii(result.radius_n, result.r_com_m)
        if result.status == FEASIBLE and result.target_is_closest:
            self.healthy(f'r = {result.radius_n:.1f} N, r_com = {result.r_com_m:.4f} m')
        else:
            self.health.update(WARN, f'{result.status}: {result.message}')

    def _publish_radii(self, radius_n: float, com_radius_m: float) -> None:
        self._radius.publish(float64(self.factory, radius_n))
        self._com_radius.publish(float64(self.factory, com_radius_m))


def main(args=None) -> int:
    """Run the Chebyshev solver."""
    return run(ChebyshevSolverNode, args)
