# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Scenarios: one contact set with the robot's mass, as a scenario file (YAML) gives it.

Example::

    name: double_support_flat
    mass: 90.0          # kg
    gravity: 9.81       # m/s^2, along -z
    com_height: 0.9     # m
    contacts:
      - name: left_foot
        position: [0.0, 0.1, 0.0]
        orientation: [0, 0, 0, 1]   # x y z w, world from contact
        friction: 0.7
        half_length: 0.10
        half_width: 0.05
        max_normal_force: 1500.0    # N, .inf for no ceiling

Every field is required; unknown keys are errors (a typo must not silently become a default).
"""

from dataclasses import dataclass
import math

from balance_monitor.core.contact import Contact, ContactError
from balance_monitor.core.errors import BalanceMonitorError

SCENARIO_KEYS = ('name', 'mass', 'gravity', 'com_height', 'contacts')
CONTACT_KEYS = ('name', 'position', 'orientation', 'friction', 'half_length', 'half_width',
                'max_normal_force')


class ScenarioError(BalanceMonitorError, ValueError):
    """A scenario file is unreadable or invalid; the message names file, contact and field."""

    def __init__(self, path, reason: str, contact: str = '', field_name: str = ''):
        """
        Build the error.

        :param path: the scenario file.
        :param reason: what is wrong.
        :param contact: the contact concerned, if any.
        :param field_name: the field concerned, if any.
        """
        where = [str(path)]
        if contact:
            where.append(f'contact {contact!r}')
        if field_name:
            where.append(f'field {field_name!r}')
        super().__init__(': '.join(where + [reason]))
        self.path = str(path)
        self.contact = contact
        self.field_name = field_name
        self.reason = reason


@dataclass(frozen=True)
class Scenario:
    """
    A contact set to analyse.

    :ivar name: scenario name.
    :ivar mass_kg: robot mass [kg].
    :ivar gravity_mps2: gravity along -z [m/s^2].
    :ivar com_height_m: CoM height given to the target [m].
    :ivar contacts: the contacts, world frame.
    """

    name: str
    mass_kg: float
    gravity_mps2: float
    com_height_m: float
    contacts: tuple


def _positive(path, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(path, f'expected a number, got {value!r}', field_name=key)
    if not math.isfinite(value) or (key != 'com_height' and value <= 0.0):
        raise ScenarioError(path, f'must be a finite positive number, got {value}',
                            field_name=key)
    return float(value)


def _contact(path, index: int, entry) -> Contact:
    if not isinstance(entry, dict):
        raise ScenarioError(path, f'contact #{index} must be a mapping, got {entry!r}')
    name = entry.get('name')
    if not isinstance(name, str) or not name:
        raise ScenarioError(path, f'contact #{index} needs a non-empty string name',
                            field_name='name')
    unknown = sorted(set(entry) - set(CONTACT_KEYS))
    if unknown:
        raise ScenarioError(path, f'unknown key(s) {", ".join(map(str, unknown))}; expected '
                            f'{", ".join(CONTACT_KEYS)}', contact=name, field_name=unknown[0])
    missing = [key for key in CONTACT_KEYS if key not in entry]
    if missing:
        raise ScenarioError(path, 'missing field', contact=name, field_name=missing[0])
    try:
        return Contact(name=name, position_m=entry['position'],
                       orientation_xyzw=entry['orientation'], friction=entry['friction'],
                       half_length_m=entry['half_length'], half_width_m=entry['half_width'],
                       max_normal_force_n=entry['max_normal_force'])
    except ContactError as error:
        raise ScenarioError(path, error.reason, contact=name,
                            field_name=error.field_name) from None


def parse_scenario(document, path='<scenario>') -> Scenario:
    """
    Validate a scenario already parsed from YAML.

    :param document: the parsed YAML document.
    :param path: where it came from, for messages.
    :raises ScenarioError: on any invalid content.
    """
    if not isinstance(document, dict):
        raise ScenarioError(path, 'expected a mapping with keys ' + ', '.join(SCENARIO_KEYS))
    unknown = sorted(set(document) - set(SCENARIO_KEYS))
    if unknown:
        raise ScenarioError(path, f'unknown key(s) {", ".join(map(str, unknown))}; expected '
                            f'{", ".join(SCENARIO_KEYS)}', field_name=str(unknown[0]))
    missing = [key for key in SCENARIO_KEYS if key not in document]
    if missing:
        raise ScenarioError(path, 'missing field', field_name=missing[0])
    if not isinstance(document['name'], str) or not document['name']:
        raise ScenarioError(path, 'must be a non-empty string', field_name='name')
    entries = document['contacts']
    if not isinstance(entries, list) or not entries:
        raise ScenarioError(path, 'must be a non-empty list of contacts', field_name='contacts')
    contacts = tuple(_contact(path, index, entry) for index, entry in enumerate(entries))
    names = [contact.name for contact in contacts]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ScenarioError(path, 'duplicate contact name', contact=duplicates[0],
                            field_name='name')
    mass_kg = _positive(path, 'mass', document['mass'])
    gravity_mps2 = _positive(path, 'gravity', document['gravity'])
    if not math.isfinite(mass_kg * gravity_mps2):
        raise ScenarioError(path, f'the weight m g ({mass_kg:g} kg x {gravity_mps2:g} m/s^2) '
                                  'overflows double precision', field_name='mass')
    return Scenario(name=document['name'], mass_kg=mass_kg, gravity_mps2=gravity_mps2,
                    com_height_m=_positive(path, 'com_height', document['com_height']),
                    contacts=contacts)
