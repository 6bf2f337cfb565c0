# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The three stages wired as the live nodes are, without DDS: deterministic, in recorded order.

An input message goes to the stage that subscribes to its topic (the table of
:mod:`balance_monitor.pipeline.routes`); every output goes, in order of
publication (breadth first), to the stages that subscribe to it, as it would over DDS. The
replay feeds recordings through it; the nodes use the same stages one by one. A pipeline may
run some of the stages only: the replay runs the estimator in one process and the solver and
the region in another, and hands the estimator's outputs on in the order it published them.
"""

from collections import deque
from dataclasses import dataclass
import functools
from typing import Any, Callable, Collection, Dict, Iterable, List, Mapping, Sequence, Tuple

from balance_monitor.core.errors import InputError
from balance_monitor.params.specs import STAGE_NAMES
from balance_monitor.params.topic_names import INPUT_TOPICS, OUTPUT_TOPICS
from balance_monitor.pipeline.estimator_stage import build_estimator_stage
from balance_monitor.pipeline.region_stage import build_region_stage
from balance_monitor.pipeline.routes import Route, routes
from balance_monitor.pipeline.solver_stage import build_solver_stage
from balance_monitor.pipeline.stage import Output, Stage
from msg_conversions.factory import MessageFactory


@dataclass(frozen=True)
class Rejection:
    """
    An input dropped by a stage.

    :ivar stage: ``contact_estimator``, ``chebyshev_solver`` or ``balance_region``.
    :ivar topic: the input's topic.
    :ivar reason: why.
    """

    stage: str
    topic: str
    reason: str


class Pipeline:
    """
    contact_estimator, chebyshev_solver and balance_region in one process.

    :param factory: builds the output messages (rosbags for the replay).
    :param parameters: each node's parameters by node name (``contact_estimator`` …), each a
        ``name -> value`` mapping as the node gets from its parameter file; unset: default.
    :param running: the stages fed here (all are built; the others' inputs are ignored).
    :raises ConfigError: an invalid parameter.
    """

    def __init__(self, factory: MessageFactory, parameters: Mapping[str, Mapping[str, Any]],
                 running: Collection[str] = STAGE_NAMES):
        """Build the stages and their subscriptions."""
        self.estimator = build_estimator_stage(factory,
                                               parameters['contact_estimator'].__getitem__)
        self.solver = build_solver_stage(factory, parameters['chebyshev_solver'].__getitem__)
        self.region = build_region_stage(factory, parameters['balance_region'].__getitem__)
        self.stages: Dict[str, Stage] = {'contact_estimator': self.estimator,
                                         'chebyshev_solver': self.solver,
                                         'balance_region': self.region}
        # The table's routes, conditions and all: a recording feeds only what it holds.
        self.table = routes(self.estimator.candidates, self.estimator.base_pose_type)
        table_routes: Dict[str, List[Tuple[str, Callable]]] = {}
        for route in self.table:
            table_routes.setdefault(route.topic, []).append((route.stage, self._handler(route)))
        # The estimator's sensor inputs, fed as the bag holds them: serialized (the stages'
        # own outputs are handed on as they were published).
        serialized = {route.topic for route in self.table
                      if route.serialized and route.topic not in OUTPUT_TOPICS}
        self.routes = table_routes
        self._running_routes = {topic: [route for route in handlers if route[0] in running]
                                for topic, handlers in table_routes.items()}
        self.serialized_topics = frozenset(serialized)
        self.rejections: List[Rejection] = []

    def _handler(self, route: Route) -> Callable:
        """Return the stage's handler of a route, which takes the message."""
        handler = getattr(self.stages[route.stage], route.handler)
        return functools.partial(handler, route.contact) if route.contact else handler

    @property
    def input_topics(self) -> Sequence[str]:
        """Return the topics the pipeline reads (wrench topics included)."""
        return [topic for topic in self.routes if topic in INPUT_TOPICS
                or topic not in OUTPUT_TOPICS]

    def take_rejections(self) -> List[Rejection]:
        """Return the inputs dropped since the last call, and forget them."""
        rejections, self.rejections = self.rejections, []
        return rejections

    def runs_on(self, topic: str) -> bool:
        """Whether a stage fed here subscribes to ``topic``."""
        return bool(self._running_routes.get(topic))

    def feed(self, topic: str, message, upstream: Iterable[Output] = ()) -> List[Output]:
        """
        Process one input message; return every output it caused, in publication order.

        :param message: CDR bytes on :attr:`serialized_topics`, a message object otherwise.
        :param upstream: what the stages run elsewhere published on this message, in order:
            delivered after it, as they would be (not returned again).
        """
        outputs: List[Output] = []
        pending = deque([(topic, message), *upstream])
        while pending:
            current_topic, current = pending.popleft()
            for stage_name, handler in self._running_routes.get(current_topic, ()):
                try:
                    produced = handler(current)
                except InputError as error:
                    self.stages[stage_name].reject(error)
                    self.rejections.append(Rejection(stage_name, current_topic, str(error)))
                    continue
                outputs.extend(produced)
                pending.extend(produced)
        return outputs
