# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The robot models of example-robot-data (PyPI), located in the installed distribution."""

from importlib import metadata
from pathlib import Path

TALOS_URDF = 'talos_data/robots/talos_reduced.urdf'


def robots_directory() -> Path:
    """Return example-robot-data's ``robots`` directory."""
    distribution = metadata.distribution('example-robot-data')
    return Path(distribution.locate_file('cmeel.prefix/share/example-robot-data/robots'))


def talos_urdf() -> str:
    """Return the Talos URDF (talos_reduced) as a string."""
    return (robots_directory() / TALOS_URDF).read_text()
