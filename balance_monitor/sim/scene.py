# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Simulation scenes (``config/sim/*.yaml``): environment, initial contacts, CoM motion.

Example::

    duration: 12.0              # s, simulated after settling
    timestep: 0.001             # s, physics step (at most 1 ms)
    control_divisor: 10         # the controller runs every 10 physics steps (100 Hz)
    settle_time: 1.0            # s, the robot holds its initial posture before t = 0
    monitor_config: ../talos.yaml   # the monitor's parameter file, relative to this file
    environment:                # static geoms; a box's contact face is its +z face
      - name: ground
        shape: plane            # plane or box
        position: [0.0, 0.0, 0.0]   # m, world frame
        rpy: [0.0, 0.0, 0.0]        # rad, roll pitch yaw
        size: [5.0, 5.0, 0.1]       # m, half sizes (a plane's z unused)
        friction: 1.0           # Coulomb; the monitor is configured with friction / sqrt(2)
    posture:                    # the IK's reference posture over half-sitting [rad]
      arm_left_4_joint: -1.2
    contacts:                   # the active contacts at the start, by monitor contact name
      left_foot:
        surface: ground         # the environment geom it rests on
        position: [0.0, 0.1, 0.0]   # m, world frame, projected onto the surface
        yaw: 0.0                # rad about the surface normal; absent: free (normal only)
        preload: 0.0            # N, normal force the feed-forward asks of it
    com: [0.0, 0.0, 0.87]       # m, world frame: the IK's initial CoM target
    motion:
      speed: 0.02               # m/s, at most 0.03 (quasi-static)
      waypoints: [[0.0, 0.2, 0.87]]   # m, world frame, from the settled CoM on
      track_target: false       # true: the CoM follows set_com_target instead
    noise:                      # optional sensor noise (Gaussian, standard deviations)
      seed: 0
      base_position: 0.0        # m
      base_orientation: 0.0     # rad
      force: 0.0                # N
      torque: 0.0               # N m
    sensor_frames:              # optional: force-torque topic -> URDF frame of its wrench
      left_ankle_ft: leg_left_6_link

