# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Reading a YAML file, its problems said in one line (PyYAML's own text spans several)."""

from pathlib import Path

import yaml


class YamlFileError(ValueError):
    """A YAML file that cannot be read or parsed; the message is one line, without the path."""


def read_yaml(path, what: str):
    """
    Return the document of a UTF-8 YAML file.

    :param path: the file.
    :param what: what the file is, for the message (``parameter file``).
    :raises YamlFileError: unreadable, not UTF-8, or not valid YAML (the problem and where).
    """
    try:
        text = Path(path).read_text(encoding='utf-8')
    except OSError as error:
        raise YamlFileError(f'cannot read the {what}: {error.strerror or error}') from None
    except UnicodeDecodeError:
        raise YamlFileError(f'cannot read the {what}: not UTF-8 text') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        problem = getattr(error, 'problem', None) or str(error).strip().splitlines()[0]
        mark = getattr(error, 'problem_mark', None)
        where = '' if mark is None else f' (line {mark.line + 1}, column {mark.column + 1})'
        raise YamlFileError(f'not valid YAML: {problem}{where}') from None
