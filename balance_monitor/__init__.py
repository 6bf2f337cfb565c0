# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""balance_monitor: static balance of multi-contact robots (ROS-free numeric core and nodes)."""
