# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""What a user writes: the parameter specs, the parameter and scenario files, topic names."""