Every field but ``posture``, ``noise``, ``sensor_frames``, ``settle_time``, a contact's ``yaw``
and ``preload`` is required; unknown keys are errors. A bad file raises :class:`SceneError`,
a one-line message naming the file and the field.
"""

from dataclasses import dataclass, field, replace
import math
from pathlib import Path
from typing import Dict, Optional, Tuple

from balance_monitor.core.errors import BalanceMonitorError
from balance_monitor.params.parameter_file import read_parameter_file
from balance_monitor.params.specs import ConfigError, contact_candidates
from balance_monitor.robot.candidates import ContactCandidate
from balance_monitor.robot.robots import TALOS_SENSOR_FRAMES
from balance_monitor.sim.robot import SurfaceGeometry
import numpy as np
import yaml

MAX_TIMESTEP_S = 0.001
MAX_SPEED_MPS = 0.03
# The monitor's pyramid at mu / sqrt(2) lies inside Coulomb's cone of mu: scenes must say so.
FRICTION_TOLERANCE = 1e-3
SCENE_KEYS = ('duration', 'timestep', 'control_divisor', 'settle_time', 'monitor_config',
              'environment', 'posture', 'contacts', 'com', 'motion', 'noise', 'sensor_frames')
OPTIONAL_KEYS = ('posture', 'noise', 'sensor_frames', 'settle_time')
SURFACE_KEYS = ('name', 'shape', 'position', 'rpy', 'size', 'friction')
CONTACT_KEYS = ('surface', 'position', 'yaw', 'preload')
MOTION_KEYS = ('speed', 'waypoints', 'track_target')
NOISE_KEYS = ('seed', 'base_position', 'base_orientation', 'force', 'torque')


class SceneError(BalanceMonitorError, ValueError):
    """A scene is unreadable, invalid, or its robot does not settle; one line, naming why."""


@dataclass(frozen=True)
class ContactPlacement:
    """
    An active contact at the start.

    :ivar name: the monitor's contact name.
    :ivar surface: the environment geom it rests on.
    :ivar position_m: the contact frame's origin on the surface, world frame [m].
    :ivar yaw_rad: rotation about the surface normal [rad]; None: free (the IK aligns the
        normal only).
    :ivar preload_n: normal force the gravity feed-forward asks of it [N].
    """

    name: str
    surface: str
    position_m: Tuple[float, float, float]
    yaw_rad: Optional[float]
    preload_n: float


@dataclass(frozen=True)
class Noise:
    """
    Gaussian sensor noise: standard deviations, and the generator's seed.

    :ivar seed: random seed.
    :ivar base_position_m: of each base position coordinate [m].
    :ivar base_orientation_rad: of the base's rotation vector components [rad].
    :ivar force_n: of each force component [N].
    :ivar torque_nm: of each torque component [N m].
    """

    seed: int = 0
    base_position_m: float = 0.0
    base_orientation_rad: float = 0.0
    force_n: float = 0.0
    torque_nm: float = 0.0


@dataclass(frozen=True)
class Scene:
    """
    A validated scene.

    :ivar path: the scene file.
    :ivar name: the file's stem.
    :ivar duration_s: simulated time after settling [s].
    :ivar timestep_s: physics step [s].
    :ivar control_divisor: physics steps per controller update.
    :ivar settle_time_s: time the initial posture is held before t = 0 [s].
    :ivar monitor_config: the monitor's parameter file (absolute path).
    :ivar surfaces: the environment.
    :ivar contact_geometries: every contact candidate of the monitor's configuration.
    :ivar contacts: the active contacts at the start.
    :ivar posture_rad: joint -> reference position of the IK [rad] (over half-sitting).
    :ivar com_m: the IK's initial CoM target, world frame [m].
    :ivar speed_mps: CoM speed along the waypoints [m/s].
    :ivar waypoints_m: CoM waypoints, world frame [m] (n x 3).
    :ivar track_target: the CoM follows :meth:`Simulation.set_com_target` instead.
    :ivar noise: sensor noise.
    :ivar sensor_frames: force-torque topic -> URDF frame its wrench is expressed in.
    """

    path: Path
    name: str
    duration_s: float
    timestep_s: float
    control_divisor: int
    settle_time_s: float
    monitor_config: Path
    surfaces: Tuple[SurfaceGeometry, ...]
    contact_geometries: Tuple[ContactCandidate, ...]
    contacts: Tuple[ContactPlacement, ...]
    posture_rad: Dict[str, float]
    com_m: Tuple[float, float, float]
    speed_mps: float
    waypoints_m: np.ndarray
    track_target: bool
    noise: Noise = field(default_factory=Noise)
    sensor_frames: Dict[str, str] = field(default_factory=dict)

    def surface(self, name: str) -> SurfaceGeometry:
        """Return an environment geom by name."""
        return next(surface for surface in self.surfaces if surface.name == name)

    def geometry(self, name: str) -> ContactCandidate:
        """Return a contact candidate by name."""
        return next(contact for contact in self.contact_geometries if contact.name == name)


class _Checker:
    """Field checks that raise :class:`SceneError` naming the file and the field."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, where: str, reason: str):
        raise SceneError(f'{self.path.name}: {where}: {reason}')

    def mapping(self, value, where: str, keys, optional=()) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f'expected a mapping, got {type(value).__name__}')
        unknown = [key for key in value if key not in keys]
        if unknown:
            self.fail(f'{where}.{unknown[0]}' if where else str(unknown[0]),
                      f'unknown key (expected one of {", ".join(keys)})')
        missing = [key for key in keys if key not in value and key not in optional]
        if missing:
            self.fail(f'{where}.{missing[0]}' if where else missing[0], 'missing')
        return value

    def number(self, value, where: str, low=-math.inf, high=math.inf,
               low_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value):
            self.fail(where, f'expected a finite number, got {value!r}')
        if value < low or (low_open and value == low) or value > high:
            bound = f'> {low}' if low_open else f'>= {low}'
            self.fail(where, f'expected {bound} and <= {high}, got {value}')
        return float(value)

    def vector(self, value, where: str, size: int = 3) -> Tuple[float, ...]:
        if not isinstance(value, (list, tuple)):
            self.fail(where, f'expected {size} numbers, got {type(value).__name__}')
        if len(value) != size:
            self.fail(where, f'expected {size} numbers, got {len(value)}')
        return tuple(self.number(item, f'{where}[{index}]') for index, item in enumerate(value))

    def text(self, value, where: str) -> str:
        if not isinstance(value, str) or not value:
            self.fail(where, f'expected a non-empty string, got {value!r}')
        return value


