# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
monitor runs the three nodes in one process, on one single-threaded executor.

Same topics, parameters and behaviour as the three executables. Between the three, outputs go
straight from node to node (:class:`~balance_monitor.nodes.local_bus.LocalBus`, in the order the
offline replay uses) as well as over DDS for everyone else: no DDS round trip inside the
process (lowest latency). The topics so handed on (``contacts``, ``com``, ``com_target``,
``chebyshev/com_radius``: :func:`~balance_monitor.pipeline.routes.in_process_topics`) have no
subscription of these nodes in the graph, and a publisher of them in another process is not
heard. ``--without STAGE`` leaves a node out (a contact estimator of one's own): the others
then subscribe over DDS to what it would have published. Parameters go to each node by its
name (``contact_estimator``, ``chebyshev_solver``, ``balance_region``) or to all with ``/**``.
A node-name remapping for the whole process (``-r __node:=NAME``) names the nodes
``NAME_contact_estimator``, ``NAME_chebyshev_solver`` and ``NAME_balance_region``; one for a
node (``-r contact_estimator:__node:=NAME``) names that node.
"""

import re
import sys
from typing import Dict, Iterator, Optional, Sequence

from balance_monitor.nodes.balance_region_node import BalanceRegionNode
from balance_monitor.nodes.base import BalanceNode, command_line, run, split_ros_arguments
from balance_monitor.nodes.chebyshev_solver_node import ChebyshevSolverNode
from balance_monitor.nodes.contact_estimator_node import ContactEstimatorNode
from balance_monitor.nodes.local_bus import LocalBus
from balance_monitor.params.specs import STAGE_NAMES

NODE_CLASSES = (ContactEstimatorNode, ChebyshevSolverNode, BalanceRegionNode)
# A node-name remapping rule of rcl: [node:]__node:=name (or __name).
_NODE_RULE = re.compile(r'(?:(?P<node>[^:]+):)?(?:__node|__name):=(?P<name>.+)')


def node_renames(args: Sequence[str]) -> Dict[str, str]:
    """
    Return the name each node of the process gets, by stage, when a remapping renames all.

    rcl gives a global ``-r __node:=NAME`` to every node of the process: three nodes of one
    name. Such a name becomes a prefix (``NAME_contact_estimator``); a node's own rule
    (``-r contact_estimator:__node:=OTHER``) still names that node. Without a global rule:
    nothing (rcl applies the per-node rules itself).

    :param args: the command line (its ``--ros-args`` sections are read).
    """
    everyone: Optional[str] = None
    own: Dict[str, str] = {}
    for flag, value in split_ros_arguments(args)[1]:
        rule = _NODE_RULE.fullmatch(value) if flag in ('-r', '--remap') else None
        if rule is None:
            continue
        if rule['node'] is None:
            everyone = rule['name'] if everyone is None else everyone   # rcl: first wins
        else:
            own.setdefault(rule['node'], rule['name'])
    if everyone is None:
        return {}
    return {stage: own.get(stage, f'{everyone}_{stage}') for stage in STAGE_NAMES}


def _options(parser) -> None:
    parser.add_argument('--without', action='append', default=[], choices=STAGE_NAMES,
                        metavar='STAGE',
                        help='leave this node out (repeatable: contact_estimator, '
                        'chebyshev_solver or balance_region); the others subscribe over DDS '
                        'to what it would publish, from a node of your own')


def main(args=None) -> int:
    """Run the three nodes (those not left out) in this process; return 2 when one cannot."""
    options = command_line('monitor', __doc__, args, _options, epilog=(
        'Between its nodes, monitor hands contacts, com, com_target and chebyshev/com_radius '
        'on in the process, not over DDS: a publisher of them elsewhere is not heard unless '
        'the node that publishes them here is left out with --without. -r __node:=NAME names '
        'the nodes NAME_contact_estimator and so on; -r contact_estimator:__node:=NAME names '
        'one.'))
    running = [node_class for node_class, stage in zip(NODE_CLASSES, STAGE_NAMES)
               if stage not in options.without]
    if not running:
        print('monitor: --without leaves no node to run', file=sys.stderr)
        return 2
    renames = node_renames(sys.argv[1:] if args is None else args)
    bus = LocalBus()

    def make_nodes() -> Iterator[BalanceNode]:
        for node_class in running:
            stage = STAGE_NAMES[NODE_CLASSES.index(node_class)]
            # A rule of the node's own comes before the process's (rcl reads its local
            # arguments first).
            extra = {'cli_args': ['--ros-args', '-r', f'__node:={renames[stage]}']} \
                if renames else {}
            yield node_class(bus=bus, **extra)
    return run(make_nodes, 'monitor', args)
