# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The equilibrium model's grasp matrix against the wrenches summed one contact at a time."""

import re

from balance_monitor.core.contact import Contact
from balance_monitor.core.equilibrium import build_equilibrium, ContactRangeError
from helpers import random_contact_set
import numpy as np
import pytest


def test_grasp_matrix_sums_the_world_wrenches_about_the_reference():
    rng = np.random.default_rng(3)
    for _ in range(200):
        contacts = random_contact_set(rng)
        reference = rng.uniform(-1.0, 1.0, size=3)
        model = build_equilibrium(contacts, 90.0, 9.81, reference)
        stacked = rng.normal(size=model.wrench_count)
        force, moment = np.zeros(3), np.zeros(3)
        for contact, part in zip(contacts, model.wrench_slices):
            local = stacked[part]
            world_force = contact.rotation @ local[:3]
            force += world_force
            moment += np.cross(np.asarray(contact.position_m) - reference, world_force)
            if not contact.is_point:
                moment += contact.rotation @ local[3:]
        np.testing.assert_allclose(model.grasp @ stacked, np.concatenate([force, moment]),
                                   atol=1e-12)
        np.testing.assert_allclose(model.grasp_gram, model.grasp @ model.grasp.T, atol=1e-12)


def test_a_set_whose_model_overflows_is_refused_naming_why():
    # Their solutions were NaN, and the Chebyshev solver published a NaN radius as feasible.
    foot = Contact('left', (0.0, 0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
    far = Contact('right', (2e200, -0.1, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05, 1500.0)
    with pytest.raises(ContactRangeError, match=re.escape(
            'contact set out of range: right is 2e+200 m from the point moments are summed '
            'about (at most 1e+150 m: its moments would overflow double precision)')):
        build_equilibrium([foot, far], 90.0, 9.81, (0.0, 0.0, 0.0))
    slippery = Contact('hand', (0.5, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0), 1.7e308, 0.1, 0.05, 150.0)
    with pytest.raises(ContactRangeError, match=re.escape(
            'contact out of range: friction 1.7e+308, half sizes 0.1 x 0.05 m overflow its '
            'cone')):
        build_equilibrium([foot, slippery], 90.0, 9.81, (0.0, 0.0, 0.0))
