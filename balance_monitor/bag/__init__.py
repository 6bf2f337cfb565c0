# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Recordings: the replay, the synthetic recording, play and record, margin agreement."""
