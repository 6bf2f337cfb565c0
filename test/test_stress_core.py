# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""A short run of stress_core.py's ill-conditioned sets: the core's properties hold on them."""

import pytest
from stress_core import stress


@pytest.mark.slow
def test_ill_conditioned_random_sets_keep_the_core_properties():
    # Before the polygon's vertices were a hull, set 265 of these gave a polygon with a
    # reversed edge.
    failures, counts = stress(600, seed=1, extreme=True)
    assert failures == []
    assert counts['chebyshev feasible, polygon feasible'] >= 150
    assert counts['chebyshev infeasible, polygon infeasible'] >= 150
