# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The package's errors, one hierarchy, and the exit codes its commands map them to.

Every error the package raises on purpose derives from :class:`BalanceMonitorError`; those of
a bad input (a file, a message, a parameter) are also ``ValueError``. Modules define their own
subclasses next to the code that raises them.
"""

# Commands' exit codes. analyze, check-config: the set balances no CoM (or the solver failed
# to say); every command: 2 for a bad input.
EXIT_NOT_BALANCED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130   # 128 + SIGINT, as shells report a Ctrl-C
EXIT_TERMINATED = 143   # 128 + SIGTERM
EXIT_BROKEN_PIPE = 141   # 128 + SIGPIPE: the output's reader closed it


class BalanceMonitorError(Exception):
    """The base of every error the package raises on purpose."""


class InputError(BalanceMonitorError, ValueError):
    """An input message or reading is unusable: it is dropped; the text names what and why."""
