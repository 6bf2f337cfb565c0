# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Conversions between ROS 2 messages and balance_monitor core types."""
