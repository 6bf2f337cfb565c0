# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Reading a YAML file as rcl reads a parameter file, its problems said in one line.

The nodes' parameter files are read by rcl, whose scalars are not PyYAML's: ``1e-3`` is a
double there (PyYAML: the string '1e-3', YAML 1.1 wanting a dot), ``1_000.0`` a string
(PyYAML: 1000.0), ``010`` the integer 8 and ``~`` the string '~'. The package's own reading of
those files (the replay, check-config), and of its scenario files, types plain scalars as rcl
does (:func:`rcl_scalar`); quoted ones stay strings. PyYAML's error text spans several lines:
here it is one.
"""

import math
from pathlib import Path
import re
import sys

import yaml

_TRUE = ('y', 'Y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON')
_FALSE = ('n', 'N', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF')
# C's strtol in base 0, which rcl uses: hexadecimal, octal (a leading 0) or decimal, all of it.
_INTEGER = re.compile(r'[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_INT64 = range(-2 ** 63, 2 ** 63)
# C's hexadecimal floats (strtod takes them, float() does not): 0x1p3, -0x1.8p-2.
_HEX_FLOAT = re.compile(r'[+-]?0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)([pP][+-]?\d+)?')
# YAML's spellings of infinity and NaN, which rcl takes besides C's strtod.
_YAML_SPECIAL = re.compile(r'[+-]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)')
_PLAIN_TAG = 'tag:balance_monitor,2026:rcl-plain-scalar'


class YamlFileError(ValueError):
    """A YAML file that cannot be read or parsed; the message is one line, without the path."""


def rcl_scalar(text: str):
    """
    Return a plain (unquoted) scalar as rcl's parameter-file reader types it.

    A bool (``true``, ``yes``, ``on``, ``y`` and their negations, in three cases), else an
    integer as C's ``strtol`` reads all of it (64 bits), else a double as ``strtod`` does
    (hexadecimal floats, ``inf``, ``nan``, YAML's ``.inf``; out of range: a string), else the
    string. An empty scalar is None (rcl refuses the file).
    """
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if not text:
        return None
    if _INTEGER.fullmatch(text):
        digits = text.lstrip('+-')
        base = 16 if digits[:2] in ('0x', '0X') else 8 if len(digits) > 1 and \
            digits[0] == '0' else 10
        value = int(text, base)
        if value in _INT64:
            return value
    if _YAML_SPECIAL.fullmatch(text):
        return float(text.replace('.', '', 1))
    return _c_double(text)


def _c_double(text: str):
    """Return ``strtod``'s double of all of ``text``, or ``text`` where it would not take it."""
    if '_' in text:   # Python's float() takes 1_000.0; strtod does not
        return text
    try:
        value = float(text)
    except ValueError:
        if not _HEX_FLOAT.fullmatch(text):   # float.fromhex takes 'abc' (2748.0) too
            return text
        try:
            value = float.fromhex(text)
        except (ValueError, OverflowError):
            return text
    overflow = math.isinf(value) and 'inf' not in text.lower()
    # strtod's ERANGE below the smallest normal double, or at 0 from a nonzero mantissa.
    unsigned = text.lower().lstrip('+-')
    mantissa = unsigned[2:].split('p')[0] if unsigned.startswith('0x') else unsigned.split('e')[0]
    underflow = 0.0 < abs(value) < sys.float_info.min or (
        value == 0.0 and any(digit in '123456789abcdef' for digit in mantissa))
    return text if overflow or underflow else value   # out of range: rcl keeps the text


class _RclLoader(yaml.SafeLoader):
    """PyYAML's safe loader, with plain scalars typed by :func:`rcl_scalar`."""

    def resolve(self, kind, value, implicit):
        """Tag a plain scalar for :func:`rcl_scalar`; leave everything else to PyYAML."""
        if kind is yaml.ScalarNode and implicit[0]:
            return _PLAIN_TAG
        return super().resolve(kind, value, implicit)


_RclLoader.add_constructor(
    _PLAIN_TAG, lambda loader, node: rcl_scalar(loader.construct_scalar(node)))


def read_yaml(path, what: str):
    """
    Return the document of a UTF-8 YAML file, its plain scalars typed as rcl types them.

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
        return yaml.load(text, Loader=_RclLoader)   # a SafeLoader: builds no objects
    except yaml.YAMLError as error:
        problem = getattr(error, 'problem', None) or str(error).strip().splitlines()[0]
        mark = getattr(error, 'problem_mark', None)
        where = '' if mark is None else f' (line {mark.line + 1}, column {mark.column + 1})'
        raise YamlFileError(f'not valid YAML: {problem}{where}') from None
