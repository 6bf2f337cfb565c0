# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Delivery between the nodes of one process (``monitor``) without a DDS round trip.

Every output is still published over DDS for other processes. Inside the process, a node's
output goes straight to the handlers of the other nodes that subscribe to it, breadth first in
order of publication — the order :class:`balance_monitor.pipeline.pipeline.Pipeline` uses, so
``monitor`` and the offline replay handle a frame identically. Topics are keyed by resolved name.
"""

from collections import deque
from typing import Callable, Dict, List


class LocalBus:
    """Topics produced in this process, and their local subscribers."""

    def __init__(self):
        """Start with no topic."""
        self._subscribers: Dict[str, List[Callable]] = {}
        self._pending = deque()
        self._delivering = False

    def produces(self, topic: str) -> None:
        """Note that a node of this process publishes ``topic``."""
        self._subscribers.setdefault(topic, [])

    def carries(self, topic: str) -> bool:
        """Whether ``topic`` is produced in this process."""
        return topic in self._subscribers

    def has_subscribers(self, topic: str) -> bool:
        """Whether a node of this process subscribes to ``topic``."""
        return bool(self._subscribers.get(topic))

    def subscribe(self, topic: str, deliver: Callable) -> None:
        """Call ``deliver(message)`` for each local publication on ``topic``."""
        self._subscribers[topic].append(deliver)

    def publish(self, topic: str, message) -> None:
        """Deliver a message to the local subscribers, after those already pending."""
        if topic not in self._subscribers:
            return
        self._pending.append((topic, message))
        if self._delivering:
            return
        self._delivering = True
        try:
            while self._pending:
                current, payload = self._pending.popleft()
                for deliver in self._subscribers[current]:
                    deliver(payload)
        finally:
            self._delivering = False
