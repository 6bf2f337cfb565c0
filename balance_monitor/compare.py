# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Do the live nodes and the offline replay agree? Compare their ``region/margin`` streams.

``region/margin`` is an unstamped Float64, and a live run over DDS may drop messages, so the
streams are aligned in time through ``com`` (stamped with the input's stamp): the median of
receive time minus stamp maps each live margin to the recording's clock. Each live margin is
then matched to the offline margin nearest in value within ``window_s`` of that time. The same
inputs through the same stages give the same margin; live and offline may differ only where
the live graph handled two topics in another order (a polygon update one frame late).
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


def compare_margins(live_bag: Path, offline_bag: Path, tolerance_m: float = 1e-6,
                    window_s: float = WINDOW_S) -> Agreement:
    """
    Compare the live and offline ``region/margin`` streams.

    :param live_bag: what ``record`` wrote (receive times; ``com`` and ``region/margin``).
    :param offline_bag: what ``replay`` wrote (input log times).
    :param tolerance_m: margins closer than this agree [m].
    :param window_s: how far in time a match is looked for [s].
    """
    coms = _read(live_bag, 'com')
    if not coms:
        return Agreement(0, 0, 0.0, float('inf'), tolerance_m)
    offset_ns = float(np.median([time_ns - (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
                                 for time_ns, m in coms]))
    offline = _read(offline_bag, 'region/margin')
    offline_times = np.array([time_ns for time_ns, _ in offline], dtype=float)
    offline_values = np.array([m.data for _, m in offline])
    differences = []
    for time_ns, message in _read(live_bag, 'region/margin'):
        expected = time_ns - offset_ns
        window = np.searchsorted(offline_times, [expected - window_s * 1e9,
                                                 expected + window_s * 1e9])
        candidates = offline_values[window[0]:window[1]]
        if len(candidates):
            differences.append(float(np.min(np.abs(candidates - message.data))))
        else:
            differences.append(float('inf'))
    values = np.array(differences)
    return Agreement(len(values), len(offline_values),
                     float(np.mean(values <= tolerance_m)) if len(values) else 0.0,
                     float(values.max()) if len(values) else float('inf'), tolerance_m)