def monitor_contacts(path: Path, check: _Checker,
                     sensor_frames: Dict[str, str]) -> Tuple[ContactCandidate, ...]:
    """
    Return the contact candidates of a monitor parameter file, as the contact estimator reads them.

    :param path: the ROS 2 parameter file.
    :param check: reports errors against the scene's ``monitor_config`` field.
    :param sensor_frames: force-torque topic -> URDF frame, for candidates without a
        ``sensor_frame``.
    """
    try:
        candidates = contact_candidates(
            read_parameter_file(path, 'contact_estimator').__getitem__)
    except ConfigError as error:
        check.fail('monitor_config', f'{path.name}: {error}')
    return tuple(replace(candidate, sensor_frame=candidate.sensor_frame
                         or sensor_frames.get(candidate.wrench_topic, ''))
                 for candidate in candidates)


def _surface(check: _Checker, index: int, entry) -> SurfaceGeometry:
    where = f'environment[{index}]'
    entry = check.mapping(entry, where, SURFACE_KEYS)
    shape = check.text(entry['shape'], f'{where}.shape')
    if shape not in ('plane', 'box'):
        check.fail(f'{where}.shape', f'expected plane or box, got {shape!r}')
    size = check.vector(entry['size'], f'{where}.size')
    if min(size) <= 0.0:
        check.fail(f'{where}.size', f'half sizes must be > 0, got {list(size)}')
    return SurfaceGeometry(
        name=check.text(entry['name'], f'{where}.name'), shape=shape,
        position_m=check.vector(entry['position'], f'{where}.position'),
        rpy_rad=check.vector(entry['rpy'], f'{where}.rpy'), size_m=size,
        friction=check.number(entry['friction'], f'{where}.friction', 0.0, 10.0, True))


