# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The error of an unusable input, shared by the message readers and the estimator."""


class InputError(ValueError):
    """An input message or reading is unusable: it is dropped; the text names what and why."""
