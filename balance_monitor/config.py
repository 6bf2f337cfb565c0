# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Parameters of the three stages, and the one place that validates them.

Each parameter is described once (:class:`ParameterSpec`: default, unit, range, whether it may
change at run time). The nodes declare ROS parameters from these specs; the replay reads the
same names from a ROS parameter file. Both turn the values into configurations through the
functions here, so a value that a node rejects is rejected by the replay with the same reason.

Per-contact parameters are templated by the contact's name: ``contacts.<name>.friction``.
"""

from dataclasses import dataclass
import difflib
import math
from pathlib import Path
import re
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from balance_monitor.topic_names import INPUT_TOPICS, is_topic_name, OUTPUT_TOPICS
from balance_monitor.yaml_file import read_yaml, YamlFileError

ALWAYS = 'always'
FORCE = 'force'
ACTIVATIONS = (ALWAYS, FORCE)
# The nodes, whose parameters a parameter file gives section by section.
STAGE_NAMES = ('contact_estimator', 'chebyshev_solver', 'balance_region')


class ConfigError(ValueError):
    """A parameter value is invalid; ``parameter`` names it, ``reason`` says why."""

    def __init__(self, parameter: str, reason: str):
        """
        Build the error.

        :param parameter: full parameter name (``contacts.left_foot.friction``).
        :param reason: what is wrong with its value.
        """
        super().__init__(self._describe(parameter, reason))
        self.parameter = parameter
        self.reason = reason

    @staticmethod
    def _describe(parameter: str, reason: str) -> str:
        return f'parameter {parameter!r}: {reason}'


class ParameterFileError(ConfigError):
    """A parameter file cannot be read or is not one; ``parameter`` is its path."""

    @staticmethod
    def _describe(parameter: str, reason: str) -> str:
        return f'{parameter}: {reason}'


@dataclass(frozen=True)
class ParameterSpec:
    """
    One parameter.

    :ivar name: name (``{name}`` stands for the contact's name in per-contact parameters).
    :ivar default: default value; its Python type is the parameter's type (None: required).
    :ivar description: what it is, shown by ``ros2 param describe``.
    :ivar unit: SI unit, or '' when dimensionless.
    :ivar minimum: inclusive lower bound, for numbers.
    :ivar maximum: inclusive upper bound, for numbers.
    :ivar read_only: True when it can be set only at start-up.
    :ivar kind: ``bool``, ``int``, ``double``, ``string``, ``string_array`` or
        ``double_array``.
    """

    name: str
    default: Any
    description: str
    kind: str
    unit: str = ''
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    read_only: bool = False

    def full_name(self, contact: str = '') -> str:
        """Return the parameter's name, with the contact's name filled in."""
        return self.name.format(name=contact)


def _spec(name, default, kind, description, unit='', minimum=None, maximum=None,
          read_only=False) -> ParameterSpec:
    return ParameterSpec(name, default, description, kind, unit, minimum, maximum, read_only)


# base_pose_type: the message type of base_pose.
BASE_POSE_TYPES = {'pose_stamped': 'geometry_msgs/msg/PoseStamped',
                   'odometry': 'nav_msgs/msg/Odometry'}

COMMON_PARAMETERS = (
    _spec('world_frame', 'world', 'string', 'frame_id of every output', read_only=True),
    _spec('input_timeout_s', 0.5, 'double', 'inputs older than this make the node STALE', 's',
          1e-3, 3600.0),
)

MASS_PARAMETERS = (
    _spec('mass', 0.0, 'double', 'robot mass; 0 takes it from robot_description', 'kg', 0.0,
          1e5),
    _spec('gravity', 9.81, 'double', 'gravity along -z of the world frame', 'm/s^2', 0.1, 100.0),
)

ESTIMATOR_PARAMETERS = COMMON_PARAMETERS + (
    _spec('urdf_path', '', 'string', 'URDF file; empty: listen to robot_description',
          read_only=True),
    _spec('fixed_base', False, 'bool', 'the root link is the world frame (no base_pose)',
          read_only=True),
    _spec('base_pose_type', 'pose_stamped', 'string',
          "type of base_pose: 'pose_stamped' (geometry_msgs/PoseStamped) or 'odometry' "
          '(nav_msgs/Odometry: its pose, whose child_frame_id is the root link or empty)',
          read_only=True),
    _spec('ignore_unknown_joints', False, 'bool',
          'joint_states names the URDF lacks are skipped; false: such a message is rejected',
          read_only=True),
    _spec('max_rate', 0.0, 'double',
          'largest output rate, by joint-state stamps: a joint state sooner after the last '
          'output only moves the model (0: every joint state)', 'Hz', 0.0, 1e4),
    _spec('contacts.names', [], 'string_array', 'candidate contacts', read_only=True),
)

CONTACT_PARAMETERS = (
    _spec('contacts.{name}.frame', '', 'string',
          'model frame whose z axis is the surface normal, into the robot', read_only=True),
    _spec('contacts.{name}.offset_xyz', [0.0, 0.0, 0.0], 'double_array',
          'contact origin in that frame', 'm', read_only=True),
    _spec('contacts.{name}.offset_rpy', [0.0, 0.0, 0.0], 'double_array',
          'contact orientation in that frame (roll pitch yaw, URDF convention)', 'rad',
          read_only=True),
    _spec('contacts.{name}.surface_normal', [0.0, 0.0, 0.0], 'double_array',
          'normal of a fixed surface in world_frame, into the robot (level ground: 0 0 1): '
          "the contact's z axis, its x the frame's x projected on the surface; 0 0 0: the "
          "frame's own axes (a point foot's frame turns with its leg)"),
    _spec('contacts.{name}.friction', 0.7, 'double',
          'friction coefficient of the 4-sided pyramid (Coulomb mu / sqrt(2): inside the cone)',
          '', 0.0, 10.0),
    _spec('contacts.{name}.half_length', 0.0, 'double',
          'half size along the contact x axis; 0 and 0: point contact', 'm', 0.0, 2.0),
    _spec('contacts.{name}.half_width', 0.0, 'double', 'half size along the contact y axis',
          'm', 0.0, 2.0),
    _spec('contacts.{name}.max_normal_force', 2000.0, 'double', 'normal force ceiling', 'N',
          1e-3, 1e6),
    _spec('contacts.{name}.activation', ALWAYS, 'string',
          "'always' or 'force' (active while the sensed normal force says so)", read_only=True),
    _spec('contacts.{name}.wrench_topic', '', 'string',
          'WrenchStamped topic of the force sensor (activation: force)', read_only=True),
    _spec('contacts.{name}.sensor_frame', '', 'string',
          "URDF frame the sensor's wrench is expressed in, whatever the message's frame_id "
          "says (a driver's own frame name); empty: the message's frame_id", read_only=True),
    _spec('contacts.{name}.wrench_on_robot', True, 'bool',
          "the sensor's wrench is the environment's on the robot; false: the robot's on the "
          'environment (negated)'),
    _spec('contacts.{name}.force_on_n', 50.0, 'double',
          'normal force above which the contact becomes active', 'N', 0.0, 1e6),
    _spec('contacts.{name}.force_off_n', 20.0, 'double',
          'normal force below which the contact becomes inactive (< force_on_n)', 'N', 0.0,
          1e6),
    _spec('contacts.{name}.min_hold_s', 0.05, 'double',
          'least time a contact keeps its state after a switch', 's', 0.0, 60.0),
)

SOLVER_PARAMETERS = COMMON_PARAMETERS + MASS_PARAMETERS + (
    _spec('solver', 'daqp', 'string', "QP backend: 'daqp', 'highs' or 'osqp'", read_only=True),
    _spec('radius_tolerance', 1e-4, 'double',
          'relative loss of r allowed to pick the target closest to the measured CoM', '', 0.0,
          9.99e-4),
)

REGION_PARAMETERS = COMMON_PARAMETERS + MASS_PARAMETERS + (
    _spec('solver', 'daqp', 'string', "LP backend: 'daqp', 'highs' or 'osqp'", read_only=True),
    _spec('precision', 1e-3, 'double', 'polygon precision (outer-apex distance)', 'm', 1e-5,
          0.1),
    _spec('contact_tolerance', 1e-3, 'double',
          'contacts moving less than this keep the polygon (positions [m], orientations [rad])',
          'm', 0.0, 0.1),
    _spec('markers_rate', 30.0, 'double', 'rate of region/markers', 'Hz', 0.1, 1000.0),
)
# Each node's top-level parameters (the estimator declares CONTACT_PARAMETERS per contact too).
NODE_PARAMETERS = {'contact_estimator': ESTIMATOR_PARAMETERS,
                   'chebyshev_solver': SOLVER_PARAMETERS,
                   'balance_region': REGION_PARAMETERS}
# Parameters of several nodes that must agree, and why.
SHARED_PARAMETERS = {
    'world_frame': 'each node refuses the contacts and points the others publish',
    'mass': "the solver's radius and the region's polygon are then of different robots",
    'gravity': "the solver's radius and the region's polygon are then of different robots",
}
# What rclpy declares on every node itself (qos_overrides.* too): not the package's to check.
RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')
# The ROS type a parameter file's value gets (rcl's YAML reader), by Python type of the value.
_RCL_KINDS = ((bool, 'bool'), (int, 'int'), (float, 'double'), (str, 'string'))
_KIND_WORDS = {'bool': 'a bool', 'int': 'an integer', 'double': 'a double', 'string': 'a string',
               'bool_array': 'bools', 'int_array': 'integers', 'double_array': 'doubles',
               'string_array': 'strings'}


@dataclass(frozen=True)
class ContactCandidate:
    """
    A contact the estimator may activate.

    :ivar name: the contact's name (its index in ``contacts.names`` identifies it on the wire).
    :ivar frame: model frame; its z axis (after the offset) is the surface normal, into the
        robot.
    :ivar offset_xyz_m: contact origin in ``frame`` [m].
    :ivar offset_rpy_rad: contact orientation in ``frame`` [rad], roll pitch yaw.
    :ivar surface_normal: unit normal of a fixed surface in the world frame, into the robot:
        the contact's z axis instead of the frame's (its x the frame's x projected on the
        surface); None: the frame's orientation.
    :ivar friction: friction coefficient.
    :ivar half_length_m: rectangle half size along the contact x axis [m].
    :ivar half_width_m: rectangle half size along the contact y axis [m].
    :ivar max_normal_force_n: normal force ceiling [N].
    :ivar activation: ``always`` or ``force``.
    :ivar wrench_topic: the sensor's WrenchStamped topic ('' when always active).
    :ivar force_on_n: switch-on normal force [N].
    :ivar force_off_n: switch-off normal force [N].
    :ivar min_hold_s: least time between two switches [s].
    :ivar sensor_frame: the model frame the sensor's wrench is in, instead of the message's
        frame_id ('' to take the frame_id).
    :ivar wrench_on_robot: the sensor's wrench is the one the environment exerts on the robot
        (False: the one the robot exerts on the environment, which is negated).
    """

    name: str
    frame: str
    offset_xyz_m: Tuple[float, float, float]
    offset_rpy_rad: Tuple[float, float, float]
    friction: float
    half_length_m: float
    half_width_m: float
    max_normal_force_n: float
    activation: str
    wrench_topic: str
    force_on_n: float
    force_off_n: float
    min_hold_s: float
    wrench_on_robot: bool = True
    surface_normal: Optional[Tuple[float, float, float]] = None
    sensor_frame: str = ''


Lookup = Callable[[str], Any]


def check_value(spec: ParameterSpec, value, contact: str = ''):
    """
    Return a parameter's value converted to its type, or raise :class:`ConfigError`.

    :param spec: the parameter.
    :param value: the proposed value.
    :param contact: the contact's name, for per-contact parameters.
    """
    name = spec.full_name(contact)
    if spec.kind == 'double':
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(name, f'expected a number, got {value!r}')
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(name, f'must be finite, got {value}')
        if spec.minimum is not None and value < spec.minimum or \
                spec.maximum is not None and value > spec.maximum:
            raise ConfigError(name, f'{value} is outside [{spec.minimum}, {spec.maximum}]'
                              + (f' {spec.unit}' if spec.unit else ''))
    elif spec.kind == 'double_array':
        items = list(value) if isinstance(value, (list, tuple)) else None
        if items is None or len(items) != 3 or not all(
                isinstance(item, (int, float)) and not isinstance(item, bool)
                and math.isfinite(item) for item in items):
            raise ConfigError(name, f'expected 3 finite numbers, got {value!r}')
        value = tuple(float(item) for item in items)
    elif spec.kind == 'string_array':
        if not isinstance(value, (list, tuple)) or not all(isinstance(item, str)
                                                           for item in value):
            raise ConfigError(name, f'expected a list of strings, got {value!r}')
        value = [str(item) for item in value]
    elif spec.kind == 'bool':
        if not isinstance(value, bool):
            raise ConfigError(name, f'expected true or false, got {value!r}')
    elif not isinstance(value, str):
        raise ConfigError(name, f'expected a string, got {value!r}')
    return value


def contact_names(lookup: Lookup) -> list:
    """
    Return the validated ``contacts.names``.

    :param lookup: parameter name -> value (raises KeyError when unset: the default is used).
    :raises ConfigError: repeated or invalid names.
    """
    spec = ESTIMATOR_PARAMETERS[-1]
    names = check_value(spec, _get(lookup, spec))
    if len(set(names)) != len(names):
        raise ConfigError(spec.name, f'names repeat: {names}')
    for name in names:
        if not name or not name.replace('_', '').isalnum():
            raise ConfigError(spec.name, f'{name!r} is not a valid name (letters, digits and '
                              'underscores)')
    return names


def contact_candidates(lookup: Lookup) -> Tuple[ContactCandidate, ...]:
    """
    Build and validate the candidate contacts from parameter values.

    :param lookup: parameter name -> value (raises KeyError when unset: the default is used).
    :raises ConfigError: the first invalid value, by name.
    """
    return tuple(_candidate(lookup, name) for name in contact_names(lookup))


def _get(lookup: Lookup, spec: ParameterSpec, contact: str = ''):
    try:
        return lookup(spec.full_name(contact))
    except KeyError:
        return spec.default


def _candidate(lookup: Lookup, name: str) -> ContactCandidate:
    values = {spec.name.split('.')[-1]: check_value(spec, _get(lookup, spec, name), name)
              for spec in CONTACT_PARAMETERS}
    prefix = f'contacts.{name}.'
    if not values['frame']:
        raise ConfigError(prefix + 'frame', 'required: the model frame of the contact')
    if (values['half_length'] == 0.0) != (values['half_width'] == 0.0):
        raise ConfigError(prefix + 'half_length', 'half_length and half_width must be both 0 '
                          '(point contact) or both positive (surface contact)')
    if values['activation'] not in ACTIVATIONS:
        raise ConfigError(prefix + 'activation',
                          f"expected 'always' or 'force', got {values['activation']!r}")
    if values['activation'] == FORCE:
        topic = values['wrench_topic']
        if not topic:
            raise ConfigError(prefix + 'wrench_topic', "required when activation is 'force'")
        if not is_topic_name(topic):
            raise ConfigError(prefix + 'wrench_topic', f'{topic!r} is not a ROS topic name '
                              '(letters, digits and underscores between slashes, no token '
                              'starting with a digit)')
        if topic.lstrip('/') in INPUT_TOPICS + OUTPUT_TOPICS + ('diagnostics',):
            raise ConfigError(prefix + 'wrench_topic',
                              f'{topic!r} is a topic of balance_monitor itself')
        if values['force_off_n'] >= values['force_on_n']:
            raise ConfigError(prefix + 'force_off_n',
                              f"{values['force_off_n']} N must be below force_on_n "
                              f"({values['force_on_n']} N)")
    normal = values['surface_normal']
    norm = math.sqrt(sum(value * value for value in normal))
    if 0.0 < norm < 1e-6:
        raise ConfigError(prefix + 'surface_normal',
                          f'{list(normal)} is too short to give a direction (0 0 0: none)')
    return ContactCandidate(
        name=name, frame=values['frame'], offset_xyz_m=values['offset_xyz'],
        offset_rpy_rad=values['offset_rpy'], friction=values['friction'],
        half_length_m=values['half_length'], half_width_m=values['half_width'],
        max_normal_force_n=values['max_normal_force'], activation=values['activation'],
        wrench_topic=values['wrench_topic'], force_on_n=values['force_on_n'],
        force_off_n=values['force_off_n'], min_hold_s=values['min_hold_s'],
        wrench_on_robot=values['wrench_on_robot'], sensor_frame=values['sensor_frame'],
        surface_normal=tuple(value / norm for value in normal) if norm else None)


def stage_values(specs: Sequence[ParameterSpec], lookup: Lookup) -> Dict[str, Any]:
    """
    Return the validated values of a stage's top-level parameters, by name.

    :raises ConfigError: the first invalid value.
    """
    values = {spec.name: check_value(spec, _get(lookup, spec)) for spec in specs
              if '{name}' not in spec.name and spec.name != 'contacts.names'}
    if values.get('world_frame') == '':
        raise ConfigError('world_frame', 'required: the frame_id of every input and output')
    solver = values.get('solver')
    if solver is not None and solver not in ('daqp', 'highs', 'osqp'):
        raise ConfigError('solver', f"expected 'daqp', 'highs' or 'osqp', got {solver!r}")
    base_pose_type = values.get('base_pose_type')
    if base_pose_type is not None and base_pose_type not in BASE_POSE_TYPES:
        raise ConfigError('base_pose_type', "expected 'pose_stamped' or 'odometry', got "
                                            f'{base_pose_type!r}')
    return values


def bundled_config(file_name: str) -> Path:
    """
    Return a bundled parameter file: the installed share directory, else the source tree.

    :param file_name: e.g. ``talos.yaml``.
    """
    source = Path(__file__).resolve().parent.parent / 'config' / file_name
    if source.is_file():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('balance_monitor')) / 'config' / file_name
    except (ImportError, KeyError):  # not installed by colcon: PackageNotFoundError
        return source


def read_parameter_file(path, node_name: str, namespace: str = '/') -> Dict[str, Any]:
    """
    Read a ROS 2 parameter file into a flat ``name -> value`` dict for one node.

    The sections apply as rcl applies them to the node ``<namespace>/<node_name>``: each whose
    key matches its full name, in the file's order (a later one wins). A key is a full name
    (``/robot1/contact_estimator``; a bare ``contact_estimator`` is in the root namespace),
    may hold wildcards (``*`` one name, ``**`` any: ``/**``, ``/**/contact_estimator``) and may
    nest under namespace keys (``robot1: {contact_estimator: ...}``). Nested parameter keys
    are joined with dots, as ``--params-file`` does.

    :param namespace: the node's namespace, full form (``/`` or ``/robot1``).
    :raises ParameterFileError: unreadable file, not YAML, not a ROS 2 parameter file, or a
        value ROS 2 types otherwise than its parameter is declared (``30`` for a double), with
        which the node would not start.
    """
    full_name = node_full_name(namespace, node_name)
    flat: Dict[str, Any] = {}
    for section in _node_sections(path, _parameter_document(path), namespace):
        if _addresses(section.pattern, full_name):
            flat.update(section.parameters)
    for name, value in flat.items():
        spec = declared_spec(node_name, name)
        problem = '' if spec is None else _rcl_type_problem(spec, value)
        if problem:
            raise ParameterFileError(str(path), f'parameter {name!r}: {problem}')
    return flat


def node_full_name(namespace: str, node_name: str) -> str:
    """Return a node's full name: ``/contact_estimator``, ``/robot1/contact_estimator``."""
    return f'{namespace.rstrip("/")}/{node_name}'


@dataclass(frozen=True)
class _Section:
    """
    One node section of a parameter file.

    :ivar label: its key as the file writes it (nested keys joined with slashes).
    :ivar pattern: the node names it addresses, a full name with wildcards.
    :ivar parameters: its parameters, flat.
    """

    label: str
    pattern: str
    parameters: Dict[str, Any]


def _addresses(pattern: str, full_name: str) -> bool:
    """Whether a section's key addresses a node: ``*`` matches one name, ``**`` any number."""
    regex = ''.join('(/[^/]+)*' if token == '**' else '/[^/]+' if token == '*' else
                    '/' + re.escape(token) for token in pattern.strip('/').split('/'))
    return re.fullmatch(regex, full_name) is not None


def _parameter_document(path) -> dict:
    try:
        document = read_yaml(path, 'parameter file')
    except YamlFileError as error:
        raise ParameterFileError(str(path), str(error)) from None
    if not isinstance(document, dict):
        raise ParameterFileError(str(path), 'not a ROS 2 parameter file (expected a mapping)')
    return document


def _node_sections(path, document: dict, namespace: str) -> List[_Section]:
    """
    Return a parameter file's node sections, in the file's order.

    :param namespace: the nodes' namespace: a malformed section that may address them is an
        error (the nodes would not start), another one is not this package's.
    :raises ParameterFileError: a section that may address the nodes without a
        ``ros__parameters`` mapping.
    """
    sections: List[_Section] = []
    ours = [node_full_name(namespace, node) for node in STAGE_NAMES]

    def walk(top: str, label: str, body) -> None:
        if isinstance(body, dict) and isinstance(body.get('ros__parameters'), dict):
            parameters: Dict[str, Any] = {}
            _flatten(body['ros__parameters'], '', parameters)
            sections.append(_Section(label, '/' + label.strip('/'), parameters))
        elif isinstance(body, dict) and body and 'ros__parameters' not in body and all(
                isinstance(inner, dict) for inner in body.values()):   # a namespace's nodes
            for key, inner in body.items():
                walk(top, f'{label.rstrip("/")}/{str(key).strip("/")}', inner)
        elif any(_addresses(top, name) or _addresses(f'{top}/**', name) for name in ours):
            raise ParameterFileError(str(path), f'section {top!r} has no ros__parameters mapping')

    for key, body in document.items():
        walk(str(key), str(key), body)
    return sections


def declared_spec(node_name: str, name: str) -> Optional[ParameterSpec]:
    """
    Return the spec of a parameter a node declares, by full name; None for none.

    A per-contact name (``contacts.<contact>.friction``) gets its spec whatever the contact.
    """
    if node_name == 'contact_estimator' and name.startswith('contacts.') and \
            name.count('.') == 2:
        contact = name.split('.')[1]
        return next((spec for spec in CONTACT_PARAMETERS if spec.full_name(contact) == name),
                    None)
    return next((spec for spec in NODE_PARAMETERS.get(node_name, ()) if spec.name == name),
                None)


def undeclared_parameters(path, namespace: str = '/') -> List[str]:
    """
    Say what a parameter file sets that the nodes it addresses do not declare.

    rclpy drops a parameter its node does not declare without a word, so a misspelt one
    (``frition``) leaves the default in place. Each is ``'<section>: <name>: <why>'``: a
    parameter of a section for several nodes (``/**``) when none of them declares it, of a
    node's section when that node does not, a per-contact one also when its contact is not in
    ``contacts.names``. Sections of other nodes, and what rclpy declares on every node, are
    not looked at.

    :param namespace: the nodes' namespace (see :func:`read_parameter_file`).
    :raises ParameterFileError: as :func:`read_parameter_file`.
    """
    contacts = read_parameter_file(path, 'contact_estimator', namespace).get('contacts.names',
                                                                             [])
    undeclared = []
    for section in _node_sections(path, _parameter_document(path), namespace):
        nodes = [node for node in STAGE_NAMES
                 if _addresses(section.pattern, node_full_name(namespace, node))]
        unlisted: Dict[str, List[str]] = {}   # contact -> its parameters, in the file's order
        for name in section.parameters if nodes else ():
            if name in RCLPY_PARAMETERS or name.startswith('qos_overrides.'):
                continue
            specs = [spec for spec in (declared_spec(node, name) for node in nodes) if spec]
            if not specs:
                undeclared.append(f'{section.label}: {name}: ' + _no_such_parameter(nodes, name))
            elif '{name}' in specs[0].name and name.split('.')[1] not in contacts:
                unlisted.setdefault(name.split('.')[1], []).append(name.split('.')[2])
        for contact, names in unlisted.items():
            # A whole contact (with its frame) left out of the list, or a misspelt name.
            close = [] if 'frame' in names else difflib.get_close_matches(contact, contacts, n=1)
            which = names[0] if len(names) == 1 else f'* ({len(names)} parameters)'
            undeclared.append(f'{section.label}: contacts.{contact}.{which}: {contact} is not '
                              'in contacts.names' + (f' (did you mean {close[0]}?)' if close
                                                     else ''))
    return undeclared


def disagreeing_parameters(path, namespace: str = '/') -> List[str]:
    """
    Say which parameters that several nodes declare a file sets differently for them.

    A node refuses the contacts and points the others publish in another ``world_frame``, and
    the solver's radius and the region's polygon describe one robot only with one m g.

    :param namespace: the nodes' namespace (see :func:`read_parameter_file`).
    :raises ConfigError: as :func:`read_config` (an invalid value is left to the nodes' own
        check, which names it).
    """
    parameters = read_config(path, namespace)
    disagreeing = []
    for name, why in SHARED_PARAMETERS.items():
        values = {}
        for node in STAGE_NAMES:
            spec = declared_spec(node, name)
            if spec is None:
                continue
            try:
                values[node] = check_value(spec, _get(parameters[node].__getitem__, spec))
            except ConfigError:   # the node's own check names it
                continue
        if len(set(values.values())) > 1:
            disagreeing.append(f'{name} differs between the nodes ('
                               + ', '.join(f'{node}: {value!r}' for node, value in values.items())
                               + f'): {why}')
    return disagreeing


def parameter_file_warnings(path, namespace: str = '/') -> List[str]:
    """
    Return what looks wrong in a parameter file that the nodes would still start with.

    What they ignore (:func:`undeclared_parameters`) and what they do not agree on
    (:func:`disagreeing_parameters`), a line each.

    :param namespace: the nodes' namespace (see :func:`read_parameter_file`).
    :raises ConfigError: as :func:`read_config`.
    """
    return [f'{entry}: ignored' for entry in undeclared_parameters(path, namespace)] + \
        disagreeing_parameters(path, namespace)


def _no_such_parameter(nodes: Sequence[str], name: str) -> str:
    """Say that no node of ``nodes`` declares ``name``, with the likely fix."""
    others = [node for node in STAGE_NAMES if node not in nodes and declared_spec(node, name)]
    if others:   # in one node's section, a parameter of the others
        return (f'{nodes[0]} has no such parameter ({" and ".join(others)} have it: set it '
                'in /** or in their sections)')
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
    :func:`check_value`.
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
    return (f'{value!r} is read as {_KIND_WORDS[kind]}, and the node takes '
            f'{_KIND_WORDS[spec.kind]} only')


def _flatten(mapping: dict, prefix: str, flat: Dict[str, Any]) -> None:
    for key, value in mapping.items():
        if isinstance(value, dict):
            _flatten(value, f'{prefix}{key}.', flat)
        else:
            flat[f'{prefix}{key}'] = value


def read_config(path: Optional[Path], namespace: str = '/') -> Dict[str, Dict[str, Any]]:
    """
    Return each node's parameters, by node name, from one parameter file (default talos.yaml).

    Each node gets the sections that address it, as ``--params-file`` gives them (see
    :func:`read_parameter_file`): a value set for one node (its ``solver``, its
    ``input_timeout_s``) is not the others'.

    :param namespace: the nodes' namespace, full form (``/`` or ``/robot1``).
    """
    path = Path(path) if path else bundled_config('talos.yaml')
    return {node: read_parameter_file(path, node, namespace) for node in STAGE_NAMES}
