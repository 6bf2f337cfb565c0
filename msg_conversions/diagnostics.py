# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Node health as a diagnostic_msgs/DiagnosticArray (one status per node, on /diagnostics)."""

from dataclasses import dataclass, field
from typing import Dict

from msg_conversions.common import header, Stamp
from msg_conversions.factory import MessageFactory

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}


@dataclass
class Health:
    """
    One node's health.

    :ivar level: OK, WARN, ERROR or STALE.
    :ivar message: the reason, in words.
    :ivar values: key figures (radius, margin, solve time ...), already formatted.
    """

    level: int = STALE
    message: str = 'waiting for input'
    values: Dict[str, str] = field(default_factory=dict)

    def update(self, level: int, message: str) -> None:
        """Set level and reason."""
        self.level = level
        self.message = message


def diagnostic_array(factory: MessageFactory, stamp: Stamp, node_name: str, hardware_id: str,
                     health: Health):
    """Return the DiagnosticArray of one node's health."""
    values = [factory.make('diagnostic_msgs/msg/KeyValue', key=key, value=value)
              for key, value in health.values.items()]
    status = factory.make('diagnostic_msgs/msg/DiagnosticStatus', level=factory.byte(health.level),
                          name=node_name, message=health.message, hardware_id=hardware_id,
                          values=values)
    return factory.make('diagnostic_msgs/msg/DiagnosticArray', header=header(factory, stamp, ''),
                        status=[status])
