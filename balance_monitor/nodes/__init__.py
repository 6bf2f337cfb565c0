# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The ROS 2 nodes of balance_monitor: thin wrappers around the core."""
