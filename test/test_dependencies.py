# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Every third-party module the package uses is a declared dependency, and robots are found.

The sources (``balance_monitor/``, ``msg_conversions/``, ``launch/``) are read with ``ast``:
top-level imports, message types named as ``pkg/msg/Name`` strings (the message factory
imports those), and distributions read through ``importlib.metadata``. Each is mapped to its
rosdep key in package.xml (:data:`ROSDEP_KEYS`) or, where rosdistro has none, to the KEYLESS
comment of package.xml (:data:`KEYLESS`), and to setup.py's ``install_requires`` where it
comes from PyPI. A new import without a dependency fails here.
"""

import ast
from importlib import metadata
from pathlib import Path
import re
import shutil
import sys
import xml.etree.ElementTree as ElementTree

from balance_monitor.robot import robots
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version
import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
SCANNED = ['balance_monitor', 'msg_conversions', 'launch']
OWN = {'balance_monitor', 'msg_conversions'}
# What the package uses -> its rosdep key (rosdistro master, resolved for ubuntu:noble / jazzy;
# docs/dependencies.md says where each was found).
ROSDEP_KEYS = {
    'ament_index_python': 'ament_index_python', 'builtin_interfaces': 'builtin_interfaces',
    'diagnostic_msgs': 'diagnostic_msgs', 'geometry_msgs': 'geometry_msgs', 'launch': 'launch',
    'launch_ros': 'launch_ros', 'nav_msgs': 'nav_msgs', 'rcl_interfaces': 'rcl_interfaces',
    'rclpy': 'rclpy', 'rosgraph_msgs': 'rosgraph_msgs', 'sensor_msgs': 'sensor_msgs',
    'std_msgs': 'std_msgs', 'visualization_msgs': 'visualization_msgs',
    'pinocchio': 'pinocchio',
    'matplotlib': 'python3-matplotlib', 'numpy': 'python3-numpy', 'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    # rosdistro has pip keys only.
    'mujoco': 'python3-mujoco-pip', 'qpsolvers': 'python3-qpsolvers-pip',
    'rosbags': 'python3-rosbags-pip',
}
# What the package uses for which rosdistro has no key at all -> its PyPI distribution. The
# KEYLESS comment of package.xml names exactly the used ones' distributions.
KEYLESS = {'daqp': 'daqp', 'example-robot-data': 'example-robot-data', 'highspy': 'highspy',
           'osqp': 'osqp', 'pink': 'pin-pink'}
# The PyPI distribution of each keyed dependency not from the ROS distribution.
PYPI = {'matplotlib': 'matplotlib', 'mujoco': 'mujoco', 'numpy': 'numpy', 'pinocchio': 'pin',
        'qpsolvers': 'qpsolvers', 'rosbags': 'rosbags', 'scipy': 'scipy', 'yaml': 'PyYAML'}
MESSAGE_TYPE = re.compile(r'([a-z][a-z0-9_]*)/(?:msg|srv|action)/[A-Z][A-Za-z0-9]*')


def _string_constants(tree) -> dict:
    """Return the module-level ``NAME = 'text'`` assignments of a module."""
    return {target.id: node.value.value for node in tree.body if isinstance(node, ast.Assign)
            and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)
            for target in node.targets if isinstance(target, ast.Name)}


def used_dependencies(folders) -> dict:
    """
    Return what the Python files under ``folders`` use from outside: name -> files.

    A name is an imported top-level module (relative imports, the standard library and this
    package's own excluded), the package of a ``pkg/msg/Name`` string, or a distribution passed
    to ``importlib.metadata`` (``distribution``, ``version``, ``files``).
    """
    used = {}
    for folder in folders:
        for path in sorted(Path(folder).rglob('*.py')):
            tree = ast.parse(path.read_text(), str(path))
            constants = _string_constants(tree)
            names = []
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names += [alias.name.split('.')[0] for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names.append(node.module.split('.')[0])
                elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                    match = MESSAGE_TYPE.fullmatch(node.value)
                    names += [match.group(1)] if match else []
                elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                      and node.func.attr in ('distribution', 'version', 'files')
                      and isinstance(node.func.value, ast.Name)
                      and node.func.value.id == 'metadata' and node.args):
                    argument = node.args[0]
                    if isinstance(argument, ast.Constant):
                        names.append(argument.value)
                    elif isinstance(argument, ast.Name) and argument.id in constants:
                        names.append(constants[argument.id])
            for name in names:
                if name not in sys.stdlib_module_names and name not in OWN:
                    used.setdefault(name, set()).add(
                        str(path.relative_to(REPOSITORY) if path.is_relative_to(REPOSITORY)
                            else path))
    return used


def package_xml_dependencies(path) -> tuple:
    """Return ``(exec_depend keys, distributions of the KEYLESS comment)`` of a package.xml."""
    parser = ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=True))
    root = ElementTree.parse(path, parser).getroot()
    keys = {element.text.strip() for element in root.iter('exec_depend')}
    keyless = [re.match(r'\s*KEYLESS\b[^:]*:(.*)', element.text, re.DOTALL)
               for element in root.iter(ElementTree.Comment)]
    keyless = [match.group(1).split() for match in keyless if match]
    assert len(keyless) == 1, 'package.xml needs one <!-- KEYLESS (...): dist ... --> comment'
    return keys, set(keyless[0])


def undeclared(used: dict, keys: set, keyless: set) -> list:
    """Return a line for each used name without a package.xml entry."""
    problems = []
    for name, files in sorted(used.items()):
        where = ', '.join(sorted(files))
        if name in ROSDEP_KEYS:
            if ROSDEP_KEYS[name] not in keys:
                problems.append(f'{name} ({where}): no <exec_depend>{ROSDEP_KEYS[name]}'
                                '</exec_depend> in package.xml')
        elif name in KEYLESS:
            if KEYLESS[name] not in keyless:
                problems.append(f"{name} ({where}): {KEYLESS[name]} is not in package.xml's "
                                'KEYLESS comment')
        else:
            problems.append(f'{name} ({where}): unknown dependency: look its rosdep key up in '
                            'rosdistro, add it to package.xml and to ROSDEP_KEYS (or KEYLESS)')
    return problems


def unused(used: dict, keys: set, keyless: set) -> list:
    """Return a line for each package.xml entry that nothing uses."""
    wanted = {ROSDEP_KEYS[name] for name in used if name in ROSDEP_KEYS}
    wanted_keyless = {KEYLESS[name] for name in used if name in KEYLESS}
    return ([f'<exec_depend>{key}</exec_depend>: nothing uses it' for key in keys - wanted]
            + [f'KEYLESS {dist}: nothing uses it' for dist in keyless - wanted_keyless])


USED = used_dependencies(REPOSITORY / folder for folder in SCANNED)
KEYS, KEYLESS_XML = package_xml_dependencies(REPOSITORY / 'package.xml')


def test_the_scan_finds_imports_message_packages_and_distributions(tmp_path):
    (tmp_path / 'sub').mkdir()
    (tmp_path / 'sub' / 'module.py').write_text(
        'import os.path\nimport numpy as np\nfrom pink.tasks import FrameTask\n'
        'from . import sibling\nfrom balance_monitor.core import errors\n'
        "from importlib import metadata\nDIST = 'example-robot-data'\n"
        "TYPE = 'std_msgs/msg/String'\nmetadata.distribution(DIST)\n"
        "metadata.version('daqp')\nprint('not/msg/a type', 'geometry_msgs/msg/')\n")
    used = used_dependencies([tmp_path])
    assert set(used) == {'numpy', 'pink', 'std_msgs', 'example-robot-data', 'daqp'}
    # What the package really uses is found.
    assert {'numpy', 'rclpy', 'pinocchio', 'yaml', 'launch', 'builtin_interfaces',
            'example-robot-data'} <= set(USED)


def test_every_used_module_has_a_package_xml_dependency():
    assert undeclared(USED, KEYS, KEYLESS_XML) == []


def test_a_new_import_without_a_dependency_is_reported():
    used = dict(USED, somethingnew={'x.py'}, mujoco={'y.py'}, pink={'z.py'})
    problems = undeclared(used, KEYS - {'python3-mujoco-pip'}, KEYLESS_XML - {'pin-pink'})
    assert [line.split(' ')[0] for line in problems] == ['mujoco', 'pink', 'somethingnew']


def test_package_xml_declares_nothing_unused():
    assert unused(USED, KEYS, KEYLESS_XML) == []
    assert unused(USED, KEYS | {'python3-foo'}, KEYLESS_XML | {'bar'}) == [
        '<exec_depend>python3-foo</exec_depend>: nothing uses it', 'KEYLESS bar: nothing uses it']


def test_the_keyed_and_keyless_tables_do_not_overlap():
    assert not set(ROSDEP_KEYS) & set(KEYLESS)
    assert set(PYPI) <= set(ROSDEP_KEYS)


def _install_requires() -> dict:
    """Return the installed balance_monitor's run-time requirements: canonical name -> it."""
    requirements = [Requirement(line) for line in metadata.requires('balance_monitor')]
    return {canonicalize_name(requirement.name): requirement for requirement in requirements
            if requirement.marker is None and requirement.name != 'setuptools'}


def test_setup_py_requires_every_pypi_dependency():
    wanted = {canonicalize_name(PYPI[name]) for name in USED if name in PYPI}
    wanted |= {canonicalize_name(KEYLESS[name]) for name in USED if name in KEYLESS}
    assert set(_install_requires()) == wanted


def _pinned(path) -> dict:
    """Return the ``name==version`` lines of a requirements file: canonical name -> version."""
    requirements = [Requirement(line.split('#')[0]) for line in path.read_text().splitlines()
                    if line.split('#')[0].strip()]
    return {canonicalize_name(requirement.name): str(requirement.specifier).removeprefix('==')
            for requirement in requirements if str(requirement.specifier).startswith('==')}


def test_the_venv_pins_every_run_time_requirement_within_its_floor():
    # make venv installs the package with --no-deps: what install_requires names must come
    # from requirements.txt, at a version its floor admits.
    direct, constraints = (_pinned(REPOSITORY / name)
                           for name in ('requirements.txt', 'constraints.txt'))
    for name, requirement in _install_requires().items():
        assert name in direct and constraints.get(name) == direct[name], name
        assert requirement.specifier.contains(direct[name]), f'{name}=={direct[name]}'


def test_the_floors_are_the_stock_jazzy_versions_make_test_jazzy_runs():
    # Each floor is what the second venv holds (to the floor's precision): test-jazzy is the
    # floor test; a floor raised, or a Jazzy pin moved, without the other fails here.
    jazzy = _pinned(REPOSITORY / '.ci' / 'requirements-jazzy.txt')
    for name, requirement in _install_requires().items():
        floor, = (Version(spec.version) for spec in requirement.specifier
                  if spec.operator == '>=')
        pinned = Version(jazzy[name])
        assert pinned.release[:len(floor.release)] == floor.release, f'{name} {pinned}'


@pytest.mark.parametrize('name', sorted(_install_requires()))
def test_the_installed_version_meets_the_declared_floor(name):
    requirement = _install_requires()[name]
    assert requirement.specifier, f'{name}: no floor'
    assert requirement.specifier.contains(metadata.version(name), prereleases=True), (
        f'{name} {metadata.version(name)} is not {requirement.specifier}')


def test_the_dependency_document_names_every_key_and_the_pip_step():
    text = (REPOSITORY / 'docs' / 'dependencies.md').read_text()
    missing = [key for key in sorted(KEYS) if f'`{key}`' not in text]
    assert not missing, f'docs/dependencies.md does not name {missing}'
    commands = [[Requirement(word.strip("'")) for word in line.split()[4:]
                 if not word.startswith('-')]
                for line in text.splitlines() if line.startswith('python3 -m pip install ')]
    command = next((command for command in commands
                    if KEYLESS_XML <= {requirement.name for requirement in command}), None)
    assert command, f'no pip command in docs/dependencies.md installs {sorted(KEYLESS_XML)}'
    # With setup.py's floors.
    declared = _install_requires()
    assert {canonicalize_name(requirement.name): requirement.specifier
            for requirement in command} == {
        name: declared[name].specifier for name in map(canonicalize_name, KEYLESS_XML)}


def _fake_prefix(root: Path, text: str) -> Path:
    """Make an install prefix holding example-robot-data as colcon installs it."""
    robots_dir = root / 'share' / 'example-robot-data' / 'robots'
    (robots_dir / robots.TALOS_URDF).parent.mkdir(parents=True)
    (robots_dir / robots.TALOS_URDF).write_text(text)
    marker = root / 'share' / 'ament_index' / 'resource_index' / 'packages'
    marker.mkdir(parents=True)
    (marker / 'example-robot-data').write_text('')
    return robots_dir


def _wheel_urdf() -> Path:
    """Return the talos_reduced.urdf the example-robot-data wheel's RECORD lists."""
    return next(Path(file.locate()) for file in metadata.files('example-robot-data')
                if file.name == 'talos_reduced.urdf')


def test_robots_are_found_in_the_ament_index_first(tmp_path, monkeypatch):
    text = _wheel_urdf().read_text() + '<!-- the workspace copy -->\n'
    robots_dir = _fake_prefix(tmp_path / 'install', text)
    monkeypatch.setenv('AMENT_PREFIX_PATH', f'{tmp_path / "elsewhere"}:{tmp_path / "install"}')
    assert robots.robots_directory() == robots_dir
    assert robots.talos_urdf() == text


def test_robots_are_found_in_the_wheel_without_an_ament_index(tmp_path, monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    assert robots.robots_directory() / robots.TALOS_URDF == _wheel_urdf()
    # A prefix without example-robot-data is passed over too.
    (tmp_path / 'share').mkdir()
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    assert robots.talos_urdf() == _wheel_urdf().read_text()


def test_robots_found_nowhere_name_both_places(tmp_path, monkeypatch):
    def no_distribution(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(robots.metadata, 'distribution', no_distribution)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    with pytest.raises(robots.RobotModelsNotFoundError) as raised:
        robots.talos_urdf()
    message = str(raised.value)
    assert isinstance(raised.value, ValueError) and '\n' not in message
    assert 'ament index' in message and str(tmp_path) in message
    assert "no 'example-robot-data' distribution" in message
    monkeypatch.delenv('AMENT_PREFIX_PATH')
    with pytest.raises(robots.RobotModelsNotFoundError, match='AMENT_PREFIX_PATH is not set'):
        robots.robots_directory()


def test_a_registered_prefix_without_robots_falls_back_to_the_wheel(tmp_path, monkeypatch):
    robots_dir = _fake_prefix(tmp_path, 'x')
    shutil.rmtree(robots_dir)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    assert robots.robots_directory() / robots.TALOS_URDF == _wheel_urdf()
