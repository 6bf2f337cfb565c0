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
import math
from pathlib import Path
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.core.qp_backends import DEFAULT_SOLVER, SOLVER_NAMES
from balance_monitor.params.topic_names import INPUT_TOPICS, is_topic_name, OUTPUT_TOPICS
from balance_monitor.robot.candidates import ACTIVATIONS, ALWAYS, ContactCandidate, FORCE

# The nodes, whose parameters a parameter file gives section by section.
STAGE_NAMES = ('contact_estimator', 'chebyshev_solver', 'balance_region')


class ConfigError(BalanceMonitorError, ValueError):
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
    _spec('input_queue_depth', 200, 'int',
          'messages each input subscription keeps while the node is busy (sensor-data QoS, '
          'best effort and volatile, this deep): a stall shorter than depth / rate, or a burst '
          'of fewer than depth messages, loses none; 1 keeps only the newest', '', 1, 10000,
          read_only=True),
    _spec('handler_timing', False, 'bool',
          "report in /diagnostics the CPU time of the node's thread in each input topic's "
          'handler (handler_cpu_us.<topic>: µs a message, mean over the report period; the '
          'nodes only, not the replay)'),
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
          "says (a driver's own frame name; universe: the world frame); empty: the message's "
          'frame_id', read_only=True),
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

# The region keeps its polygon, and the solver (with max_solve_rate) its last solve, while the
# contacts move less than this.
CONTACT_TOLERANCE = _spec(
    'contact_tolerance', 1e-3, 'double',
    'contacts moving less than this keep the polygon and, with max_solve_rate, the last solve '
    '(positions [m], orientations [rad])', 'm', 0.0, 0.1)

# The backends a solver parameter takes: 'daqp', 'highs' or 'osqp'.
_SOLVER_CHOICES = ', '.join(repr(name) for name in SOLVER_NAMES[:-1]) + \
    f' or {SOLVER_NAMES[-1]!r}'

SOLVER_PARAMETERS = COMMON_PARAMETERS + MASS_PARAMETERS + (
    _spec('solver', DEFAULT_SOLVER, 'string', f'QP backend: {_SOLVER_CHOICES}', read_only=True),
    _spec('radius_tolerance', 1e-4, 'double',
          'relative loss of r allowed to pick the target closest to the measured CoM', '', 0.0,
          9.99e-4),
    _spec('max_solve_rate', 0.0, 'double',
          "largest rate of the solves, by the contacts' stamps: contacts sooner after the last "
          'solve give no target or radii, unless the active contacts changed or moved more '
          'than contact_tolerance (0: every contact set; the margins keep their rate)', 'Hz',
          0.0, 10000.0),
    CONTACT_TOLERANCE,
)

REGION_PARAMETERS = COMMON_PARAMETERS + MASS_PARAMETERS + (
    _spec('solver', DEFAULT_SOLVER, 'string', f'LP backend: {_SOLVER_CHOICES}', read_only=True),
    _spec('precision', 1e-3, 'double', 'polygon precision (outer-apex distance)', 'm', 1e-5,
          0.1),
    CONTACT_TOLERANCE,
    _spec('markers_rate', 30.0, 'double', 'rate of region/markers', 'Hz', 0.1, 1000.0),
)
# Each node's top-level parameters (the estimator declares CONTACT_PARAMETERS per contact too).
NODE_PARAMETERS = {'contact_estimator': ESTIMATOR_PARAMETERS,
                   'chebyshev_solver': SOLVER_PARAMETERS,
                   'balance_region': REGION_PARAMETERS}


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
        _check_range(spec, name, value)
    elif spec.kind == 'int':
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(name, f'expected an integer, got {value!r}')
        _check_range(spec, name, value)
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


def _check_range(spec: ParameterSpec, name: str, value) -> None:
    if spec.minimum is not None and value < spec.minimum or \
            spec.maximum is not None and value > spec.maximum:
        raise ConfigError(name, f'{value} is outside [{spec.minimum}, {spec.maximum}]'
                          + (f' {spec.unit}' if spec.unit else ''))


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
    if solver is not None and solver not in SOLVER_NAMES:
        raise ConfigError('solver', f'expected {_SOLVER_CHOICES}, got {solver!r}')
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
    source = Path(__file__).resolve().parents[2] / 'config' / file_name
    if source.is_file():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('balance_monitor')) / 'config' / file_name
    except (ImportError, KeyError, OSError):  # not installed by colcon, or no ament index
        return source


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
