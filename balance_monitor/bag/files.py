# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The recordings the package reads and writes: rosbag2 folders or files (MCAP or sqlite3).

rosbags opens ROS 1 bags too, but their messages are ROS 1-serialized, not the CDR that the
stages read and DDS carries: they are refused, with the command that converts them. A bag the
package writes is written under a temporary name (:func:`written_whole`), so that a failed or
interrupted run leaves none.
"""

import contextlib
from pathlib import Path
import shutil
import struct
import tempfile
from typing import Iterator

from balance_monitor.core.errors import BalanceMonitorError
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError

# What a bad bag makes rosbags raise, besides its own errors.
CORRUPT = (ReaderError, AnyReaderError, SerdeError, struct.error, EOFError, KeyError,
           IndexError, ValueError, AssertionError, OverflowError)
# The files of rosbag2's storage plugins, which rosbags also opens without their folder.
STORAGE_SUFFIXES = ('.mcap', '.db3')


def offered_qos(latched: bool, depth: int = 10) -> Qos:
    """
    Return the QoS a bag records as its publisher's: reliable, keep last.

    :param latched: transient local, depth 1 (``robot_description``, ``region/polygon``);
        else volatile, ``depth`` deep.
    """
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, 1 if latched else depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class UnreadableRecording(BalanceMonitorError, ValueError):
    """A recording cannot be read; the message is one line naming it and why."""


def open_rosbag2(bag: Path, typestore) -> AnyReader:
    """
    Open a rosbag2 recording with rosbags.

    :param typestore: the message types its connections are read with.
    :raises UnreadableRecording: no such path, a folder without ``metadata.yaml``, not a
        recording rosbags can open, or a ROS 1 bag.
    """
    bag = Path(bag)
    if not bag.exists():
        raise UnreadableRecording(f'{bag}: no such bag')
    if bag.is_dir() and not (bag / 'metadata.yaml').is_file():
        # rosbags says "Expected metadata file '<the folder>' does not exist".
        files = sorted(path.name for path in bag.iterdir() if path.suffix in STORAGE_SUFFIXES)
        hint = f' (give one of its files instead: {", ".join(files)})' if files else ''
        raise UnreadableRecording(f'{bag}: not a rosbag2 recording: a bag folder holds a '
                                  f'metadata.yaml, this one has none{hint}')
    try:
        reader = AnyReader([bag], default_typestore=typestore)
        reader.open()
    except CORRUPT + (OSError,) as error:
        raise UnreadableRecording(f'{bag}: not a readable rosbag2 recording ({error})') from None
    if not reader.is2:
        reader.close()
        converted = bag.parent / (bag.with_suffix('').name + '_ros2')
        raise UnreadableRecording(f'{bag}: a ROS 1 bag: convert it to rosbag2 first '
                                  f'(rosbags-convert --src {bag} --dst {converted}, installed '
                                  'with balance_monitor) and use that')
    return reader


@contextlib.contextmanager
def written_whole(out: Path) -> Iterator[Path]:
    """
    Give a folder named as ``out`` inside a hidden sibling; move it to ``out`` on success.

    If the block raises (an error, Ctrl-C), the sibling and what it holds are removed, and
    ``out`` is never created: a half-written bag would look like a whole one. The folder has
    ``out``'s name because rosbags names a bag's files after its folder (``out/out.mcap``).

    :param out: the folder to create (the block creates it; its parents are made here, as
        rosbags makes them).
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f'.{out.name}.partial-', dir=out.parent))
    try:
        yield staging / out.name
        (staging / out.name).rename(out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
