# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The bag of a simulation (``balance-monitor sim -o OUT``): its inputs and the stages' outputs.

One rosbag2 folder (MCAP by default, rosbags' writer): the simulated sensors and
``robot_description`` (latched), ``com_commanded`` and ``/clock``; every output the stages
published, under the names the nodes publish them (those of the replay's output); and the
ground-truth fall on ``sim/fall`` (std_msgs/String, JSON, latched). Topics are written under
full names (``/joint_states``), as ``ros2 bag record`` does, and the log time of every message
is its stamp (simulated time, t = 0 at the end of settling), so ``balance-monitor replay OUT``
replays it, its times those of the simulation. The bag is written under a temporary name and
appears only when it is whole (:func:`~balance_monitor.bag.files.written_whole`).
"""

import contextlib
from pathlib import Path
from typing import Dict, Iterator, Sequence, Tuple

from balance_monitor.bag.files import offered_qos, open_rosbag2, written_whole
from balance_monitor.bag.replay import OUTPUT_TYPES
from msg_conversions.serialized import read_float64
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

# Topics a late subscriber still gets (transient local, depth 1).
LATCHED_TOPICS = ('robot_description', 'region/polygon', 'sim/fall')
STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}


def jazzy_typestore():
    """Return rosbags' typestore of ROS 2 Jazzy's messages (those of the bag and the stages)."""
    return get_typestore(Stores.ROS2_JAZZY)


def full_name(topic: str) -> str:
    """Return a relative topic's full name in the root namespace (``/joint_states``)."""
    return topic if topic.startswith('/') else '/' + topic


class SimBag:
    """
    A bag being written: a connection per topic, made at its first message.

    :param writer: an open rosbags writer.
    :param typestore: the message types (rosbags' Jazzy store).
    """

    def __init__(self, writer: Writer, typestore):
        """Keep the writer."""
        self.writer = writer
        self.typestore = typestore
        self._connections: Dict[str, Tuple[object, str]] = {}
        self.counts: Dict[str, int] = {}

    def _connection(self, topic: str, msgtype: str):
        known = self._connections.get(topic)
        if known is None:
            connection = self.writer.add_connection(
                full_name(topic), msgtype, typestore=self.typestore,
                offered_qos_profiles=[offered_qos(topic in LATCHED_TOPICS)])
            known = self._connections[topic] = (connection, msgtype)
        elif known[1] != msgtype:
            raise ValueError(f'{topic}: written as {known[1]}, now given a {msgtype}')
        return known[0]

    def write_input(self, topic: str, msgtype: str, time_ns: int, data) -> None:
        """Write one message (CDR bytes or a rosbags message) at a log time [ns]."""
        if not isinstance(data, (bytes, memoryview)):
            data = self.typestore.serialize_cdr(data, msgtype)
        self.writer.write(self._connection(topic, msgtype), time_ns, data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def write_outputs(self, time_ns: int, outputs: Sequence[Tuple[str, object]]) -> None:
        """Write the stages' outputs (CDR bytes or rosbags messages) at a log time [ns]."""
        for topic, message in outputs:
            self.write_input(topic, OUTPUT_TYPES[topic], time_ns, message)


@contextlib.contextmanager
def sim_bag(out: Path, typestore, storage: str = 'mcap') -> Iterator[SimBag]:
    """
    Open the bag folder ``out`` for writing; it appears when the block ends without error.

    :param out: the folder to create (must not exist).
    :param typestore: the message types.
    :param storage: ``mcap`` or ``sqlite3``.
    :raises FileExistsError: ``out`` exists.
    """
    out = Path(out)
    if out.exists():
        raise FileExistsError(f'{out}: already exists (never overwritten)')
    with written_whole(out) as partial:
        writer = Writer(partial, version=9, storage_plugin=STORAGES[storage])
        writer.open()
        try:
            yield SimBag(writer, typestore)
        finally:
            writer.close()


def margins_by_log_time(bag: Path) -> Dict[int, float]:
    """Return a simulation bag's ``region/margin`` by log time, its frame's stamp [ns] [m]."""
    reader = open_rosbag2(bag, jazzy_typestore())
    try:
        connections = [connection for connection in reader.connections
                       if connection.topic == '/region/margin']
        return {time_ns: read_float64(raw, 'region/margin')
                for _, time_ns, raw in reader.messages(connections=connections)}
    finally:
        reader.close()
