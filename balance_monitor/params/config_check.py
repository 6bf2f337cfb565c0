# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
A parameter file checked against a robot's URDF, offline, in one configuration of the robot.

The robot's base (the URDF's root link) is at the world origin, level, unless a base pose is
given, and its joints at zero unless given; a mimic joint follows the joint it mimics. Every
candidate contact is placed as the estimator places it (frame, offset, surface normal),
whatever its activation, and the chosen ones (all by default) are analysed as
``balance-monitor analyze`` analyses a scenario: the model's CoM is the CoM evaluated and the
target's reference. What is found before a robot runs: frames the URDF lacks, a contact whose
normal points down (a frame whose z axis is not the surface normal into the robot), a region
that is empty or leaves the CoM outside.
"""

from dataclasses import dataclass
import math
from typing import Dict, Mapping, Optional, Sequence, Tuple

from balance_monitor.core.analysis import Analysis, analysis_summary, analysis_to_dict, analyze
from balance_monitor.core.contact import Contact
from balance_monitor.core.scenario import Scenario
from balance_monitor.params.specs import (contact_candidates, ContactCandidate,
                                          ESTIMATOR_PARAMETERS, REGION_PARAMETERS,
                                          SOLVER_PARAMETERS, stage_values)
from balance_monitor.robot.contact_estimator import ContactEstimator, rotation_from_rpy
from balance_monitor.robot.robot_model import quaternion_xyzw, RobotModel, RobotModelError
import numpy as np


@dataclass(frozen=True)
class PlacedCandidate:
    """
    A candidate contact where the estimator puts it.

    :ivar candidate: its parameters.
    :ivar contact: its frame and rectangle in the world frame.
    :ivar normal_from_up_deg: angle between its normal (the contact's z axis) and the world's
        z axis [deg].
    """

    candidate: ContactCandidate
    contact: Contact
    normal_from_up_deg: float


@dataclass(frozen=True)
class ConfigCheck:
    """
    A parameter file's contacts on a robot in one configuration, and their balance.

    :ivar name: what was checked (the parameter file's name).
    :ivar mass_kg: the mass the solver and the region use: the URDF's unless ``mass`` is set.
    :ivar mass_from_urdf: whether it is the URDF's.
    :ivar joint_positions: the joints given, by name [rad or m]; the others are at zero.
    :ivar base_xyz_m: the base's origin in the world frame [m].
    :ivar base_rpy_rad: the base's orientation in the world frame: roll, pitch, yaw [rad].
    :ivar com_m: the model's CoM, world frame [m].
    :ivar placed: every candidate, in ``contacts.names`` order.
    :ivar analysis: the chosen candidates' analysis, the model's CoM evaluated.
    :ivar warnings: what looks wrong, in words.
    """

    name: str
    mass_kg: float
    mass_from_urdf: bool
    joint_positions: Dict[str, float]
    base_xyz_m: Tuple[float, float, float]
    base_rpy_rad: Tuple[float, float, float]
    com_m: np.ndarray
    placed: Tuple[PlacedCandidate, ...]
    analysis: Analysis
    warnings: Tuple[str, ...]


def check_config(parameters: Mapping[str, Mapping], urdf: str,
                 joint_positions: Optional[Mapping[str, float]] = None,
                 contacts: Optional[Sequence[str]] = None, name: str = '',
                 base_xyz_m: Sequence[float] = (0.0, 0.0, 0.0),
                 base_rpy_rad: Sequence[float] = (0.0, 0.0, 0.0),
                 file_warnings: Sequence[str] = ()) -> ConfigCheck:
    """
    Place a parameter file's candidate contacts on a robot and analyse the chosen ones.

    :param parameters: each node's parameters by node name, as :class:`~balance_monitor.
        pipeline.Pipeline` takes them: the estimator's contacts, the solver's mass, gravity
        and backend, the region's precision.
    :param urdf: the robot's URDF document.
    :param joint_positions: joint positions by name [rad or m]; the others are at zero.
    :param contacts: the candidates to analyse together; None: all of them.
    :param name: what is checked, for the report.
    :param base_xyz_m: the base's origin in the world frame [m].
    :param base_rpy_rad: the base's orientation in the world frame, URDF roll, pitch, yaw
        [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)).
    :param file_warnings: what looks wrong in the parameter file (see
        :meth:`~balance_monitor.params.parameter_file.ParameterFile.warnings`): the first warnings.
    :raises ConfigError: an invalid parameter.
    :raises RobotModelError: the URDF does not parse or has no mass, a contact frame it lacks,
        an unknown joint or NaN among ``joint_positions``, or a base pose for a model with a
        fixed base.
    :raises ValueError: a name in ``contacts`` that is not a candidate's, or no candidate.
    """
    estimator_values = stage_values(ESTIMATOR_PARAMETERS,
                                    parameters['contact_estimator'].__getitem__)
    solver_values = stage_values(SOLVER_PARAMETERS, parameters['chebyshev_solver'].__getitem__)
    region_values = stage_values(REGION_PARAMETERS, parameters['balance_region'].__getitem__)
    candidates = contact_candidates(parameters['contact_estimator'].__getitem__)
    names = [candidate.name for candidate in candidates]
    chosen = names if contacts is None else list(dict.fromkeys(contacts))   # once each
    unknown = [contact for contact in chosen if contact not in names]
    if unknown:
        raise ValueError(f'no candidate contact named {", ".join(unknown)}; the candidates: '
                         f'{", ".join(names) or "none"}')
    if not chosen:
        raise ValueError('no contact to analyse: contacts.names is empty')
    model = RobotModel(urdf, fixed_base=estimator_values['fixed_base'],
                       ignore_unknown_joints=estimator_values['ignore_unknown_joints'])
    estimator = ContactEstimator(model, candidates, estimator_values['input_timeout_s'])
    given = {joint: float(value) for joint, value in (joint_positions or {}).items()}
    # Named by the user, so never skipped, whatever ignore_unknown_joints says of joint states.
    unknown = [joint for joint in given if joint not in model.joint_names]
    if unknown:
        raise RobotModelError(f'joints: unknown joint names: {", ".join(unknown)}')
    # Every joint a joint state would set (mimic joints follow): at zero unless given.
    state = dict.fromkeys(model.never_set_joints, 0.0)
    state.update(given)
    if state:
        try:
            model.set_joint_positions(list(state), list(state.values()))
        except RobotModelError as error:
            raise RobotModelError(f'joints: {error}') from None
    base_xyz_m, base_rpy_rad = tuple(map(float, base_xyz_m)), tuple(map(float, base_rpy_rad))
    if any(base_xyz_m + base_rpy_rad):
        try:
            model.set_base_pose(base_xyz_m, quaternion_xyzw(rotation_from_rpy(base_rpy_rad)))
        except RobotModelError as error:
            raise RobotModelError(f'base pose: {error}') from None
    placed = tuple(_placed(candidate, estimator.contact(index))
                   for index, candidate in enumerate(candidates))
    com_m = model.com_m()
    mass_kg = solver_values['mass'] or model.mass_kg
    scenario = Scenario(name, mass_kg, solver_values['gravity'], float(com_m[2]),
                        tuple(item.contact for item in placed if item.contact.name in chosen))
    analysis = analyze(scenario, com_m[:2], region_values['precision'], solver_values['solver'])
    return ConfigCheck(name, mass_kg, not solver_values['mass'], given, base_xyz_m,
                       base_rpy_rad, com_m, placed, analysis,
                       tuple(list(file_warnings) + _beyond_limits(model, given)
                             + _warnings(placed, chosen, analysis)))


def _beyond_limits(model: RobotModel, given: Mapping[str, float]) -> list:
    """Say which given joints lie outside their URDF limits (degrees for radians, often)."""
    warnings = []
    for joint, value in given.items():
        lower, upper, unit = model.position_limits(joint)
        if not lower <= value <= upper:
            in_degrees = unit == 'rad' and lower <= math.radians(value) <= upper
            warnings.append(f'{joint} = {value:g} {unit} is outside its URDF limits '
                            f'[{lower:g}, {upper:g}] {unit}'
                            + (' (in degrees? --joints takes radians)' if in_degrees else ''))
    return warnings


def _placed(candidate: ContactCandidate, contact: Contact) -> PlacedCandidate:
    normal_z = float(contact.rotation[2, 2])
    return PlacedCandidate(candidate, contact,
                           math.degrees(math.acos(max(-1.0, min(1.0, normal_z)))))


def _warnings(placed: Sequence[PlacedCandidate], chosen: Sequence[str],
              analysis: Analysis) -> list:
    warnings = [f'{item.contact.name}: its normal points down ({item.normal_from_up_deg:.0f}° '
                f'from up): is the z axis of {item.candidate.frame} (with the offset) out of '
                'the surface into the robot? Only a ceiling pushes down.'
                for item in placed if item.normal_from_up_deg > 90.0]
    distance_m = analysis.margin.distance_m
    if analysis.polygon.is_empty:
        warnings.append(f'no CoM balances on {", ".join(chosen)}: '
                        f'{analysis.polygon.message or analysis.status}')
    elif distance_m is not None and distance_m < 0.0:
        warnings.append(f'the CoM is {-distance_m * 1e3:.1f} mm outside the region of '
                        f'{", ".join(chosen)}: in this configuration the robot does not '
                        'balance on them')
    return warnings


def config_check_summary(check: ConfigCheck) -> str:
    """Return the check in words: the robot, each candidate, the analysis and the warnings."""
    given = ', '.join(f'{joint} = {value:g}' for joint, value in check.joint_positions.items())
    base = 'at the world origin' if not any(check.base_xyz_m) else \
        'at ({:g}, {:g}, {:g}) m'.format(*check.base_xyz_m)
    base += ', level' if not any(check.base_rpy_rad) else \
        ', roll pitch yaw ({:g}, {:g}, {:g}) rad'.format(*check.base_rpy_rad)
    lines = [f'{check.name}: {check.mass_kg:.2f} kg ('
             + ('URDF' if check.mass_from_urdf else 'mass parameter')
             + f'); base {base}; joints at zero' + (f' but {given}' if given else ''),
             'candidates (world frame; the normal is the contact z axis):']
    for item in check.placed:
        contact, candidate = item.contact, item.candidate
        x, y, z = contact.position_m
        nx, ny, nz = contact.rotation[:, 2]
        sensed = f'force from {candidate.wrench_topic}' if candidate.wrench_topic else \
            candidate.activation
        size = ('a point' if contact.is_point else
                f'{2 * contact.half_length_m:.3f} x {2 * contact.half_width_m:.3f} m')
        lines += [f'  {contact.name} ({candidate.frame}; {sensed})',
                  f'    at ({x:.4f}, {y:.4f}, {z:.4f}) m, normal ({nx:.3f}, {ny:.3f}, '
                  f'{nz:.3f}): {item.normal_from_up_deg:.1f}° from up',
                  f'    {size}, friction {contact.friction:g}, normal force <= '
                  f'{contact.max_normal_force_n:g} N']
    x, y, z = check.com_m
    analysed = [contact.name for contact in check.analysis.scenario.contacts]
    sensed = [item.candidate.name for item in check.placed
              if item.candidate.wrench_topic and item.candidate.name in analysed]
    lines.append(f'CoM ({x:.4f}, {y:.4f}, {z:.4f}) m; analysed together: ' + ', '.join(analysed)
                 + (' (the force-activated ones as if touching; --contacts picks some)'
                    if sensed and len(analysed) == len(check.placed) else ''))
    lines.append(analysis_summary(check.analysis))
    lines.extend(f'warning: {warning}' for warning in check.warnings)
    return '\n'.join(lines)


def config_check_to_dict(check: ConfigCheck) -> dict:
    """
    Return the check as the JSON object ``balance-monitor check-config --json`` prints.

    ``analysis`` is ``balance-monitor analyze --json``'s object for the chosen candidates.
    """
    return {
        'name': check.name,
        'mass': check.mass_kg,
        'mass_from_urdf': check.mass_from_urdf,
        'joint_positions': dict(check.joint_positions),
        'base_xyz': list(check.base_xyz_m),
        'base_rpy': list(check.base_rpy_rad),
        'com': [float(value) for value in check.com_m],
        'candidates': [{
            'name': item.contact.name,
            'frame': item.candidate.frame,
            'position': list(item.contact.position_m),
            'orientation': list(item.contact.orientation_xyzw),
            'normal': [float(value) for value in item.contact.rotation[:, 2]],
            'normal_from_up_deg': item.normal_from_up_deg,
            'half_length': item.contact.half_length_m,
            'half_width': item.contact.half_width_m,
            'friction': item.contact.friction,
            'max_normal_force': item.contact.max_normal_force_n,
            'activation': item.candidate.activation,
            'wrench_topic': item.candidate.wrench_topic,
        } for item in check.placed],
        'analysed': [contact.name for contact in check.analysis.scenario.contacts],
        'analysis': analysis_to_dict(check.analysis),
        'warnings': list(check.warnings),
    }
