# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Independent computations the tests hold the package to (scipy's LP, none of the core's code).

Static feasibility uses the *span* form of the cones (corner rays), written in the world frame
with moments about the CoM itself; the optimal Chebyshev radius uses the face form with moments
about the world origin and no normalisation. Both differ in construction from the package's.
"""

import math

from balance_monitor.core.wrench_cone import span_generators, wrench_cone
import numpy as np
from scipy.optimize import linprog


def _world_rays(contact, point):
    rays = span_generators(contact)
    rotation = contact.rotation
    forces = rotation @ rays[0:3]
    arm = np.asarray(contact.position_m) - np.asarray(point)
    moments = np.cross(arm, forces.T).T
    if not contact.is_point:
        moments = moments + rotation @ rays[3:6]
    return np.vstack([forces, moments]), rays[2]


def is_balanced(contacts, mass_kg, gravity_mps2, com_xy, within_m: float = 0.0) -> bool:
    """
    Whether some wrenches in the cones (span form) hold the robot with its CoM at com_xy.

    :param within_m: or with its CoM anywhere in the square of this half size around com_xy
        [m] (for points on the region's boundary, where the verdict is the LP's tolerance's).
    """
    point = np.array([com_xy[0], com_xy[1], 0.0])
    blocks, normals = zip(*(_world_rays(contact, point) for contact in contacts))
    weight = mass_kg * gravity_mps2
    # The CoM's offset (dx, dy) from com_xy moves gravity's moment about it by (W dy, -W dx).
    offset_columns = np.zeros((6, 2))
    offset_columns[4, 0], offset_columns[3, 1] = weight, -weight
    equality = np.hstack(blocks + (offset_columns,))
    rhs = np.array([0.0, 0.0, weight, 0.0, 0.0, 0.0])
    rows, bounds = [], []
    offset = 0
    for contact, normal in zip(contacts, normals):
        if math.isfinite(contact.max_normal_force_n):
            row = np.zeros(equality.shape[1])
            row[offset:offset + len(normal)] = normal
            rows.append(row)
            bounds.append(contact.max_normal_force_n)
        offset += len(normal)
    # Scale rows so the tolerance means the same for forces and moments.
    result = linprog(np.zeros(equality.shape[1]), A_eq=equality / weight, b_eq=rhs / weight,
                     A_ub=np.array(rows) / weight if rows else None,
                     b_ub=np.array(bounds) / weight if rows else None,
                     bounds=[(0, None)] * offset + [(-within_m, within_m)] * 2, method='highs')
    return result.status == 0


def _face_form_ball(contacts, point, extra_columns):
    """
    Return the equilibrium columns of the wrenches about ``point`` and the Chebyshev rows.

    Columns: the stacked wrenches, then ``extra_columns`` free ones, then r (last).
    """
    sizes = [contact.wrench_size for contact in contacts]
    count = sum(sizes) + extra_columns + 1
    equality = np.zeros((6, count))
    rows, bounds = [], []
    offset = 0
    for contact, size in zip(contacts, sizes):
        rotation = contact.rotation
        arm = np.asarray(contact.position_m) - np.asarray(point)
        equality[0:3, offset:offset + 3] = rotation
        for axis in range(3):
            equality[3:6, offset + axis] = np.cross(arm, rotation[:, axis])
        if size == 6:
            equality[3:6, offset + 3:offset + 6] = rotation
        cone = wrench_cone(contact)
        block = np.zeros((len(cone.bound), count))
        block[:, offset:offset + size] = cone.matrix
        block[:, -1] = cone.row_norms
        rows.append(block)
        bounds.append(cone.bound)
        offset += size
    return equality, np.vstack(rows), np.concatenate(bounds)


def _max_radius(equality, rows, bounds, weight):
    count = equality.shape[1]
    cost = np.zeros(count)
    cost[-1] = -1.0
    return linprog(cost, A_ub=rows, b_ub=bounds, A_eq=equality,
                   b_eq=[0.0, 0.0, weight, 0.0, 0.0, 0.0],
                   bounds=[(None, None)] * (count - 1) + [(None, 1e7)], method='highs')


def optimal_radius_n(contacts, mass_kg, gravity_mps2) -> float:
    """Return the optimal Chebyshev radius r* [N] (face form, moments about the origin)."""
    equality, rows, bounds = _face_form_ball(contacts, np.zeros(3), extra_columns=2)
    weight = mass_kg * gravity_mps2
    count = equality.shape[1]
    # Gravity (0, 0, -m g) at (x, y): moment (-m g y, m g x, 0) about the origin.
    equality[3, count - 2] = -weight
    equality[4, count - 3] = weight
    result = _max_radius(equality, rows, bounds, weight)
    assert result.status == 0, result.message
    return float(result.x[-1])


def radius_at_com_n(contacts, mass_kg, gravity_mps2, com_xy) -> float:
    """Return the largest Chebyshev radius [N] with the CoM held at com_xy (face form)."""
    point = np.array([com_xy[0], com_xy[1], 0.0])
    equality, rows, bounds = _face_form_ball(contacts, point, extra_columns=0)
    result = _max_radius(equality, rows, bounds, mass_kg * gravity_mps2)
    return float(result.x[-1]) if result.status == 0 else -math.inf


def turns_left_at_every_vertex(vertices_m) -> bool:
    """Whether a polygon (k x 2, k >= 3) is strictly convex and counter-clockwise."""
    edges = np.roll(vertices_m, -1, axis=0) - vertices_m
    following = np.roll(edges, -1, axis=0)
    return bool(np.all(edges[:, 0] * following[:, 1] - edges[:, 1] * following[:, 0] > 0.0))
