# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The linear model of static equilibrium shared by the Chebyshev solver and the polygon.

Unknowns are each contact's wrench in its own frame at its centre, divided by the robot's
weight m g (so that forces are of order one), and the horizontal CoM offset ``delta`` [m] from a
reference point. Moments are summed about that reference point, not the world origin, so a
scene far from the origin is as well conditioned as one at it. Equilibrium reads::

    sum_i G_i w_i = (0, 0, 1, delta_y, -delta_x, 0)

(contact wrenches balance a unit weight along -z acting at ``reference + delta``).
"""

from dataclasses import dataclass
import functools
from typing import Sequence

from balance_monitor.contact import Contact
from balance_monitor.wrench_cone import wrench_cone, WrenchCone
import numpy as np


class EmptyContactSetError(ValueError):
    """Raised when an equilibrium model is asked for with no contact."""


@functools.lru_cache(maxsize=256)
def _cached_cone(friction: float, half_length_m: float, half_width_m: float,
                 max_normal_force_n: float) -> WrenchCone:
    contact = Contact('cone', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), friction, half_length_m,
                      half_width_m, max_normal_force_n)
    return wrench_cone(contact)


def least_norm_solution(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """
    Return the minimum-norm solution of ``matrix @ x = rhs`` for a wide matrix.

    Uses the 6 x 6 normal equations (fast) when ``matrix`` has full row rank, else a
    least-squares solve; callers check the residual when the system may be inconsistent.

    :param matrix: m x n, m <= n.
    :param rhs: m or m x k.
    """
    try:
        return matrix.T @ np.linalg.solve(matrix @ matrix.T, rhs)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(matrix, rhs, rcond=None)[0]


def skew(vector: np.ndarray) -> np.ndarray:
    """Return the cross-product matrix of a 3-vector."""
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_block(contact: Contact, reference_m: np.ndarray) -> np.ndarray:
    """
    Return the map from a contact's local wrench to the world wrench about a reference point.

    :param contact: the contact.
    :param reference_m: the point about which moments are taken, world frame [m].
    :return: 6 x 6 (surface) or 6 x 3 (point) matrix.
    """
    rotation = contact.rotation
    block = np.zeros((6, contact.wrench_size))
    block[0:3, 0:3] = rotation
    block[3:6, 0:3] = skew(np.asarray(contact.position_m) - reference_m) @ rotation
    if not contact.is_point:
        block[3:6, 3:6] = rotation
    return block


@dataclass
class EquilibriumModel:
    """
    Static equilibrium of one contact set, in weight-normalised units.

    :ivar contacts: the contacts, in order.
    :ivar weight_n: m g [N].
    :ivar reference_m: point about which moments are summed and CoM offsets measured [m].
    :ivar wrench_slices: where each contact's wrench lies in the stacked wrench vector.
    :ivar cone_matrix: block-diagonal face matrix of all cones (rows x stacked wrench).
    :ivar cone_bound: right-hand side of the faces, divided by m g.
    :ivar cone_row_norms: Euclidean norm of each face row.
    :ivar grasp: 6 x (stacked wrench) map from local wrenches to the world wrench about
        ``reference_m``.
    """

    contacts: tuple
    weight_n: float
    reference_m: np.ndarray
    wrench_slices: tuple
    cone_matrix: np.ndarray
    cone_bound: np.ndarray
    cone_row_norms: np.ndarray
    grasp: np.ndarray

    @property
    def wrench_count(self) -> int:
        """Length of the stacked wrench vector."""
        return self.grasp.shape[1]

    def gravity_columns(self) -> np.ndarray:
        """Return the 6 x 2 coefficients of ``(delta_x, delta_y)`` in the equilibrium rows."""
        columns = np.zeros((6, 2))
        columns[4, 0] = 1.0
        columns[3, 1] = -1.0
        return columns

    @staticmethod
    def equilibrium_rhs() -> np.ndarray:
        """Return the right-hand side of the equilibrium rows (a unit weight)."""
        return np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])

    def contact_wrenches(self, stacked: np.ndarray) -> dict:
        """
        Return each contact's wrench [N, N m] in its own frame at its centre, by name.

        :param stacked: the stacked normalised wrench vector.
        :return: name -> 6 components (a point contact's moments are zero).
        """
        wrenches = {}
        for contact, part in zip(self.contacts, self.wrench_slices):
            wrench = np.zeros(6)
            wrench[:contact.wrench_size] = stacked[part] * self.weight_n
            wrenches[contact.name] = wrench
        return wrenches


@functools.lru_cache(maxsize=64)
def _stacked_cones(shape: tuple) -> tuple:
    """
    Return the block-diagonal cone data of a contact-set shape (poses change, shapes rarely).

    :param shape: per contact, ``(friction, half_length, half_width, max_normal_force)``.
    :return: ``(cone_matrix, cone_bound [N], row_norms, wrench_slices)``, read-only arrays.
    """
    cones = [_cached_cone(*parameters) for parameters in shape]
    sizes = [3 if parameters[1] == 0.0 else 6 for parameters in shape]
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    row_offsets = np.concatenate([[0], np.cumsum([len(cone.bound) for cone in cones])])
    cone_matrix = np.zeros((row_offsets[-1], offsets[-1]))
    for index, cone in enumerate(cones):
        cone_matrix[row_offsets[index]:row_offsets[index + 1],
                    offsets[index]:offsets[index + 1]] = cone.matrix
    arrays = (cone_matrix, np.concatenate([cone.bound for cone in cones]),
              np.concatenate([cone.row_norms for cone in cones]))
    for array in arrays:
        array.flags.writeable = False
    slices = tuple(slice(offsets[i], offsets[i + 1]) for i in range(len(shape)))
    return arrays + (slices,)


def build_equilibrium(contacts: Sequence[Contact], mass_kg: float, gravity_mps2: float,
                      reference_m) -> EquilibriumModel:
    """
    Build the equilibrium model of a contact set.

    :param contacts: the active contacts (at least one).
    :param mass_kg: robot mass m [kg].
    :param gravity_mps2: gravity g along -z [m/s^2].
    :param reference_m: reference point [m], 3 components (its z is irrelevant).
    :raises EmptyContactSetError: without contacts.
    """
    contacts = tuple(contacts)
    if not contacts:
        raise EmptyContactSetError('the contact set is empty: no wrench can balance gravity')
    weight_n = float(mass_kg) * float(gravity_mps2)
    reference = np.asarray(reference_m, dtype=float)
    cone_matrix, cone_bound, row_norms, slices = _stacked_cones(tuple(
        (contact.friction, contact.half_length_m, contact.half_width_m,
         contact.max_normal_force_n) for contact in contacts))
    grasp = np.zeros((6, cone_matrix.shape[1]))
    for contact, part in zip(contacts, slices):
        grasp[:, part] = grasp_block(contact, reference)
    return EquilibriumModel(
        contacts=contacts,
        weight_n=weight_n,
        reference_m=reference,
        wrench_slices=slices,
        cone_matrix=cone_matrix,
        cone_bound=cone_bound / weight_n,
        cone_row_norms=row_norms,
        grasp=grasp,
    )
