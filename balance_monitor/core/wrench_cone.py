# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Contact wrench cones in face form ``U w <= b``.

For a surface contact the wrench is ``w = (fx, fy, fz, tx, ty, tz)`` [N, N m] at the centre of
the rectangle, in the contact frame; for a point contact it is the force ``(fx, fy, fz)`` [N]
alone. The rows follow Caron, Pham and Nakamura, "Stability of surface contacts for humanoid
robots: closed-form formulae of the contact wrench cone for rectangular support areas" (ICRA
2015): the 4-sided friction pyramid, the centre of pressure inside the rectangle and the 8
yaw-moment rows, plus ``0 <= fz <= max_normal_force``.
"""

from dataclasses import dataclass
import math

from balance_monitor.core.contact import Contact
import numpy as np


@dataclass(frozen=True)
class WrenchCone:
    """
    Face form of one contact's wrench cone, in the contact frame.

    :ivar matrix: ``U``, one row per face (18 x 6 for a surface, 6 x 3 for a point;
        one row fewer without a force ceiling).
    :ivar bound: ``b`` [N]: zero except for the force-ceiling row.
    :ivar row_norms: Euclidean norm of each row of ``U`` (used by the Chebyshev ball).
    """

    matrix: np.ndarray
    bound: np.ndarray
    row_norms: np.ndarray

    def contains(self, wrench, tolerance: float = 1e-9) -> bool:
        """
        Say whether a wrench (contact frame, at the centre) lies in the cone.

        :param wrench: the contact's wrench, 6 (surface) or 3 (point) components [N, N m].
        :param tolerance: allowed violation of each face [N].
        """
        return bool(np.all(self.matrix @ np.asarray(wrench, dtype=float)
                           <= self.bound + tolerance))


def friction_pyramid_rows(friction: float) -> np.ndarray:
    """
    Return the four rows ``|fx| <= mu fz``, ``|fy| <= mu fz`` acting on ``(fx, fy, fz)``.

    :param friction: friction coefficient mu.
    """
    return np.array([
        [1.0, 0.0, -friction],
        [-1.0, 0.0, -friction],
        [0.0, 1.0, -friction],
        [0.0, -1.0, -friction],
    ])


def surface_cone_rows(friction: float, half_length_m: float, half_width_m: float) -> np.ndarray:
    """
    Return the 16 homogeneous rows of a rectangular contact's wrench cone (Caron et al. 2015).

    :param friction: friction coefficient mu.
    :param half_length_m: half size X of the rectangle along the contact x axis [m].
    :param half_width_m: half size Y of the rectangle along the contact y axis [m].
    :return: 16 x 6 matrix acting on ``(fx, fy, fz, tx, ty, tz)``.
    """
    mu, x_half, y_half = friction, half_length_m, half_width_m
    rows = np.zeros((16, 6))
    rows[0:4, 0:3] = friction_pyramid_rows(mu)
    # Centre of pressure inside the rectangle: |tx| <= Y fz, |ty| <= X fz.
    rows[4] = [0.0, 0.0, -y_half, 1.0, 0.0, 0.0]
    rows[5] = [0.0, 0.0, -y_half, -1.0, 0.0, 0.0]
    rows[6] = [0.0, 0.0, -x_half, 0.0, 1.0, 0.0]
    rows[7] = [0.0, 0.0, -x_half, 0.0, -1.0, 0.0]
    # Yaw moment between tau_min and tau_max: every sign pattern of the absolute values.
    yaw_bound = -mu * (x_half + y_half)
    index = 8
    for sign_x in (1.0, -1.0):
        for sign_y in (1.0, -1.0):
            rows[index] = [sign_x * y_half, sign_y * x_half, yaw_bound,
                           sign_x * mu, sign_y * mu, 1.0]
            rows[index + 1] = [sign_x * y_half, sign_y * x_half, yaw_bound,
                               -sign_x * mu, -sign_y * mu, -1.0]
            index += 2
    return rows


def wrench_cone(contact: Contact) -> WrenchCone:
    """
    Return the face form of a contact's wrench cone, with its force ceiling.

    :param contact: the contact.
    """
    if contact.is_point:
        homogeneous = friction_pyramid_rows(contact.friction)
    else:
        homogeneous = surface_cone_rows(contact.friction, contact.half_length_m,
                                        contact.half_width_m)
    size = contact.wrench_size
    unilateral = np.zeros((1, size))
    unilateral[0, 2] = -1.0
    rows = [homogeneous, unilateral]
    bounds = [np.zeros(len(homogeneous) + 1)]
    if math.isfinite(contact.max_normal_force_n):
        ceiling = np.zeros((1, size))
        ceiling[0, 2] = 1.0
        rows.append(ceiling)
        bounds.append([contact.max_normal_force_n])
    matrix = np.vstack(rows)
    return WrenchCone(matrix=matrix, bound=np.concatenate(bounds),
                      row_norms=np.linalg.norm(matrix, axis=1))


def span_generators(contact: Contact) -> np.ndarray:
    """
    Return the span form of the cone without ceiling: rays whose non-negative sums it is.

    A surface contact has 16 rays (4 corners x 4 pyramid edges, wrench at the centre), a point
    contact 4 (the pyramid edges).

    :param contact: the contact.
    :return: one ray per column, 6 x 16 or 3 x 4, in the contact frame.
    """
    mu = contact.friction
    edges = np.array([[mu, mu, 1.0], [mu, -mu, 1.0], [-mu, mu, 1.0], [-mu, -mu, 1.0]])
    if contact.is_point:
        return edges.T
    rays = []
    for sign_x in (1.0, -1.0):
        for sign_y in (1.0, -1.0):
            corner = np.array([sign_x * contact.half_length_m, sign_y * contact.half_width_m, 0.0])
            for force in edges:
                rays.append(np.concatenate([force, np.cross(corner, force)]))
    return np.array(rays).T
