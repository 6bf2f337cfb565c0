# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The robot models of example-robot-data, located where it was installed.

Two installations are known, looked at in this order:

- the ament index (``AMENT_PREFIX_PATH``): example-robot-data built from source in a colcon
  workspace (its CMake install registers it, as in the wheel's ``cmeel.prefix``); its models
  are in ``<prefix>/share/example-robot-data/robots``;
- the ``example-robot-data`` wheel from PyPI (rosdistro has no key for it, so this is what
  a Jazzy user installs with pip), found through its distribution metadata, its models in
  ``cmeel.prefix/share/example-robot-data/robots`` of the wheel.
"""

from importlib import metadata
import os
from pathlib import Path
import sys

from balance_monitor.core.errors import BalanceMonitorError

PACKAGE = 'example-robot-data'
WHEEL_ROBOTS = 'cmeel.prefix/share/example-robot-data/robots'
TALOS_URDF = 'talos_data/robots/talos_reduced.urdf'
# The Talos driver's force-torque topics and the frames of their wrenches: the ankles' and the
# wrist sensors' links.
TALOS_SENSOR_FRAMES = {
    'left_ankle_ft': 'leg_left_6_link',
    'right_ankle_ft': 'leg_right_6_link',
    'left_wrist_ft': 'wrist_left_ft_link',
    'right_wrist_ft': 'wrist_right_ft_link',
}


class RobotModelsNotFoundError(BalanceMonitorError, ValueError):
    """example-robot-data is in none of the places looked at; the text names each and why."""


def _from_ament_index() -> tuple:
    """Return ``(robots directory or None, why not)`` from the ament index."""
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None, 'ament_index_python is not installed'
    search = os.environ.get('AMENT_PREFIX_PATH', '')
    if not search:
        return None, 'AMENT_PREFIX_PATH is not set (no setup.bash sourced)'
    try:
        share = Path(get_package_share_directory(PACKAGE, print_warning=False))
    except LookupError:  # PackageNotFoundError is a KeyError
        return None, f"no package '{PACKAGE}' in AMENT_PREFIX_PATH={search!r}"
    robots = share / 'robots'
    if not robots.is_dir():
        return None, f'{robots} is not a directory'
    return robots, ''


def _from_wheel() -> tuple:
    """Return ``(robots directory or None, why not)`` from the PyPI wheel's metadata."""
    try:
        distribution = metadata.distribution(PACKAGE)
    except metadata.PackageNotFoundError:
        return None, f"no '{PACKAGE}' distribution installed for {sys.executable}"
    robots = Path(distribution.locate_file(WHEEL_ROBOTS))
    if not robots.is_dir():
        return None, f"the '{PACKAGE}' distribution has no {robots}"
    return robots, ''


def robots_directory() -> Path:
    """
    Return example-robot-data's ``robots`` directory: the ament index's, else the wheel's.

    :raises RobotModelsNotFoundError: in neither place; the text says why for each.
    """
    reasons = []
    for place, lookup in (('ament index', _from_ament_index), ('PyPI wheel', _from_wheel)):
        robots, why = lookup()
        if robots is not None:
            return robots
        reasons.append(f'{place}: {why}')
    raise RobotModelsNotFoundError(
        f'{PACKAGE} not found ({"; ".join(reasons)}): pip install {PACKAGE}, or build it in '
        'the colcon workspace and source its setup.bash')


def talos_urdf() -> str:
    """Return the Talos URDF (talos_reduced) as a string."""
    return (robots_directory() / TALOS_URDF).read_text()
