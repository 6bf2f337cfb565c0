# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Do the live nodes and the offline replay agree? Compare their ``region/margin`` streams.

``region/margin`` is an unstamped Float64, and a live run over DDS may drop messages, so each
margin is placed on the recording's clock through ``com``, stamped with its input's stamp. A
live margin comes from the ``com`` the recorder received last before it, or from one a few
frames older (a stage that lags), whatever the live graph's delay: a start-up stall of the
whole graph does not move it. An offline margin has the stamp of the ``com`` written at its
log time. Each live margin is matched to the offline margin nearest in value stamped within
``window_s`` of its ``com``. The same inputs through the same stages give the same margin;
live and offline may differ only where the live graph handled two topics in another order (a
polygon update one frame late).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import List, Tuple

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

WINDOW_S = 0.2


@dataclass(frozen=True)
class Agreement:
    """
    How two margin streams agree.

    :ivar live_count: live margins compared.
    :ivar offline_count: offline margins.
    :ivar within_tolerance: fraction of live margins within ``tolerance_m`` of an offline one.
    :ivar max_difference_m: largest difference of a live margin to its match [m].
    :ivar tolerance_m: the tolerance [m].
    """

    live_count: int
    offline_count: int
    within_tolerance: float
    max_difference_m: float
    tolerance_m: float

    @property
    def agree(self) -> bool:
        """Whether at least 99 % of the live margins match an offline one."""
        return self.live_count > 0 and self.within_tolerance >= 0.99


def _read(bag: Path, topic: str) -> List[Tuple[int, object]]:
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([Path(bag)], default_typestore=typestore) as reader:
        connections = [c for c in reader.connections if c.topic.lstrip('/') == topic]
        return [(time_ns, reader.deserialize(raw, connection.msgtype))
                for connection, time_ns, raw in reader.messages(connections=connections)]


def _stamp_ns(message) -> int:
    return message.header.stamp.sec * 10**9 + message.header.stamp.nanosec


def compare_margins(live_bag: Path, offline_bag: Path, tolerance_m: float = 1e-6,
                    window_s: float = WINDOW_S) -> Agreement:
    """
    Compare the live and offline ``region/margin`` streams.

    :param live_bag: what ``record`` wrote (receive times; ``com`` and ``region/margin``).
    :param offline_bag: what ``replay`` wrote (input log times; ``com`` and
        ``region/margin``).
    :param tolerance_m: margins closer than this agree [m].
    :param window_s: how far from its ``com``'s stamp a match is looked for [s].
    """
    live_coms = _read(live_bag, 'com')
    if not live_coms:
        return Agreement(0, 0, 0.0, float('inf'), tolerance_m)
    received_ns = np.array([time_ns for time_ns, _ in live_coms])
    live_stamps_ns = np.array([_stamp_ns(message) for _, message in live_coms])
    offline_com_stamps_ns = {time_ns: _stamp_ns(message)
                             for time_ns, message in _read(offline_bag, 'com')}
    offline = sorted((offline_com_stamps_ns[time_ns], message.data)
                     for time_ns, message in _read(offline_bag, 'region/margin'))
    offline_stamps = np.array([stamp_ns for stamp_ns, _ in offline], dtype=np.int64)
    offline_values = np.array([value for _, value in offline])
    window_ns = round(window_s * 1e9)
    differences = []
    for time_ns, message in _read(live_bag, 'region/margin'):
        last_com = max(int(np.searchsorted(received_ns, time_ns, side='right')) - 1, 0)
        expected_ns = int(live_stamps_ns[last_com])
        first = np.searchsorted(offline_stamps, expected_ns - window_ns, side='left')
        last = np.searchsorted(offline_stamps, expected_ns + window_ns, side='right')
        candidates = offline_values[first:last]
        if len(candidates):
            differences.append(float(np.min(np.abs(candidates - message.data))))
        else:
            differences.append(float('inf'))
    values = np.array(differences)
    return Agreement(len(values), len(offline_values),
                     float(np.mean(values <= tolerance_m)) if len(values) else 0.0,
                     float(values.max()) if len(values) else float('inf'), tolerance_m)
