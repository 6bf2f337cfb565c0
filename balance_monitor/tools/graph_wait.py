# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Waiting for the nodes and a recorder to be in the DDS graph before a bag is played into them.

Processes started together (five on two cores, in the demo) come up seconds apart, and what a
publisher sends before a subscription has matched it is lost. A fixed wait is either too short
on a loaded machine or too long on a quiet one, so the demo and the tests wait for what they
can see: every subscription the nodes and the recorder make, counted in the graph by a node of
their own, then a moment more for the pairs of endpoints to match each other.
"""

import time
from typing import Callable, Collection, Dict, Mapping, Optional, Sequence

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import STAGE_NAMES
from balance_monitor.params.topic_names import resolve_topic
from balance_monitor.pipeline.routes import subscription_counts
from rclpy.node import Node

# How often the graph is looked at [s].
POLL_S = 0.05
# After the graph has every subscription: each pair of endpoints must also have matched (a
# publisher can see a subscription before the subscription sees it, and what it sends
# meanwhile is lost) [s].
SETTLE_S = 1.0


class GraphNotReady(BalanceMonitorError, RuntimeError):
    """The graph did not come together; the message says which subscriptions are missing."""


def expected_subscriptions(config, recorded: Sequence[str], one_process: bool,
                           namespace: str = '/',
                           stages: Collection[str] = STAGE_NAMES) -> Dict[str, int]:
    """
    Return, by full topic name, the subscriptions the nodes and a recorder make in the graph.

    The nodes' are their rows of the routes table (see
    :func:`balance_monitor.pipeline.routes.subscription_counts`).

    :param config: the nodes' parameter file (None: the bundled ``talos.yaml``).
    :param recorded: the topics a recorder subscribes to (relative names).
    :param one_process: the nodes run as ``monitor``: the topics between them do not go through
        DDS (see :mod:`balance_monitor.nodes.local_bus`), so they have no subscription there.
    :param namespace: the nodes' namespace, full form.
    :param stages: the nodes that run (``monitor --without`` leaves some out).
    """
    counts = subscription_counts(read_config(config, namespace), stages, one_process)
    for topic in recorded:
        counts[topic] = counts.get(topic, 0) + 1
    return {resolve_topic(topic, namespace): count for topic, count in counts.items()}


def await_subscriptions(node: Node, expected: Mapping[str, int], timeout_s: float,
                        failed: Callable[[], Optional[str]] = lambda: None,
                        settle_s: float = SETTLE_S) -> float:
    """
    Wait until the graph has the expected subscriptions, then ``settle_s`` more.

    :param node: a node of the caller's, to look at the graph with.
    :param expected: full topic name -> how many subscriptions it must have (at least).
    :param timeout_s: the longest wait for them [s].
    :param failed: says why waiting is pointless (a process that ended), or None.
    :return: how long it waited, settling included [s].
    :raises GraphNotReady: ``failed`` said so, or the time ran out: the message names the
        topics still short of subscriptions.
    """
    started = time.monotonic()
    while True:
        reason = failed()
        if reason:
            raise GraphNotReady(reason)
        found = {topic: node.count_subscribers(topic) for topic in expected}
        short = {topic: (found[topic], count) for topic, count in expected.items()
                 if found[topic] < count}
        if not short:
            break
        if time.monotonic() - started > timeout_s:
            missing = ', '.join(f'{topic} ({found} of {count})'
                                for topic, (found, count) in sorted(short.items()))
            raise GraphNotReady(f'after {timeout_s:g} s the graph still lacks subscriptions: '
                                f'{missing}')
        time.sleep(POLL_S)
    time.sleep(settle_s)
    return time.monotonic() - started
