# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The per-node stages, free of rclpy, their health records and the wiring between them."""