def parse_scene(document, path) -> Scene:
    """
    Validate a scene document.

    :param document: the parsed YAML.
    :param path: the scene file (names it in errors; relative paths are from its folder).
    :raises SceneError: a missing, unknown or invalid field.
    """
    path = Path(path)
    check = _Checker(path)
    if not isinstance(document, dict):
        check.fail('scene', 'expected a mapping at the top level')
    check.mapping(document, '', SCENE_KEYS, OPTIONAL_KEYS)
    timestep = check.number(document['timestep'], 'timestep', 0.0, MAX_TIMESTEP_S, True)
    divisor = document['control_divisor']
    if isinstance(divisor, bool) or not isinstance(divisor, int) or divisor < 1:
        check.fail('control_divisor', f'expected an integer >= 1, got {divisor!r}')
    sensor_frames = dict(TALOS_SENSOR_FRAMES)
    extra = document.get('sensor_frames') or {}
    if not isinstance(extra, dict):
        check.fail('sensor_frames', 'expected a mapping topic: frame')
    sensor_frames.update({str(key): check.text(value, f'sensor_frames.{key}')
                          for key, value in extra.items()})
    config = Path(check.text(document['monitor_config'], 'monitor_config'))
    if not config.is_absolute():
        config = (path.parent / config).resolve()
    if not config.is_file():
        check.fail('monitor_config', f'no such file: {config}')
    geometries = monitor_contacts(config, check, sensor_frames)
    environment = document['environment']
    if not isinstance(environment, list) or not environment:
        check.fail('environment', 'expected a non-empty list of geoms')
    surfaces = tuple(_surface(check, index, entry) for index, entry in enumerate(environment))
    names = [surface.name for surface in surfaces]
    if len(set(names)) != len(names):
        check.fail('environment', f'duplicate names in {names}')
    posture = document.get('posture') or {}
    if not isinstance(posture, dict):
        check.fail('posture', 'expected a mapping joint: position')
    posture = {str(joint): check.number(value, f'posture.{joint}')
               for joint, value in posture.items()}
    contacts_node = document['contacts']
    if not isinstance(contacts_node, dict) or not contacts_node:
        check.fail('contacts', 'expected a non-empty mapping of contact names')
    candidates = {geometry.name: geometry for geometry in geometries}
    placements = []
    for name, entry in contacts_node.items():
        where = f'contacts.{name}'
        if name not in candidates:
            check.fail(where, f'not a contact of {config.name} '
                       f'({", ".join(candidates)})')
        entry = check.mapping(entry, where, CONTACT_KEYS, ('yaw', 'preload'))
        surface = check.text(entry['surface'], f'{where}.surface')
        if surface not in names:
            check.fail(f'{where}.surface', f'no environment geom {surface!r}')
        mu = surfaces[names.index(surface)].friction
        if abs(candidates[name].friction - mu / math.sqrt(2.0)) > FRICTION_TOLERANCE:
            check.fail(f'{where}.surface', f'{config.name} gives {name} friction '
                       f'{candidates[name].friction}, expected {mu / math.sqrt(2.0):.4f} '
                       f'(mu / sqrt(2) of {surface}, mu = {mu})')
        yaw = entry.get('yaw')
        placements.append(ContactPlacement(
            name=name, surface=surface,
            position_m=check.vector(entry['position'], f'{where}.position'),
            yaw_rad=None if yaw is None else check.number(yaw, f'{where}.yaw'),
            preload_n=check.number(entry.get('preload', 0.0), f'{where}.preload', 0.0)))
    motion = check.mapping(document['motion'], 'motion', MOTION_KEYS)
    waypoints = motion['waypoints']
    if not isinstance(waypoints, list):
        check.fail('motion.waypoints', 'expected a list of [x, y, z]')
    waypoints = np.array([check.vector(point, f'motion.waypoints[{index}]')
                          for index, point in enumerate(waypoints)]).reshape(-1, 3)
    track = motion['track_target']
    if not isinstance(track, bool):
        check.fail('motion.track_target', f'expected true or false, got {track!r}')
    noise_node = check.mapping(document.get('noise') or {}, 'noise', NOISE_KEYS, NOISE_KEYS)
    seed = noise_node.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        check.fail('noise.seed', f'expected an integer, got {seed!r}')
    noise = Noise(seed=seed, **{
        attribute: check.number(noise_node.get(key, 0.0), f'noise.{key}', 0.0)
        for key, attribute in (('base_position', 'base_position_m'),
                               ('base_orientation', 'base_orientation_rad'),
                               ('force', 'force_n'), ('torque', 'torque_nm'))})
    return Scene(
        path=path, name=path.stem,
        duration_s=check.number(document['duration'], 'duration', 0.0, 600.0, True),
        timestep_s=timestep, control_divisor=divisor,
        settle_time_s=check.number(document.get('settle_time', 1.0), 'settle_time', 0.1, 10.0),
        monitor_config=config, surfaces=surfaces, contact_geometries=geometries,
        contacts=tuple(placements), posture_rad=posture,
        com_m=check.vector(document['com'], 'com'),
        speed_mps=check.number(motion['speed'], 'motion.speed', 0.0, MAX_SPEED_MPS, True),
        waypoints_m=waypoints, track_target=track, noise=noise, sensor_frames=sensor_frames)


def load_scene(path) -> Scene:
    """
    Read and validate a scene file.

    :param path: the YAML file.
    :raises SceneError: unreadable, not YAML, or invalid (the message names the field).
    """
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except OSError as error:
        raise SceneError(f'{path.name}: cannot read: {error.strerror}') from None
    except yaml.YAMLError as error:
        raise SceneError(f'{path.name}: not YAML: {" ".join(str(error).split())}') from None
    return parse_scene(document, path)
