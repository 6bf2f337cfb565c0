# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The numeric core, free of ROS: wrench cones, the Chebyshev centre, the polygon and margins."""
