# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Node health as a diagnostic_msgs/DiagnosticArray (one status per node, on /diagnostics).

The health itself is :class:`balance_monitor.pipeline.health.Health`: anything with a
``level``, a ``message`` and ``values`` is written here.
"""

from typing import Dict, Mapping, Sequence

from msg_conversions.common import header, Stamp
from msg_conversions.factory import MessageFactory

# Values ``handler_cpu_us.<topic>``: a node's CPU time in an input's handler [µs a message].
HANDLER_CPU_PREFIX = 'handler_cpu_us.'


def handler_cpu_values(handler_cpu_ns: Mapping[str, Sequence[int]]) -> Dict[str, str]:
    """
    Return the diagnostic values of handlers' CPU times.

    :param handler_cpu_ns: input topic -> (messages, CPU time of their handler [ns]).
    :return: ``handler_cpu_us.<topic>`` -> µs a message, by topic name.
    """
    return {HANDLER_CPU_PREFIX + topic: f'{cpu_ns / messages * 1e-3:.1f}'
            for topic, (messages, cpu_ns) in sorted(handler_cpu_ns.items())}


def read_handler_cpu_us(status) -> Dict[str, float]:
    """Return a DiagnosticStatus's handler CPU times, input topic -> µs a message (or none)."""
    return {value.key.removeprefix(HANDLER_CPU_PREFIX): float(value.value)
            for value in status.values if value.key.startswith(HANDLER_CPU_PREFIX)}


def diagnostic_array(factory: MessageFactory, stamp: Stamp, node_name: str, hardware_id: str,
                     health):
    """Return the DiagnosticArray of one node's health."""
    values = [factory.make('diagnostic_msgs/msg/KeyValue', key=key, value=value)
              for key, value in health.values.items()]
    status = factory.make('diagnostic_msgs/msg/DiagnosticStatus', level=factory.byte(health.level),
                          name=node_name, message=health.message, hardware_id=hardware_id,
                          values=values)
    return factory.make('diagnostic_msgs/msg/DiagnosticArray', header=header(factory, stamp, ''),
                        status=[status])
