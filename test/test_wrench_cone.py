# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The face form of each cone equals its span form (4 corners x 4 pyramid edges)."""

from balance_monitor.core.contact import Contact
from balance_monitor.core.wrench_cone import span_generators, wrench_cone
import numpy as np
import pytest
from scipy.optimize import nnls

CONTACTS = [
    Contact('foot', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.11, 0.05, 1000.0),
    Contact('hand', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.3, 0.03, 0.08, 1000.0),
    Contact('point', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.5, 0.0, 0.0, 1000.0),
]


def _in_span(rays, wrench):
    _, residual = nnls(rays, wrench)
    return residual <= 1e-9 * max(1.0, np.linalg.norm(wrench))


def _face_margin(cone, wrench):
    """Largest face violation, without the force ceiling (the span form has none)."""
    homogeneous = cone.bound == 0.0
    return np.max(cone.matrix[homogeneous] @ wrench / cone.row_norms[homogeneous])


@pytest.mark.parametrize('contact', CONTACTS, ids=[c.name for c in CONTACTS])
def test_face_and_span_forms_agree_on_random_wrenches(contact):
    rng = np.random.default_rng(1)
    cone, rays = wrench_cone(contact), span_generators(contact)
    mu, length, width = contact.friction, contact.half_length_m, contact.half_width_m
    # Scaled to the cone's own proportions so that both sides of every face get samples.
    scale = 0.7 * np.array([mu, mu, 1.0, width, length, mu * (length + width)])
    scale = scale[:contact.wrench_size]
    inside = outside = 0
    for _ in range(3000):
        wrench = rng.normal(size=contact.wrench_size) * scale
        wrench[2] = abs(wrench[2]) * 1.5
        margin = _face_margin(cone, wrench)
        if abs(margin) < 1e-6:
            continue  # too close to a face to classify robustly
        assert (margin < 0.0) == _in_span(rays, wrench), wrench
        inside += margin < 0.0
        outside += margin > 0.0
    assert inside > 300 and outside > 300  # both sides really sampled


@pytest.mark.parametrize('contact', CONTACTS, ids=[c.name for c in CONTACTS])
def test_every_ray_of_the_span_form_lies_on_the_face_form(contact):
    cone, rays = wrench_cone(contact), span_generators(contact)
    for ray in rays.T:
        assert _face_margin(cone, ray) <= 1e-12
        # and on its boundary: some face is tight
        assert _face_margin(cone, ray) >= -1e-12


@pytest.mark.parametrize('contact', CONTACTS, ids=[c.name for c in CONTACTS])
def test_non_negative_sums_of_rays_are_in_the_face_form(contact):
    rng = np.random.default_rng(2)
    cone, rays = wrench_cone(contact), span_generators(contact)
    for _ in range(500):
        wrench = rays @ rng.exponential(size=rays.shape[1])
        assert _face_margin(cone, wrench) <= 1e-9


def test_force_ceiling_and_unilaterality():
    cone = wrench_cone(CONTACTS[0])
    assert cone.contains([0.0, 0.0, 1000.0, 0.0, 0.0, 0.0])
    assert not cone.contains([0.0, 0.0, 1000.1, 0.0, 0.0, 0.0])
    assert not cone.contains([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    unlimited = Contact('u', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), 0.7, 0.1, 0.05)
    assert wrench_cone(unlimited).contains([0.0, 0.0, 1e9, 0.0, 0.0, 0.0])


def test_centre_of_pressure_rows_follow_the_rectangle():
    cone = wrench_cone(CONTACTS[0])  # half length 0.11 along x, half width 0.05 along y
    fz = 100.0
    # CoP at (x, y) means tx = y fz, ty = -x fz.
    assert cone.contains([0.0, 0.0, fz, 0.049 * fz, -0.109 * fz, 0.0])
    assert not cone.contains([0.0, 0.0, fz, 0.051 * fz, 0.0, 0.0])
    assert not cone.contains([0.0, 0.0, fz, 0.0, -0.111 * fz, 0.0])
