# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Holding a stage's outputs to a largest rate, by the stamps of the inputs that cause them."""

from typing import Optional


class RateLimit:
    """
    Which inputs may give an output when outputs come at most ``max_rate_hz``.

    An input is held back when it comes sooner after the last output than the period less half
    the inputs' own interval: jittered stamps (1.9, 2.1 ms apart) then do not push an output to
    the input after the one that is due. A stamp before the last output's (a recording played
    again) starts over.

    :param max_rate_hz: largest output rate [Hz]; 0: every input gives one.
    """

    def __init__(self, max_rate_hz: float = 0.0):
        """Start with no output yet."""
        self.max_rate_hz = max_rate_hz
        self.reset()

    def reset(self) -> None:
        """Forget the inputs so far: the next one gives an output."""
        self._output_s: Optional[float] = None
        self._input_s: Optional[float] = None

    def held_back(self, stamp_s: float, due: bool = False) -> bool:
        """
        Return whether the input stamped ``stamp_s`` gives no output; note it.

        :param due: the input gives an output whatever the rate (the period starts again).
        """
        previous_s, self._input_s = self._input_s, stamp_s
        if self.max_rate_hz and self._output_s is not None and not due:
            interval_s = stamp_s - previous_s if previous_s is not None and \
                stamp_s >= previous_s else 0.0
            if 0.0 <= stamp_s - self._output_s < 1.0 / self.max_rate_hz - interval_s / 2:
                return True
        self._output_s = stamp_s
        return False
