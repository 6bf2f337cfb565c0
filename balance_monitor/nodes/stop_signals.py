# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
SIGINT and SIGTERM as a request to stop, read between callbacks, or as an interrupt.

Also how the worker processes the package forks (the replay's estimator, the simulation's
physics) take them, and the CPUs that decide whether to fork.
"""

import contextlib
import os
import signal

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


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


def start_with_stop_signals_blocked(process) -> None:
    """
    Start a forked process with SIGINT and SIGTERM blocked; they wait until it takes them.

    A Ctrl-C between the fork and the child's :func:`take_stop_signals_in_child` raised
    KeyboardInterrupt in the child, with a traceback.
    """
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        process.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def take_stop_signals_in_child() -> None:
    """
    In a forked worker: ignore SIGINT, take SIGTERM's default action, then unblock both.

    Ctrl-C reaches the whole process group: the parent handles it and ends the worker with
    SIGTERM (its default action: no traceback).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)


def usable_cpus() -> int:
    """Return the CPUs this process may run on (all of the machine's where that is unknown)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not Linux
        return os.cpu_count() or 1
