# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
One contact between the robot and the world.

A contact frame has its z axis along the surface normal, pointing into the robot; the contact
is a rectangle centred on the frame origin (x along its length, y along its width) or, when
both half sizes are zero, a point.
"""

from dataclasses import dataclass
import math
from typing import Sequence

from balance_monitor.core.errors import BalanceMonitorError
import numpy as np


class ContactError(BalanceMonitorError, ValueError):
    """A contact is ill-defined; ``contact`` and ``field_name`` say where."""

    def __init__(self, contact: str, field_name: str, reason: str):
        """
        Build the error.

        :param contact: name of the offending contact.
        :param field_name: name of the offending field.
        :param reason: what is wrong with it.
        """
        super().__init__(f'contact {contact!r}: {field_name}: {reason}')
        self.contact = contact
        self.field_name = field_name
        self.reason = reason


QUATERNION_NORM_TOLERANCE = 1e-3


def rotation_from_quaternion(quaternion_xyzw) -> np.ndarray:
    """
    Return the rotation matrix of a unit quaternion given as x, y, z, w.

    :param quaternion_xyzw: the quaternion, scalar last (the ROS order).
    :return: 3x3 rotation matrix.
    """
    x, y, z, w = quaternion_xyzw
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


@dataclass(frozen=True, init=False)
class Contact:
    """
    An active contact, in the world frame.

    :ivar name: identity of the contact (e.g. ``left_foot``).
    :ivar position_m: origin of the contact frame in the world frame [m].
    :ivar orientation_xyzw: unit quaternion, world from contact, x y z w.
    :ivar friction: Coulomb friction coefficient of the 4-sided pyramid.
    :ivar half_length_m: half size of the rectangle along the contact x axis [m].
    :ivar half_width_m: half size of the rectangle along the contact y axis [m].
    :ivar max_normal_force_n: ceiling of the normal force [N]; ``inf`` for none.
    """

    name: str
    position_m: tuple
    orientation_xyzw: tuple
    friction: float
    half_length_m: float = 0.0
    half_width_m: float = 0.0
    max_normal_force_n: float = math.inf

    def __init__(self, name: str, position_m, orientation_xyzw, friction: float,
                 half_length_m: float = 0.0, half_width_m: float = 0.0,
                 max_normal_force_n: float = math.inf):
        """
        Validate every field; keep them as plain floats, the quaternion unit-normalised.

        :raises ContactError: a field is not a number, NaN or Inf, out of range, or the
            quaternion is not unit (to within ``QUATERNION_NORM_TOLERANCE``).
        """
        # Plain floats: contacts are made several times a frame, and numpy's per-call cost
        # would dominate on 3- and 4-vectors.
        position = _finite_floats(name, 'position', position_m, 3)
        x, y, z, w = _finite_floats(name, 'orientation', orientation_xyzw, 4)
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise ContactError(name, 'orientation',
                               f'quaternion norm is {norm:.6g}, expected a unit quaternion')
        friction = _non_negative_finite(name, 'friction', friction)
        half_length = _non_negative_finite(name, 'half_length', half_length_m)
        half_width = _non_negative_finite(name, 'half_width', half_width_m)
        if (half_length == 0.0) != (half_width == 0.0):
            raise ContactError(name, 'half_length',
                               'half_length and half_width must be both zero (point contact) '
                               'or both positive (surface contact)')
        force = _number(name, 'max_normal_force', max_normal_force_n)
        if math.isnan(force) or force <= 0.0:
            raise ContactError(name, 'max_normal_force',
                               f'must be positive (or inf), got {force}')
        # The fields of a frozen dataclass, set in one step (object.__setattr__ would set
        # them one by one).
        self.__dict__.update(name=name, position_m=tuple(position),
                             orientation_xyzw=(x / norm, y / norm, z / norm, w / norm),
                             friction=friction, half_length_m=half_length,
                             half_width_m=half_width, max_normal_force_n=force)

    @property
    def rotation(self) -> np.ndarray:
        """Return the 3x3 rotation matrix, world from contact (computed when first read)."""
        # Kept in __dict__ by hand: Python 3.11's functools.cached_property takes a lock on
        # every first read, which costs more than the computation.
        rotation = self.__dict__.get('_rotation')
        if rotation is None:
            rotation = self.__dict__['_rotation'] = rotation_from_quaternion(
                self.orientation_xyzw)
        return rotation

    @property
    def is_point(self) -> bool:
        """Whether the contact is a point (carries a force but no moment)."""
        return self.half_length_m == 0.0

    @property
    def wrench_size(self) -> int:
        """Return the size of the contact's wrench: 3 for a point, 6 for a surface."""
        return 3 if self.is_point else 6

    def corners_m(self) -> np.ndarray:
        """Return the rectangle's corners in the world frame [m], counter-clockwise, 4x3."""
        signs = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
        local = np.zeros((4, 3))
        local[:, 0] = signs[:, 0] * self.half_length_m
        local[:, 1] = signs[:, 1] * self.half_width_m
        return np.asarray(self.position_m) + local @ self.rotation.T


def centroid_m(contacts: Sequence[Contact]) -> np.ndarray:
    """
    Return the mean position of contacts [m], world frame (at least one contact).

    Taken relative to the first one, so that coordinates near the largest float do not
    overflow in the sum.
    """
    x0, y0, z0 = contacts[0].position_m
    count = len(contacts)
    # Plain floats: the Chebyshev solver takes moments about it every frame.
    sum_x = sum_y = sum_z = 0.0
    for x, y, z in (contact.position_m for contact in contacts):
        sum_x, sum_y, sum_z = sum_x + (x - x0), sum_y + (y - y0), sum_z + (z - z0)
    return np.array([x0 + sum_x / count, y0 + sum_y / count, z0 + sum_z / count])


def _number(contact: str, field_name: str, value) -> float:
    if type(value) is float:   # the common case, first
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ContactError(contact, field_name, f'expected a number, got {value!r}')
    return float(value)


def _non_negative_finite(contact: str, field_name: str, value) -> float:
    number = _number(contact, field_name, value)
    if not math.isfinite(number) or number < 0.0:
        raise ContactError(contact, field_name,
                           f'must be a finite non-negative number, got {number}')
    return number


def _finite_floats(contact: str, field_name: str, value, size: int) -> list:
    if isinstance(value, np.ndarray) and value.dtype.kind in 'fiu' and value.shape == (size,):
        values = value.astype(float, copy=False).tolist()   # the estimator's
    elif type(value) in (list, tuple) and len(value) == size and \
            all(type(item) is float for item in value):   # the decoders'
        values = value
    else:
        values = _checked_items(contact, field_name, value, size)
    if not all(map(math.isfinite, values)):
        raise ContactError(contact, field_name, f'contains NaN or Inf: {values}')
    return values


def _checked_items(contact: str, field_name: str, value, size: int) -> list:
    try:
        items = list(value)
    except TypeError:
        raise ContactError(contact, field_name,
                           f'expected a list of {size} numbers, got {value!r}') from None
    if len(items) != size:
        raise ContactError(contact, field_name,
                           f'expected {size} numbers, got {len(items)}')
    return [_number(contact, field_name, item) for item in items]
