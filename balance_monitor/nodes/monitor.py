# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
monitor: the three nodes in one process, on one single-threaded executor.

Same topics, parameters and behaviour as the three executables. Between the three, outputs go
straight from node to node (:class:`~balance_monitor.nodes.local_bus.LocalBus`, in the order the
offline replay uses) as well as over DDS for everyone else: no DDS round trip inside the
process (lowest latency). Parameters go to each node by its name (``contact_estimator``,
``chebyshev_solver``, ``balance_region``) or to all with ``/**``.
"""

from balance_monitor.nodes.balance_region_node import BalanceRegionNode
from balance_monitor.nodes.base import run
from balance_monitor.nodes.chebyshev_solver_node import ChebyshevSolverNode
from balance_monitor.nodes.contact_estimator_node import ContactEstimatorNode
from balance_monitor.nodes.local_bus import LocalBus

NODE_CLASSES = (ContactEstimatorNode, ChebyshevSolverNode, BalanceRegionNode)


def main(args=None) -> int:
    """Run the three nodes in this process; return 2 when one cannot start."""
    bus = LocalBus()
    return run(lambda: (node_class(bus=bus) for node_class in NODE_CLASSES), 'monitor', args)
