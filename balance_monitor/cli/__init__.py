# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The ``balance-monitor`` command."""
