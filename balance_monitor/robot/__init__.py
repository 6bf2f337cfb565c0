# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The robot: its pinocchio model, the contact estimator and the bundled robot models."""
