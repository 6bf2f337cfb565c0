# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The linear model of static equilibrium shared by the Chebyshev solver and the polygon.

Unknowns are each contact's wrench in its own frame at its centre, divided by the robot's
weight m g (so that forces are of order one), and the horizontal CoM offset ``delta`` [m] from a
reference point. Moments are summed about that reference point, not the world origin, so a
scene far from the origin is as well conditioned as one at it. A contact set whose model
overflows double precision (contacts 1e200 m apart, a friction of 1e308) is refused: its
solutions would be NaN. Equilibrium reads::

    sum_i G_i w_i = (0, 0, 1, delta_y, -delta_x, 0)

(contact wrenches balance a unit weight along -z acting at ``reference + delta``).
"""

from dataclasses import dataclass
import functools
import math
from typing import Optional, Sequence

from balance_monitor.core.contact import Contact
from balance_monitor.core.errors import BalanceMonitorError, InputError
from balance_monitor.core.wrench_cone import wrench_cone, WrenchCone
import numpy as np
from scipy.linalg import lapack


# Why nothing balances a robot that touches nothing (lifted, or every sensor below its threshold).
EMPTY_CONTACT_SET = 'the contact set is empty: no wrench can balance gravity'
# Longest lever arm of a moment [m]: the squares of its moments, and their sums over a hundred
# wrench components, stay below the largest double (1.8e308).
MAX_LEVER_M = 1e150


class EmptyContactSetError(BalanceMonitorError, ValueError):
    """Raised when an equilibrium model is asked for with no contact."""


class ContactRangeError(InputError):
    """A contact set whose equilibrium model overflows double precision; says which part."""


@functools.lru_cache(maxsize=256)
def _cached_cone(friction: float, half_length_m: float, half_width_m: float,
                 max_normal_force_n: float) -> WrenchCone:
    contact = Contact('cone', (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), friction, half_length_m,
                      half_width_m, max_normal_force_n)
    with np.errstate(over='ignore'):   # checked here, once per cone
        cone = wrench_cone(contact)
    # The rows' norms overflow first (a friction or a size of 1e155): their rows became NaN.
    if not np.isfinite(cone.row_norms).all():
        raise ContactRangeError(f'contact out of range: friction {friction:g}, half sizes '
                                f'{half_length_m:g} x {half_width_m:g} m overflow its cone')
    return cone


def least_norm_solution(matrix: np.ndarray, rhs: np.ndarray,
                        gram: Optional[np.ndarray] = None) -> np.ndarray:
    """
    Return the minimum-norm solution of ``matrix @ x = rhs`` for a wide matrix.

    Uses the normal equations (a Cholesky solve) when ``matrix`` has full row rank, else a
    least-squares solve; callers check the residual when the system may be inconsistent.

    :param matrix: m x n, m <= n.
    :param rhs: m or m x k.
    :param gram: ``matrix @ matrix.T`` when the caller has it already.
    """
    # LAPACK's dposv directly: numpy.linalg.solve costs 4 us of Python around a 6 x 6 solve,
    # this 0.8 us, and the hot path makes two a frame.
    _, solution, info = lapack.dposv(matrix @ matrix.T if gram is None else gram, rhs)
    if info == 0:
        return matrix.T @ solution
    return np.linalg.lstsq(matrix, rhs, rcond=None)[0]


# _SKEW[a] is the cross-product matrix of the a-th unit vector: skew(d) = sum_a d_a _SKEW[a].
_SKEW = np.zeros((3, 3, 3))
_SKEW[0, 2, 1], _SKEW[0, 1, 2] = 1.0, -1.0
_SKEW[1, 0, 2], _SKEW[1, 2, 0] = 1.0, -1.0
_SKEW[2, 1, 0], _SKEW[2, 0, 1] = 1.0, -1.0
_SKEW_ROWS = _SKEW.reshape(3, 9)


@dataclass(frozen=True)
class StackedLayout:
    """
    Where each contact's entries lie in the stacked wrench vector and in the grasp matrix.

    One per contact-set shape (the sequence of wrench sizes). A contact's grasp block is
    ``[[R, 0], [skew(p - reference) R, R]]`` (surface) or ``[[R], [skew(p - reference) R]]``
    (point), R its rotation and p its position; the index arrays are into the flattened
    6 x (2 + n) equilibrium matrix ``[gravity columns, grasp]``.

    :ivar wrench_slices: where each contact's wrench lies in the stacked wrench vector.
    :ivar width: n, the stacked wrench size.
    :ivar surface_count: how many contacts are surfaces.
    :ivar contact_sums: l x n 0/1 matrix whose row i sums contact i's entries.
    :ivar force_rotation: flat grasp index of every entry of every contact's force rotation
        block, in the order of the stacked 3 x 3 rotations.
    :ivar lever: likewise for the ``skew(p - reference) R`` blocks.
    :ivar moment_rotation: flat indices of the surfaces' moment rotation blocks.
    :ivar moment_source: which stacked rotation entries go to ``moment_rotation``.
    """

    wrench_slices: tuple
    width: int
    surface_count: int
    contact_sums: np.ndarray
    force_rotation: np.ndarray
    lever: np.ndarray
    moment_rotation: np.ndarray
    moment_source: np.ndarray


def _stacked_layout(sizes: Sequence[int]) -> StackedLayout:
    width = int(sum(sizes))
    columns = width + 2
    block = np.arange(3)[:, None] * columns + np.arange(3)[None, :] + 2
    slices, force, lever, moment, source = [], [], [], [], []
    contact_sums = np.zeros((len(sizes), width))
    start = 0
    for index, size in enumerate(sizes):
        slices.append(slice(start, start + size))
        contact_sums[index, start:start + size] = 1.0
        force.append((block + start).ravel())
        lever.append((block + 3 * columns + start).ravel())
        if size == 6:
            moment.append((block + 3 * columns + start + 3).ravel())
            source.append(np.arange(9) + 9 * index)
        start += size
    empty = np.zeros(0, dtype=int)
    contact_sums.flags.writeable = False
    return StackedLayout(tuple(slices), width, len(moment), contact_sums,
                         np.concatenate(force), np.concatenate(lever),
                         np.concatenate(moment) if moment else empty,
                         np.concatenate(source) if source else empty)


_GRAVITY_COLUMNS = np.zeros((6, 2))
_GRAVITY_COLUMNS[4, 0] = 1.0
_GRAVITY_COLUMNS[3, 1] = -1.0
_GRAVITY_GRAM = _GRAVITY_COLUMNS @ _GRAVITY_COLUMNS.T
_UNIT_WEIGHT = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
_NO_MOMENT = np.zeros(3)
for _constant in (_GRAVITY_COLUMNS, _GRAVITY_GRAM, _UNIT_WEIGHT, _NO_MOMENT):
    _constant.flags.writeable = False


def equilibrium_matrix(contacts: Sequence[Contact], reference_m: np.ndarray,
                       layout: StackedLayout) -> np.ndarray:
    """
    Return the map from ``(delta, stacked local wrenches)`` to the world wrench about a point.

    :param contacts: the contacts, in the layout's order.
    :param reference_m: the point about which moments are taken, world frame [m].
    :param layout: where each contact's blocks go (from the contact-set shape).
    :return: 6 x (2 + n) matrix ``[gravity columns, grasp]``; the grasp's columns of contact i
        act on its wrench in its own frame.
    """
    rotations = np.array([contact.rotation for contact in contacts])
    levers = np.array([contact.position_m for contact in contacts]) - reference_m
    lever_rotations = (levers @ _SKEW_ROWS).reshape(-1, 3, 3) @ rotations
    matrix = np.zeros((6, layout.width + 2))
    matrix[:, :2] = _GRAVITY_COLUMNS
    flat = matrix.reshape(-1)
    entries = rotations.reshape(-1)
    flat[layout.force_rotation] = entries
    flat[layout.lever] = lever_rotations.reshape(-1)
    flat[layout.moment_rotation] = entries[layout.moment_source]
    return matrix


@dataclass
class EquilibriumModel:
    """
    Static equilibrium of one contact set, in weight-normalised units.

    :ivar contacts: the contacts, in order.
    :ivar weight_n: m g [N].
    :ivar reference_m: point about which moments are summed and CoM offsets measured [m].
    :ivar layout: where each contact's entries lie (shared by the models of one shape).
    :ivar cone_matrix: block-diagonal face matrix of all cones (rows x stacked wrench), each
        row scaled to unit norm: ``cone_bound - cone_matrix @ w`` is the distance of a
        normalised wrench ``w`` to each face (the radius of the ball that the face allows).
    :ivar cone_bound: right-hand side of the faces, divided by m g and by the row norms.
    :ivar equilibrium_matrix: 6 x (2 + n) map of ``(delta, stacked wrench)`` to the world
        wrench about ``reference_m``: ``[gravity columns, grasp]``, the gravity columns the
        coefficients of ``delta`` (the weight's moment about the reference).
    :ivar equilibrium_gram: its Gram matrix ``equilibrium_matrix @ equilibrium_matrix.T``.
    :ivar grasp: the 6 x n map from local wrenches to the world wrench about ``reference_m``
        (a view into ``equilibrium_matrix``).
    :ivar grasp_gram: ``grasp @ grasp.T`` (6 x 6), shared by the least-norm solves.
    """

    contacts: tuple
    weight_n: float
    reference_m: np.ndarray
    layout: StackedLayout
    cone_matrix: np.ndarray
    cone_bound: np.ndarray
    equilibrium_matrix: np.ndarray
    equilibrium_gram: np.ndarray
    grasp: np.ndarray
    grasp_gram: np.ndarray

    @property
    def wrench_slices(self) -> tuple:
        """Where each contact's wrench lies in the stacked wrench vector."""
        return self.layout.wrench_slices

    @property
    def wrench_count(self) -> int:
        """Length of the stacked wrench vector."""
        return self.grasp.shape[1]

    @staticmethod
    def equilibrium_rhs() -> np.ndarray:
        """Return the right-hand side of the equilibrium rows (a unit weight)."""
        return _UNIT_WEIGHT

    def contact_wrenches(self, stacked: np.ndarray) -> dict:
        """
        Return each contact's wrench [N, N m] in its own frame at its centre, by name.

        :param stacked: the stacked normalised wrench vector.
        :return: name -> 6 components (a point contact's moments are zero).
        """
        scaled = stacked * self.weight_n
        wrenches = {}
        for contact, part in zip(self.contacts, self.layout.wrench_slices):
            if contact.is_point:
                wrenches[contact.name] = np.concatenate([scaled[part], _NO_MOMENT])
            else:
                wrenches[contact.name] = scaled[part]
        return wrenches


@functools.lru_cache(maxsize=64)
def _stacked_cones(shape: tuple, weight_n: float) -> tuple:
    """
    Return the block-diagonal cone data of a contact-set shape (poses change, shapes rarely).

    :param shape: per contact, ``(friction, half_length, half_width, max_normal_force)``.
    :param weight_n: m g [N], the unit of the bounds.
    :return: ``(cone_matrix, cone_bound, layout)`` as in :class:`EquilibriumModel` (rows of
        unit norm, bounds in units of m g), arrays read-only.
    """
    cones = [_cached_cone(*parameters) for parameters in shape]
    sizes = [3 if parameters[1] == 0.0 else 6 for parameters in shape]
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    row_offsets = np.concatenate([[0], np.cumsum([len(cone.bound) for cone in cones])])
    cone_matrix = np.zeros((row_offsets[-1], offsets[-1]))
    for index, cone in enumerate(cones):
        cone_matrix[row_offsets[index]:row_offsets[index + 1],
                    offsets[index]:offsets[index + 1]] = cone.matrix / cone.row_norms[:, None]
    cone_bound = np.concatenate([cone.bound / cone.row_norms for cone in cones]) / weight_n
    for array in (cone_matrix, cone_bound):
        array.flags.writeable = False
    return cone_matrix, cone_bound, _stacked_layout(sizes)


def _check_levers(contacts: Sequence[Contact], reference_m: np.ndarray) -> None:
    # Plain floats, before any product: a contact set built every frame.
    reference = reference_m.tolist()
    if all(abs(coordinate - origin) <= MAX_LEVER_M for contact in contacts
           for coordinate, origin in zip(contact.position_m, reference)):
        return
    # The farthest is the one to blame: the centroid lies near the others.
    distances_m = {contact.name: math.dist(contact.position_m, reference) for contact in contacts}
    farthest = max(distances_m, key=distances_m.get)
    raise ContactRangeError(
        f'contact set out of range: {farthest} is {distances_m[farthest]:.3g} m from the point '
        f'moments are summed about (at most {MAX_LEVER_M:g} m: its moments would overflow '
        'double precision)')


def build_equilibrium(contacts: Sequence[Contact], mass_kg: float, gravity_mps2: float,
                      reference_m) -> EquilibriumModel:
    """
    Build the equilibrium model of a contact set.

    :param contacts: the active contacts (at least one).
    :param mass_kg: robot mass m [kg].
    :param gravity_mps2: gravity g along -z [m/s^2].
    :param reference_m: reference point [m], 3 components (its z is irrelevant).
    :raises EmptyContactSetError: without contacts.
    :raises ContactRangeError: a contact whose cone, or a set whose moments, overflow.
    :raises ValueError: a mass or gravity that is not positive and finite.
    """
    contacts = tuple(contacts)
    if not contacts:
        raise EmptyContactSetError(EMPTY_CONTACT_SET)
    weight_n = float(mass_kg) * float(gravity_mps2)
    if not (mass_kg > 0.0 and gravity_mps2 > 0.0 and math.isfinite(weight_n)):
        raise ValueError(f'mass and gravity must be positive and finite, got {mass_kg} kg and '
                         f'{gravity_mps2} m/s^2')
    reference = np.asarray(reference_m, dtype=float)
    cone_matrix, cone_bound, layout = _stacked_cones(tuple(
        (contact.friction, contact.half_length_m, contact.half_width_m,
         contact.max_normal_force_n) for contact in contacts), weight_n)
    _check_levers(contacts, reference)
    matrix = equilibrium_matrix(contacts, reference, layout)
    grasp = matrix[:, 2:]
    grasp_gram = grasp @ grasp.T
    return EquilibriumModel(
        contacts=contacts,
        weight_n=weight_n,
        reference_m=reference,
        layout=layout,
        cone_matrix=cone_matrix,
        cone_bound=cone_bound,
        equilibrium_matrix=matrix,
        equilibrium_gram=grasp_gram + _GRAVITY_GRAM,
        grasp=grasp,
        grasp_gram=grasp_gram,
    )
