# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The demo, the benchmarks and their helpers: programs, not library modules."""
