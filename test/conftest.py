# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Shared fixtures: the bundled scenarios and random contact sets."""

from pathlib import Path

from balance_monitor.contact import Contact
from balance_monitor.scenario import load_scenario
import numpy as np
import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPOSITORY / 'config' / 'scenarios'
SCENARIO_FILES = sorted(SCENARIO_DIR.glob('*.yaml'))


def quaternion(axis, angle_rad):
    """Return the x y z w quaternion of a rotation about an axis."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (*(np.sin(angle_rad / 2.0) * axis), float(np.cos(angle_rad / 2.0)))


def random_contact_set(rng, point_probability=0.4):
    """Return 1-4 random contacts near a humanoid's feet and hands, mixing points and surfaces."""
    contacts = []
    for index in range(int(rng.integers(1, 5))):
        if index < 2 or rng.random() < 0.5:
            position = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.1))
            axis, angle = rng.normal(size=3), rng.uniform(0.0, 0.35)
        else:
            position = (rng.uniform(0.2, 0.7), rng.uniform(-0.5, 0.5), rng.uniform(0.6, 1.3))
            axis, angle = rng.normal(size=3), rng.uniform(0.3, 1.6)
        if rng.random() < point_probability:
            half_length = half_width = 0.0
        else:
            half_length, half_width = rng.uniform(0.02, 0.12), rng.uniform(0.02, 0.07)
        contacts.append(Contact(f'c{index}', position, quaternion(axis, angle),
                                rng.uniform(0.3, 1.0), half_length, half_width,
                                float(rng.uniform(200.0, 1500.0))))
    return contacts


@pytest.fixture(params=SCENARIO_FILES, ids=[path.stem for path in SCENARIO_FILES])
def scenario(request):
    """Each bundled scenario."""
    return load_scenario(request.param)
