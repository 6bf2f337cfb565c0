# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""A bag folder written under a temporary name, so that a failed or interrupted run leaves none."""

import contextlib
from pathlib import Path
import shutil
import tempfile
from typing import Iterator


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
