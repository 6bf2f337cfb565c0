# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A stage's health, as its node reports it on /diagnostics (diagnostic_msgs levels).

A stage's :class:`Health` says how its last input went; :class:`DroppedInputs` adds what it
dropped since the last report, which the next good input would otherwise hide.
"""

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Dict, Mapping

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


@dataclass
class DroppedInputs:
    """
    The inputs a node dropped, in all and since its last health report.

    At 500 Hz a rejected message is followed by good ones within milliseconds, and the stage's
    health says OK again long before the next report: the report says what was dropped.

    :ivar rejected_total: inputs rejected as unusable (NaN, wrong sizes, unknown names ...).
    :ivar failed_total: inputs dropped because handling them raised an unexpected error (a
        defect of the package: the node goes on with the next input).
    :ivar rejected: rejected since the last report.
    :ivar failed: failed since the last report.
    :ivar last_rejection: why the last rejected input was rejected.
    :ivar last_failure: where and how the last failed input failed.
    """

    rejected_total: int = 0
    failed_total: int = 0
    rejected: int = 0
    failed: int = 0
    last_rejection: str = ''
    last_failure: str = ''

    def reject(self, reason: str) -> None:
        """Count a rejected input."""
        self.rejected += 1
        self.rejected_total += 1
        self.last_rejection = reason

    def fail(self, reason: str) -> None:
        """Count an input dropped by an unexpected error."""
        self.failed += 1
        self.failed_total += 1
        self.last_failure = reason

    def report(self, health: Health, rejected_latched: Mapping[str, str] = MappingProxyType({})
               ) -> Health:
        """
        Return the health to publish for the period now ending, and start the next period.

        A failure makes it ERROR; a rejection makes an OK health WARN (a stage that is not OK
        already says something more pressing). The totals are added to the values.

        :param rejected_latched: latched inputs rejected and not replaced by a valid one yet,
            topic -> why (see :attr:`Stage.rejected_latched`): each stays in the report, as
            ``rejected_<topic>`` and in the message, at WARN at least, however many good
            inputs of other topics came since.
        """
        level, message = health.level, health.message
        if self.failed:
            level = ERROR
            message = (f'{self.failed} input(s) dropped by an internal error since the last '
                       f'report (a defect: please report it); the last: {self.last_failure}')
        elif self.rejected and level == OK:
            level = WARN
            message = (f'{self.rejected} input(s) rejected since the last report; the last: '
                       f'{self.last_rejection}')
        self.rejected = self.failed = 0
        values = {**health.values, 'rejected_inputs': str(self.rejected_total),
                  'internal_errors': str(self.failed_total)}
        for topic, reason in rejected_latched.items():
            values[f'rejected_{topic}'] = reason
            level = WARN if level == OK else level
            if reason not in message:
                message = f'{message}; {topic} rejected: {reason} (until a valid one comes)'
        return Health(level, message, values)
