# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""A bag folder written under a temporary name, so that a failed or interrupted run leaves none."""

import contextlib
import os
from pathlib import Path
import shutil
from typing import Iterator


@contextlib.contextmanager
def written_whole(out: Path) -> Iterator[Path]:
    """
    Give a hidden sibling of ``out`` to write into; rename it to ``out`` if the block succeeds.

    If the block raises (an error, Ctrl-C), the sibling and what it holds are removed, and
    ``out`` is never created: a half-written bag would look like a whole one.

    :param out: the folder to create (its parent must exist).
    """
    out = Path(out)
    partial = out.parent / f'.{out.name}.partial-{os.getpid()}'
    try:
        yield partial
        partial.rename(out)
    finally:
        if partial.exists():
            shutil.rmtree(partial, ignore_errors=True)
