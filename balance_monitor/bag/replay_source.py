# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The first half of a replay: the bag read in recorded order and the contact estimator run on it.

The estimator depends on nothing the other stages publish, so the replay runs it apart: in a
second process when the machine has two CPUs or more, in the same one otherwise. Either way
the replay gets an :class:`EstimatedInput` for each bag message that matters to it, in order,
with what the estimator published on it, serialized, and hands those to the solver and the
region as the pipeline would (see :meth:`balance_monitor.pipeline.pipeline.Pipeline.feed`): the
outputs are the same whichever way it runs.
"""

import copy
import multiprocessing
from pathlib import Path
import traceback
from typing import Collection, Iterator, List, Mapping, NamedTuple, Optional, Tuple

from balance_monitor.bag.files import CORRUPT, open_rosbag2, UnreadableRecording
from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.nodes.stop_signals import (start_with_stop_signals_blocked,
                                                take_stop_signals_in_child, usable_cpus)
from balance_monitor.pipeline.health import Health
from balance_monitor.pipeline.pipeline import Pipeline, Rejection
from msg_conversions.factory import RosbagsFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

DIAGNOSTICS_PERIOD_NS = 10**9
ESTIMATOR = 'contact_estimator'
# Messages sent to the replay together: fewer, larger sends cost the two processes less.
BATCH_SIZE = 128


class ReplayError(BalanceMonitorError, ValueError):
    """The replay cannot run; the message is one line naming what is wrong."""


class EstimatedInput(NamedTuple):
    """
    One bag message after the estimator.

    Messages that leave nothing for the replay (most sensor readings) are not passed on.

    :ivar time_ns: its log time [ns].
    :ivar topic: its topic, as the pipeline names it (``joint_states``, a wrench topic).
    :ivar data: its bytes when a stage of the replay subscribes to it too, else None.
    :ivar outputs: what the estimator published on it: (topic, CDR bytes), in order.
    :ivar rejections: the estimator's rejections of it.
    :ivar health: the estimator's health when /diagnostics are due after it (at the first
        message, then once a second of bag time), else None.
    """

    time_ns: int
    topic: str
    data: Optional[bytes]
    outputs: List[Tuple[str, bytes]]
    rejections: List[Rejection]
    health: Optional[Health]


def corrupt_recording(bag: Path, error: Exception) -> ReplayError:
    """Return the error of a bag that rosbags could open but not read through."""
    return ReplayError(f'{bag}: corrupt or truncated recording ({type(error).__name__}: {error})')


def open_bag(bag: Path, typestore) -> AnyReader:
    """Open a rosbag2 with rosbags; raise :class:`ReplayError` if it cannot be read."""
    try:
        return open_rosbag2(bag, typestore)
    except UnreadableRecording as error:
        raise ReplayError(str(error)) from None


def estimated_inputs(bag: Path, topics: Mapping[int, str], parameters: dict,
                     forwarded: Collection[str],
                     window_ns: Optional[Tuple[int, int]] = None) -> Iterator[EstimatedInput]:
    """
    Read the bag's messages on some connections and run the estimator on them.

    :param topics: the connections to read, by id (rosbags numbers them the same way each
        time the bag is opened), each with the pipeline's name of its topic.
    :param parameters: each node's parameters, by node name (see :class:`Pipeline`).
    :param forwarded: the topics another stage subscribes to: their messages are passed on.
    :param window_ns: (start, stop) log times [ns]: only the messages from start to before
        stop, as nodes started at start and stopped at stop would get them: the last
        ``robot_description`` before start first, at start (it is latched), and no other
        earlier message. None: every message.
    :raises ReplayError: the bag is corrupt or truncated.
    """
    typestore = get_typestore(Stores.ROS2_JAZZY)
    reader = open_bag(bag, typestore)
    try:
        pipeline = Pipeline(RosbagsFactory(typestore), parameters, (ESTIMATOR,))
        serialized, estimator = pipeline.serialized_topics, pipeline.estimator
        next_diagnostics_ns = reader.start_time   # at the first message, then once a second
        wanted = [connection for connection in reader.connections
                  if connection.id in topics]
        for connection, time_ns, raw in _window(reader, wanted, topics, window_ns):
            topic = topics[connection.id]
            outputs = []
            if pipeline.runs_on(topic):   # the estimator's outputs are all CDR bytes
                message = raw if topic in serialized else reader.deserialize(
                    raw, connection.msgtype)
                outputs = pipeline.feed(topic, message)
            health = None
            if time_ns >= next_diagnostics_ns:
                health = copy.deepcopy(estimator.health)
                next_diagnostics_ns = time_ns + DIAGNOSTICS_PERIOD_NS
            rejections = pipeline.take_rejections()   # a long, bad recording piles none up
            if outputs or rejections or health is not None or topic in forwarded:
                yield EstimatedInput(time_ns, topic, bytes(raw) if topic in forwarded else None,
                                     outputs, rejections, health)
    except CORRUPT as error:
        raise corrupt_recording(bag, error) from None
    finally:
        reader.close()


def _window(reader: AnyReader, connections: list, topics: Mapping[int, str],
            window_ns: Optional[Tuple[int, int]]) -> Iterator[tuple]:
    """Return the messages a replay of ``window_ns`` reads (see :func:`estimated_inputs`)."""
    if window_ns is None:
        yield from reader.messages(connections=connections)
        return
    start_ns, stop_ns = window_ns
    latched = [connection for connection in connections
               if topics[connection.id] == 'robot_description']
    last = None
    if latched:   # rosbags reads every connection for none
        for last in reader.messages(connections=latched, stop=start_ns):
            pass
    if last is not None:   # received as the nodes start
        yield last[0], start_ns, last[2]
    yield from reader.messages(connections=connections, start=start_ns, stop=stop_ns)


def _produce(connection, replay_end, arguments: tuple) -> None:
    """
    Send the estimated inputs in batches, then None; or (kind, text) and stop.

    :param connection: the sending end of the pipe.
    :param replay_end: the receiving end, inherited from the replay: closed here, so that a
        replay that is gone (killed) breaks the pipe and this process ends.
    """
    replay_end.close()
    take_stop_signals_in_child()
    try:
        batch = []
        for item in estimated_inputs(*arguments):
            batch.append(item)
            if len(batch) == BATCH_SIZE:
                connection.send(batch)
                batch = []
        connection.send(batch)
        connection.send(None)
    except (BrokenPipeError, ConnectionResetError):   # the replay is gone: nobody to tell
        pass
    except ReplayError as error:   # bad input: one line for the user
        connection.send((ReplayError, str(error)))
    except Exception:   # a defect: raised in the replay with where it happened
        connection.send((RuntimeError,
                         f'the estimator process failed:\n{traceback.format_exc()}'))
    finally:
        connection.close()


def _from_process(arguments: tuple) -> Iterator[EstimatedInput]:
    """Run :func:`estimated_inputs` in a forked process and yield what it sends."""
    context = multiprocessing.get_context('fork')
    receiving, sending = context.Pipe(duplex=False)
    process = context.Process(target=_produce, args=(sending, receiving, arguments),
                              daemon=True)
    start_with_stop_signals_blocked(process)
    sending.close()
    try:
        while True:
            try:
                batch = receiving.recv()
            except EOFError:
                process.join()
                raise RuntimeError('the estimator process ended without a word (exit code '
                                   f'{process.exitcode})') from None
            if batch is None:
                return
            if isinstance(batch, tuple):
                error, text = batch
                raise error(text)
            yield from batch
    finally:
        receiving.close()
        if process.is_alive():
            process.terminate()
        process.join()


def run_estimator(bag: Path, topics: Mapping[int, str], parameters: dict,
                  forwarded: Collection[str], parallel: Optional[bool] = None,
                  window_ns: Optional[Tuple[int, int]] = None) -> Iterator[EstimatedInput]:
    """
    Return :func:`estimated_inputs`, computed in a second process or in this one.

    The process is forked when the iteration starts (so it begins with what this one has
    imported) and is ended when the iteration ends, however it ends.

    :param parallel: use a second process; None: when this one may run on two CPUs or more.
    :param window_ns: the messages to read (see :func:`estimated_inputs`); None: all.
    """
    arguments = (bag, dict(topics), parameters, frozenset(forwarded), window_ns)
    if parallel is None:
        parallel = usable_cpus() >= 2
    if parallel and 'fork' in multiprocessing.get_all_start_methods():
        return _from_process(arguments)
    return estimated_inputs(*arguments)
