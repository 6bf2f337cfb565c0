# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Proven CoM radii from a Chebyshev ball radius.

Moving the CoM horizontally by ``delta`` changes the gravity moment by ``m g |delta|`` (a pure
moment about a horizontal axis). The CoM stays balanced as long as the contacts can absorb that
moment with wrench changes that stay inside their Chebyshev balls (radius r each). Two ways to
absorb it are proven here; the larger radius wins and the result says which:

- ``surface_moment_share``: each of the ``l_s`` surface contacts takes ``1/l_s`` of the moment as
  a pure moment (a wrench change of norm ``m g |delta| / l_s``), point contacts take nothing:
  ``r_com = l_s r / (m g)``. With only surface contacts this is the seed paper's ``l r / (m g)``.
- ``least_norm_redistribution``: the minimum-norm set of wrench changes (forces and, for
  surfaces, moments) that sums to the pure moment, with no net force; each contact's change is
  ``B_i (delta_y, -delta_x)`` and ``r_com = r / (m g max_i ||B_i||_2)``. Point contacts take part
  through force couples; it exists only if the contacts can make every horizontal moment.

``none`` (``r_com = 0``) when neither applies: e.g. point contacts on one line.
"""

import math
from typing import NamedTuple

from balance_monitor.core.equilibrium import EquilibriumModel, least_norm_solution
import numpy as np

SURFACE_MOMENT_SHARE = 'surface_moment_share'
LEAST_NORM_REDISTRIBUTION = 'least_norm_redistribution'
NO_BOUND = 'none'

_MOMENT_RESIDUAL_TOLERANCE = 1e-9
_TIE_TOLERANCE = 1e-9

# Unit horizontal moments about x and y: the columns the redistribution must produce.
_MOMENT_AXES = np.zeros((6, 2))
_MOMENT_AXES[3, 0] = _MOMENT_AXES[4, 1] = 1.0
_MOMENT_AXES.flags.writeable = False
# Column pairs whose products give (x0 x0, x0 x1, x1 x1) of an n x 2 matrix.
_GRAM_LEFT = np.array([0, 0, 1])
_GRAM_RIGHT = np.array([0, 1, 1])


class ComRadius(NamedTuple):
    """
    A proven CoM radius.

    :ivar radius_m: every horizontal CoM within this distance of the target is balanced [m].
    :ivar bound: which proof gives it (see the module docstring).
    """

    radius_m: float
    bound: str


def surface_moment_share_factor(model: EquilibriumModel) -> float:
    """Return ``l_s``: the number of surface contacts, each taking a share of the moment."""
    return float(model.layout.surface_count)


def least_norm_redistribution_factor(model: EquilibriumModel) -> float:
    """
    Return ``1 / max_i ||B_i||_2`` for the minimum-norm pure-moment redistribution, or 0.

    :param model: the equilibrium model (its grasp matrix, local wrench coordinates).
    """
    redistribution = least_norm_solution(model.grasp, _MOMENT_AXES, model.grasp_gram)
    residual = np.abs(model.grasp @ redistribution - _MOMENT_AXES).max()
    if not residual <= _MOMENT_RESIDUAL_TOLERANCE:  # also catches NaN
        return 0.0
    # Spectral norm of each contact's n_i x 2 block from its 2 x 2 Gram matrix [[a, b], [b, c]].
    grams = model.layout.contact_sums @ (redistribution[:, _GRAM_LEFT] *
                                         redistribution[:, _GRAM_RIGHT])
    largest_eigenvalue = max(0.5 * (a + c) + math.sqrt(0.25 * (a - c) ** 2 + b * b)
                             for a, b, c in grams.tolist())
    largest_gain = math.sqrt(largest_eigenvalue)
    return 1.0 / largest_gain if largest_gain > 0.0 else 0.0


def proven_com_radius(model: EquilibriumModel, ball_radius_n: float) -> ComRadius:
    """
    Return the largest CoM radius that one of the proofs guarantees.

    :param model: the equilibrium model the ball radius was computed for.
    :param ball_radius_n: certified Chebyshev radius r of every contact's ball [N].
    """
    if ball_radius_n <= 0.0:
        return ComRadius(0.0, NO_BOUND)
    factor, bound = surface_moment_share_factor(model), SURFACE_MOMENT_SHARE
    least_norm = least_norm_redistribution_factor(model)
    # Ties (double support: equal to 1e-12) go to the paper's proof, so the name is stable.
    if least_norm > factor * (1.0 + _TIE_TOLERANCE):
        factor, bound = least_norm, LEAST_NORM_REDISTRIBUTION
    if factor <= 0.0:
        return ComRadius(0.0, NO_BOUND)
    return ComRadius(factor * ball_radius_n / model.weight_n, bound)
