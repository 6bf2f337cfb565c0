# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The equilibrium polygon of a changing contact set, recomputed only when the set changes.

The region depends on the contacts and on m g only, so a stream of contact sets that differ by
sensor noise needs one polygon. The polygon is recomputed when a contact appears or leaves,
when a contact moves farther than ``contact_tolerance`` (position [m], orientation [rad]), or
when its friction, size or force ceiling changes. Margins are cheap and taken every frame.
"""

import math
import operator
from typing import Optional, Sequence, Tuple

from balance_monitor.core.contact import Contact
from balance_monitor.core.margin import Margin, margin
from balance_monitor.core.polygon import EquilibriumPolygon, PolygonComputer


def contact_sets_differ(previous: Sequence[Contact], current: Sequence[Contact],
                        tolerance: float) -> bool:
    """
    Whether two contact sets differ beyond a tolerance.

    :param previous: the set the polygon was computed for.
    :param current: the new set.
    :param tolerance: largest position change [m] and rotation angle [rad] ignored.
    """
    if [contact.name for contact in previous] != [contact.name for contact in current]:
        return True
    # Rotation angle theta between unit quaternions q1 and q2: |q1 . q2| = cos(theta / 2).
    least_dot = math.cos(min(tolerance, math.pi) / 2.0)
    for before, after in zip(previous, current):
        if (before.friction, before.half_length_m, before.half_width_m,
                before.max_normal_force_n) != (after.friction, after.half_length_m,
                                               after.half_width_m, after.max_normal_force_n):
            return True
        if math.dist(before.position_m, after.position_m) > tolerance:
            return True
        if abs(sum(map(operator.mul, before.orientation_xyzw, after.orientation_xyzw))) < \
                least_dot:
            return True
    return False


class RegionTracker:
    """
    Keeps the polygon of the current contact set.

    :param computer: the polygon computer (solver and precision).
    :param contact_tolerance: see :func:`contact_sets_differ`.
    """

    def __init__(self, computer: PolygonComputer, contact_tolerance: float):
        """Start with no contact set."""
        self.computer = computer
        self.contact_tolerance = contact_tolerance
        self.polygon: Optional[EquilibriumPolygon] = None
        self.contacts: Tuple[Contact, ...] = ()
        self._weight: Tuple[float, float] = (0.0, 0.0)

    def update(self, contacts: Sequence[Contact], mass_kg: float, gravity_mps2: float) -> bool:
        """
        Take a contact set; return whether the polygon was recomputed.

        :param contacts: active contacts, world frame.
        :param mass_kg: robot mass [kg].
        :param gravity_mps2: gravity [m/s^2].
        """
        weight = (mass_kg, gravity_mps2)
        if self.polygon is not None and weight == self._weight and \
                not contact_sets_differ(self.contacts, contacts, self.contact_tolerance):
            return False
        self.polygon = self.computer.compute(contacts, mass_kg, gravity_mps2)
        self.contacts = tuple(contacts)
        self._weight = weight
        return True

    def margin(self, com_xy, target_xy=None, com_radius_m: float = 0.0) -> Optional[Margin]:
        """Return the margins against the current polygon (None before the first set)."""
        if self.polygon is None:
            return None
        return margin(self.polygon, com_xy, target_xy, com_radius_m)
