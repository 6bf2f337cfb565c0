# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
ROS 2 parameter files, read as rcl and rclpy read them for balance_monitor's nodes.

The replay, ``check-config``, the recording generator and the latency benchmark read the
nodes' parameter file themselves; what they read must be what the nodes get:

* the sections a node gets (each whose key matches its full name, wildcards and nested
  namespace keys included, in the file's order, a later one winning);
* the values ROS 2 types otherwise than declared, with which a node would not start (``30``
  for a double: rcl types a value as YAML writes it, and rclpy converts none);
* what the nodes still start with but that looks wrong: a parameter they do not declare,
  which rclpy drops without a word (a misspelling), and a parameter several nodes declare
  that the file sets apart for them.

The YAML is read as rcl reads it, its problems said in one line. rcl's scalars are not
PyYAML's: ``1e-3`` is a double there (PyYAML: the string '1e-3', YAML 1.1 wanting a dot),
``1_000.0`` a string (PyYAML: 1000.0), ``010`` the integer 8 and ``~`` the string '~'. The
package's own reading of those files (the replay, check-config), and of its scenario files,
types plain scalars as rcl does (:func:`rcl_scalar`); quoted ones stay strings. PyYAML's error
text spans several lines: here it is one.
"""

import difflib
import math
from pathlib import Path
import re
import sys
from typing import Any, Dict, List, NamedTuple, Optional, Sequence

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.params.specs import (bundled_config, check_value, ConfigError,
                                          CONTACT_PARAMETERS, declared_spec, NODE_PARAMETERS,
                                          ParameterFileError, ParameterSpec, STAGE_NAMES)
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


class YamlFileError(BalanceMonitorError, ValueError):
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


# Parameters of several nodes that must agree, and why.
SHARED_PARAMETERS = {
    'world_frame': 'each node refuses the contacts and points the others publish',
    'mass': "the solver's radius and the region's polygon are then of different robots",
    'gravity': "the solver's radius and the region's polygon are then of different robots",
}
# What rclpy declares on every node itself, besides the qos_overrides.* of its topics.
RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')
# The ROS type a parameter file's value gets (rcl's YAML reader), by Python type of the value.
_RCL_KINDS = ((bool, 'bool'), (int, 'int'), (float, 'double'), (str, 'string'))
_KIND_WORDS = {'bool': 'a bool', 'int': 'an integer', 'double': 'a double', 'string': 'a string',
               'bool_array': 'bools', 'int_array': 'integers', 'double_array': 'doubles',
               'string_array': 'strings'}


class Section(NamedTuple):
    """
    One node section of a parameter file.

    :ivar label: its key as the file writes it (nested keys joined with slashes).
    :ivar pattern: the node names it addresses: a full name, with wildcards.
    :ivar parameters: its parameters, flat (nested keys joined with dots).
    """

    label: str
    pattern: str
    parameters: Dict[str, Any]


def declared_by_rclpy(name: str) -> bool:
    """Whether rclpy declares a parameter on every node itself (not this package's to check)."""
    return name in RCLPY_PARAMETERS or name.startswith('qos_overrides.')


def node_full_name(namespace: str, node_name: str) -> str:
    """Return a node's full name: ``/contact_estimator``, ``/robot1/contact_estimator``."""
    return f'{namespace.rstrip("/")}/{node_name}'


def addresses(pattern: str, full_name: str) -> bool:
    """Whether a section's key addresses a node: ``*`` matches one name, ``**`` any number."""
    regex = ''.join('(/[^/]+)*' if token == '**' else '/[^/]+' if token == '*' else
                    '/' + re.escape(token) for token in pattern.strip('/').split('/'))
    return re.fullmatch(regex, full_name) is not None


class ParameterFile:
    """
    A ROS 2 parameter file, read once.

    A key is a node's full name (``/robot1/contact_estimator``; a bare ``contact_estimator`` is
    in the root namespace), may hold wildcards (``/**``, ``/**/contact_estimator``,
    ``/robot1/*``) and may nest under namespace keys (``robot1: {contact_estimator: ...}``).

    :param path: the file.
    :raises ParameterFileError: unreadable, not YAML, or not a ROS 2 parameter file.
    """

    def __init__(self, path):
        """Read the file and its node sections."""
        self.path = Path(path)
        try:
            document = read_yaml(self.path, 'parameter file')
        except YamlFileError as error:
            raise ParameterFileError(str(self.path), str(error)) from None
        if not isinstance(document, dict):
            raise ParameterFileError(str(self.path),
                                     'not a ROS 2 parameter file (expected a mapping)')
        self.sections: List[Section] = []
        # Top-level keys of sections without ros__parameters: an error for the nodes they
        # may address (those would not start), none of this package's business otherwise.
        self._malformed: List[str] = []
        for key, body in document.items():
            self._walk(str(key), str(key), body)

    def _walk(self, top: str, label: str, body) -> None:
        if isinstance(body, dict) and isinstance(body.get('ros__parameters'), dict):
            parameters: Dict[str, Any] = {}
            _flatten(body['ros__parameters'], '', parameters)
            self.sections.append(Section(label, '/' + label.strip('/'), parameters))
        elif isinstance(body, dict) and body and 'ros__parameters' not in body and all(
                isinstance(inner, dict) for inner in body.values()):   # a namespace's nodes
            for key, inner in body.items():
                self._walk(top, f'{label.rstrip("/")}/{str(key).strip("/")}', inner)
        else:
            self._malformed.append(top)

    def parameters(self, node_name: str, namespace: str = '/') -> Dict[str, Any]:
        """
        Return what a node gets from the file: ``name -> value``, flat.

        :param namespace: the node's namespace, full form (``/`` or ``/robot1``).
        :raises ParameterFileError: a section that may address the node without a
            ``ros__parameters`` mapping, or a value ROS 2 types otherwise than the node
            declares it, with which the node would not start.
        """
        full_name = node_full_name(namespace, node_name)
        for top in self._malformed:
            if addresses(top, full_name) or addresses(f'{top}/**', full_name):
                raise ParameterFileError(str(self.path),
                                         f'section {top!r} has no ros__parameters mapping')
        flat: Dict[str, Any] = {}
        for section in self.sections:
            if addresses(section.pattern, full_name):
                flat.update(section.parameters)
        for name, value in flat.items():
            spec = declared_spec(node_name, name)
            problem = '' if spec is None else _rcl_type_problem(spec, value)
            if problem:
                raise ParameterFileError(str(self.path), f'parameter {name!r}: {problem}')
        return flat

    def by_node(self, namespace: str = '/') -> Dict[str, Dict[str, Any]]:
        """
        Return each node's parameters, by node name (see :meth:`parameters`).

        :raises ParameterFileError: as :meth:`parameters`.
        """
        return {node: self.parameters(node, namespace) for node in STAGE_NAMES}

    def undeclared(self, namespace: str = '/') -> List[str]:
        """
        Say what the file sets that the nodes it addresses do not declare.

        rclpy drops a parameter its node does not declare without a word, so a misspelt one
        (``frition``) leaves the default in place. Each is ``'<section>: <name>: <why>'``: a
        parameter of a section for several nodes (``/**``) when none of them declares it, of a
        node's section when that node does not, a per-contact one also when its contact is not
        in ``contacts.names``. Sections of other nodes, and what rclpy declares on every node,
        are not looked at.

        :raises ParameterFileError: as :meth:`parameters`.
        """
        contacts = self.parameters('contact_estimator', namespace).get('contacts.names', [])
        undeclared = []
        for section in self.sections:
            nodes = [node for node in STAGE_NAMES
                     if addresses(section.pattern, node_full_name(namespace, node))]
            unlisted: Dict[str, List[str]] = {}   # contact -> its parameters, in file order
            for name in section.parameters if nodes else ():
                if declared_by_rclpy(name):
                    continue
                specs = [spec for spec in (declared_spec(node, name) for node in nodes) if spec]
                if not specs:
                    undeclared.append(f'{section.label}: {name}: ' + no_such_parameter(
                        nodes, name, ': set it in /** or in their sections'))
                elif '{name}' in specs[0].name and name.split('.')[1] not in contacts:
                    unlisted.setdefault(name.split('.')[1], []).append(name.split('.')[2])
            for contact, names in unlisted.items():
                # A whole contact (with its frame) left out of the list, or a misspelt name.
                close = [] if 'frame' in names else difflib.get_close_matches(contact, contacts,
                                                                              n=1)
                which = names[0] if len(names) == 1 else f'* ({len(names)} parameters)'
                undeclared.append(f'{section.label}: contacts.{contact}.{which}: {contact} is '
                                  'not in contacts.names'
                                  + (f' (did you mean {close[0]}?)' if close else ''))
        return undeclared

    def disagreeing(self, namespace: str = '/') -> List[str]:
        """
        Say which parameters that several nodes declare the file sets differently for them.

        A node refuses the contacts and points the others publish in another
        ``world_frame``, and the solver's radius and the region's polygon describe one robot
        only with one m g. An invalid value is left to the nodes' own check, which names it.

        :raises ParameterFileError: as :meth:`parameters`.
        """
        parameters = self.by_node(namespace)
        disagreeing = []
        for name, why in SHARED_PARAMETERS.items():
            values = {}
            for node in STAGE_NAMES:
                spec = declared_spec(node, name)
                if spec is None:
                    continue
                try:
                    values[node] = check_value(spec, parameters[node].get(name, spec.default))
                except ConfigError:   # the node's own check names it
                    continue
            if len(set(values.values())) > 1:
                disagreeing.append(f'{name} differs between the nodes ('
                                   + ', '.join(f'{node}: {value!r}'
                                               for node, value in values.items())
                                   + f'): {why}')
        return disagreeing

    def warnings(self, namespace: str = '/') -> List[str]:
        """
        Return what looks wrong in the file that the nodes would still start with, a line each.

        What they ignore (:meth:`undeclared`) and what they do not agree on
        (:meth:`disagreeing`).

        :raises ParameterFileError: as :meth:`parameters`.
        """
        return [f'{entry}: ignored' for entry in self.undeclared(namespace)] + \
            self.disagreeing(namespace)


def read_parameter_file(path, node_name: str, namespace: str = '/') -> Dict[str, Any]:
    """Return what a node gets from a parameter file (see :meth:`ParameterFile.parameters`)."""
    return ParameterFile(path).parameters(node_name, namespace)


def read_config(path: Optional[Path], namespace: str = '/') -> Dict[str, Dict[str, Any]]:
    """
    Return each node's parameters, by node name, from one parameter file (default talos.yaml).

    Each node gets the sections that address it, as ``--params-file`` gives them: a value set
    for one node (its ``solver``, its ``input_timeout_s``) is not the others'.

    :param namespace: the nodes' namespace, full form (``/`` or ``/robot1``).
    :raises ParameterFileError: as :meth:`ParameterFile.parameters`.
    """
    return ParameterFile(Path(path) if path else bundled_config('talos.yaml')).by_node(namespace)


def no_such_parameter(nodes: Sequence[str], name: str, remedy: str = '') -> str:
    """
    Say that no node of ``nodes`` declares ``name``, with the likely fix.

    :param nodes: the nodes given the parameter, by stage name.
    :param remedy: what to do when the other nodes have it (where to set it instead).
    """
    others = [node for node in STAGE_NAMES if node not in nodes and declared_spec(node, name)]
    if others:   # given to one node, a parameter of the others
        return f'{nodes[0]} has no such parameter ({" and ".join(others)} have it{remedy})'
    known = [spec.name for node in nodes for spec in NODE_PARAMETERS[node]]
    if name.startswith('contacts.') and name.count('.') == 2:
        known += [spec.full_name(name.split('.')[1]) for spec in CONTACT_PARAMETERS]
    close = difflib.get_close_matches(name, known, n=1)
    reason = 'no balance_monitor node has this parameter' if len(nodes) > 1 else \
        f'{nodes[0]} has no such parameter'
    return reason + (f' (did you mean {close[0]}?)' if close else '')


def _rcl_kind(value) -> Optional[str]:
    """Return the ROS type rcl gives a parameter file's value; 'mixed' for a mixed list."""
    if isinstance(value, list):
        kinds = {_rcl_kind(item) for item in value}
        if len(kinds) != 1:
            return 'mixed' if kinds else None
        kind = kinds.pop()
        return None if kind is None or kind.endswith(('_array', 'mixed')) else kind + '_array'
    return next((kind for python_type, kind in _RCL_KINDS if isinstance(value, python_type)),
                None)


def _rcl_type_problem(spec: ParameterSpec, value) -> str:
    """
    Say why a node would not start with this value from a parameter file; '' if it would.

    rcl types each value as YAML writes it and rclpy converts none, so a whole number for a
    double (``30``, ``[0, 0, 1]``) is an integer there, which the node refuses, and a list of
    mixed types (``[0, 0.5]``) is refused by rcl itself. Values of no ROS type are left to
    :func:`~balance_monitor.params.specs.check_value`.
    """
    kind = _rcl_kind(value)
    if kind == 'mixed':
        doubles = [float(item) for item in value] if all(
            type(item) in (int, float) for item in value) else None
        return (f'{value} mixes types: rcl reads a list of one type only'
                + (f' (write {doubles})' if doubles is not None else ''))
    if kind is None or kind == spec.kind:
        return ''
    if (kind, spec.kind) in (('int', 'double'), ('int_array', 'double_array')):
        written = [float(item) for item in value] if isinstance(value, list) else float(value)
        return (f'{value} is read as {_KIND_WORDS[kind]}, and the node takes '
                f'{_KIND_WORDS[spec.kind]} only (ROS 2 converts none): write {written}')
    whole = (kind, spec.kind) == ('double', 'int') and value.is_integer()
    return (f'{value!r} is read as {_KIND_WORDS[kind]}, and the node takes '
            f'{_KIND_WORDS[spec.kind]} only' + (f': write {int(value)}' if whole else ''))


def _flatten(mapping: dict, prefix: str, flat: Dict[str, Any]) -> None:
    for key, value in mapping.items():
        if isinstance(value, dict):
            _flatten(value, f'{prefix}{key}.', flat)
        else:
            flat[f'{prefix}{key}'] = value
