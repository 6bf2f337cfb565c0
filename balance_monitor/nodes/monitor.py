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

import sys

from balance_monitor.nodes.balance_region_node import BalanceRegionNode
from balance_monitor.nodes.base import STARTUP_ERRORS
from balance_monitor.nodes.chebyshev_solver_node import ChebyshevSolverNode
from balance_monitor.nodes.contact_estimator_node import ContactEstimatorNode
from balance_monitor.nodes.local_bus import LocalBus
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor

NODE_CLASSES = (ContactEstimatorNode, ChebyshevSolverNode, BalanceRegionNode)


def main(args=None) -> int:
    """Run the three nodes in this process; return 2 when one cannot start."""
    rclpy.init(args=args)
    nodes = []
    executor = EventsExecutor()
    bus = LocalBus()
    try:
        for node_class in NODE_CLASSES:
            nodes.append(node_class(bus=bus))
            executor.add_node(nodes[-1])
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.5)
    except STARTUP_ERRORS as error:
        print(f'monitor: cannot start: {error}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
