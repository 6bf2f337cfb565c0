# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""A contact the estimator may activate, as the parameters describe it."""

from dataclasses import dataclass
from typing import Optional, Tuple

ALWAYS = 'always'
FORCE = 'force'
ACTIVATIONS = (ALWAYS, FORCE)


@dataclass(frozen=True)
class ContactCandidate:
    """
    A contact the estimator may activate.

    :ivar name: the contact's name (its index in ``contacts.names`` identifies it on the wire).
    :ivar frame: model frame; its z axis (after the offset) is the surface normal, into the
        robot.
    :ivar offset_xyz_m: contact origin in ``frame`` [m].
    :ivar offset_rpy_rad: contact orientation in ``frame`` [rad], roll pitch yaw.
    :ivar surface_normal: unit normal of a fixed surface in the world frame, into the robot:
        the contact's z axis instead of the frame's (its x the frame's x projected on the
        surface); None: the frame's orientation.
    :ivar friction: friction coefficient.
    :ivar half_length_m: rectangle half size along the contact x axis [m].
    :ivar half_width_m: rectangle half size along the contact y axis [m].
    :ivar max_normal_force_n: normal force ceiling [N].
    :ivar activation: ``always`` or ``force``.
    :ivar wrench_topic: the sensor's WrenchStamped topic ('' when always active).
    :ivar force_on_n: switch-on normal force [N].
    :ivar force_off_n: switch-off normal force [N].
    :ivar min_hold_s: least time between two switches [s].
    :ivar sensor_frame: the model frame the sensor's wrench is in, instead of the message's
        frame_id ('' to take the frame_id).
    :ivar wrench_on_robot: the sensor's wrench is the one the environment exerts on the robot
        (False: the one the robot exerts on the environment, which is negated).
    """

    name: str
    frame: str
    offset_xyz_m: Tuple[float, float, float]
    offset_rpy_rad: Tuple[float, float, float]
    friction: float
    half_length_m: float
    half_width_m: float
    max_normal_force_n: float
    activation: str
    wrench_topic: str
    force_on_n: float
    force_off_n: float
    min_hold_s: float
    wrench_on_robot: bool = True
    surface_normal: Optional[Tuple[float, float, float]] = None
    sensor_frame: str = ''
