# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""compare_margins on synthetic live and offline streams whose true pairing is known."""

from pathlib import Path
from typing import Iterable, Tuple

from balance_monitor.bag.margin_agreement import compare_margins
import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
PERIOD_NS = 10**7   # 100 Hz
FRAMES = 200
STAMPS_NS = [1_765_000_000 * 10**9 + index * PERIOD_NS for index in range(FRAMES)]
# The margin falls 1 mm a frame (100 mm a second): a frame matched 0.5 s off is 50 mm off.
MARGINS_M = [0.1 - 0.001 * index for index in range(FRAMES)]


def write_streams(path: Path, frames: Iterable[Tuple[int, int, int, float]]) -> Path:
    """
    Write a bag of ``com`` and ``region/margin``.

    :param frames: (frame index, com log time [ns], margin log time [ns], margin [m]); the
        com of frame i is stamped ``STAMPS_NS[i]``.
    """
    types = TYPESTORE.types
    rows = []
    for index, com_ns, margin_ns, margin_m in frames:
        stamp = types['builtin_interfaces/msg/Time'](sec=STAMPS_NS[index] // 10**9,
                                                     nanosec=STAMPS_NS[index] % 10**9)
        com = types['geometry_msgs/msg/PointStamped'](
            header=types['std_msgs/msg/Header'](stamp=stamp, frame_id='world'),
            point=types['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.9))
        rows.append((com_ns, 0, 'geometry_msgs/msg/PointStamped', com))
        rows.append((margin_ns, 1, 'std_msgs/msg/Float64',
                     types['std_msgs/msg/Float64'](data=margin_m)))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = [writer.add_connection('/com', 'geometry_msgs/msg/PointStamped',
                                             typestore=TYPESTORE),
                       writer.add_connection('/region/margin', 'std_msgs/msg/Float64',
                                             typestore=TYPESTORE)]
        for time_ns, topic, msgtype, message in sorted(rows, key=lambda row: row[:2]):
            writer.write(connections[topic], time_ns, TYPESTORE.serialize_cdr(message, msgtype))
    return path


def offline_bag(path: Path) -> Path:
    """Write what the replay writes: com and margin at the input's log time (= its stamp)."""
    return write_streams(path, [(index, STAMPS_NS[index], STAMPS_NS[index], MARGINS_M[index])
                                for index in range(FRAMES)])


def live_bag(path: Path, received_ns, margins_m=MARGINS_M, frames=range(FRAMES)) -> Path:
    """Write what ``record`` writes: com at its receive time, its margin 0.1 ms later."""
    return write_streams(path, [(index, received, received + 10**5, margins_m[index])
                                for index, received in zip(frames, received_ns)])


def test_a_live_graph_stalled_at_start_agrees_with_the_replay(tmp_path):
    # The whole graph stalls 0.5 s on its first frames (cold caches, a loaded machine), then
    # catches up: the first 50 frames arrive in a burst, 0.2 ms apart, each com before its
    # margin. Aligning by the median delay put them up to 0.5 s off, where the offline
    # margins are up to 50 mm away (seen in CI: 30 mm).
    received_ns = [max(stamp_ns + 10**6, STAMPS_NS[50] + index * 2 * 10**5)
                   for index, stamp_ns in enumerate(STAMPS_NS)]
    agreement = compare_margins(live_bag(tmp_path / 'live', received_ns),
                                offline_bag(tmp_path / 'offline'), 1e-6)
    assert agreement.agree and agreement.max_difference_m == 0.0, agreement
    assert (agreement.live_count, agreement.offline_count) == (FRAMES, FRAMES)


def test_a_margin_the_replay_never_gave_is_found_with_its_difference(tmp_path):
    wrong = list(MARGINS_M)
    wrong[120] += 0.03   # frame 90's margin, outside the 0.195 s (19.5 frames) looked at
    agreement = compare_margins(
        live_bag(tmp_path / 'live', [stamp_ns + 2 * 10**6 for stamp_ns in STAMPS_NS], wrong),
        offline_bag(tmp_path / 'offline'), 1e-6, window_s=0.195)
    # The nearest offline margin in value is frame 101's, 11 mm away.
    assert np.isclose(agreement.max_difference_m, 0.011), agreement
    assert np.isclose(agreement.within_tolerance, (FRAMES - 1) / FRAMES), agreement


def test_dropped_live_margins_count_only_what_arrived(tmp_path):
    kept = [index for index in range(FRAMES) if index % 3]
    agreement = compare_margins(
        live_bag(tmp_path / 'live', [STAMPS_NS[index] + 10**6 for index in kept], frames=kept),
        offline_bag(tmp_path / 'offline'), 1e-6)
    assert (agreement.live_count, agreement.offline_count) == (len(kept), FRAMES)
    assert agreement.within_tolerance == 1.0, agreement


def test_without_a_live_com_nothing_agrees(tmp_path):
    agreement = compare_margins(live_bag(tmp_path / 'live', []),
                                offline_bag(tmp_path / 'offline'))
    assert agreement.live_count == 0 and not agreement.agree
