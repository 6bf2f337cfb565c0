# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The equilibrium model's grasp matrix against the wrenches summed one contact at a time."""

from balance_monitor.equilibrium import build_equilibrium
from conftest import random_contact_set
import numpy as np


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
