# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Reading a scenario file (see :mod:`balance_monitor.core.scenario` for its fields)."""

from pathlib import Path

from balance_monitor.core.scenario import parse_scenario, Scenario, ScenarioError
from balance_monitor.params.parameter_file import read_yaml, YamlFileError


def load_scenario(path) -> Scenario:
    """
    Read and validate a scenario file.

    :param path: the YAML file.
    :raises ScenarioError: when the file is unreadable or invalid.
    """
    path = Path(path)
    try:
        document = read_yaml(path, 'scenario file')
    except YamlFileError as error:
        raise ScenarioError(path, str(error)) from None
    return parse_scenario(document, path)
