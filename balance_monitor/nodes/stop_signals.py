# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""SIGINT and SIGTERM as a request to stop, read between callbacks, or as an interrupt."""

import contextlib
import signal


@contextlib.contextmanager
def stop_requests():
    """
    Turn SIGINT and SIGTERM into a request to stop, read between callbacks.

    rclpy's own handlers shut the context down at once and raise KeyboardInterrupt wherever
    the main thread is: in a busy node, inside a callback, which the executor then reports as
    a FATAL exception with its traceback. A request lets the callback finish first; the
    previous handlers are restored on leaving.

    :return: (as the context) a callable telling whether a stop was requested.
    """
    requested = []
    previous = {number: signal.signal(number, lambda signum, frame: requested.append(signum))
                for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield lambda: bool(requested)
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, as Python raises KeyboardInterrupt at SIGINT."""


@contextlib.contextmanager
def sigterm_as_interrupt():
    """
    Raise :class:`Terminated` at SIGTERM (a batch system's time limit, ``kill``).

    Python's default ends the process at once, with no clean-up: a command's temporary
    output and the processes it started stay behind. The previous handler is restored on
    leaving.
    """
    def raise_terminated(signum, frame):
        raise Terminated

    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
