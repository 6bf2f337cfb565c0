# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The package as ROS 2 tools see it: colcon install tree, package.xml, linters, licences."""

import json
import os
from pathlib import Path
import subprocess
import sys

from ament_flake8.main import main_with_errors as flake8_main
from ament_pep257.main import main as pep257_main
from balance_monitor.nodes.qos import LATCHED_QOS, OUTPUT_QOS
from balance_monitor.params.specs import (CONTACT_PARAMETERS, ESTIMATOR_PARAMETERS,
                                          REGION_PARAMETERS, SOLVER_PARAMETERS)
from catkin_pkg.package import parse_package
from helpers import REPOSITORY
from launch_stubs import described
import pytest
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
import yaml

pytestmark = pytest.mark.slow

EXECUTABLES = ['balance-monitor', 'balance_monitor', 'contact_estimator', 'chebyshev_solver',
               'balance_region', 'monitor']
PYTHON_DIRS = ['balance_monitor', 'msg_conversions', 'test', 'launch']


def python_files():
    files = [REPOSITORY / 'setup.py']
    for folder in PYTHON_DIRS:
        files += sorted((REPOSITORY / folder).rglob('*.py'))
    return files


def test_package_xml_is_valid_format_3():
    package = parse_package(str(REPOSITORY / 'package.xml'))
    package.validate()
    assert package.package_format == 3 and package.name == 'balance_monitor'
    assert package.licenses == ['Apache-2.0']
    assert package.get_build_type() == 'ament_python'
    assert '@' in package.maintainers[0].email
    depends = {d.name for d in package.exec_depends}
    assert {'rclpy', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'visualization_msgs',
            'diagnostic_msgs', 'rcl_interfaces'} <= depends


@pytest.mark.parametrize('path', python_files(), ids=lambda p: str(p.relative_to(REPOSITORY)))
def test_spdx_header(path):
    head = path.read_text().splitlines()[:2]
    assert head[0] == '# SPDX-License-Identifier: Apache-2.0', path
    assert head[1].startswith('# Copyright '), path


def test_flake8():
    rc, errors = flake8_main(argv=[str(REPOSITORY / d) for d in PYTHON_DIRS + ['setup.py']])
    assert rc == 0, f'{len(errors)} flake8 error(s):\n' + '\n'.join(errors)


def test_pep257():
    rc = pep257_main(argv=[str(REPOSITORY / d) for d in PYTHON_DIRS] + ['setup.py'])
    assert rc == 0, 'pep257 errors (see output)'


def test_colcon_build_gives_the_install_tree_ros2_run_needs(tmp_path):
    environment = dict(os.environ, COLCON_HOME=str(tmp_path / 'colcon_home'))
    completed = subprocess.run(
        [sys.executable, '-m', 'colcon', 'build', '--base-paths', str(REPOSITORY),
         '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install'),
         '--event-handlers', 'console_direct-'],
        cwd=tmp_path, capture_output=True, text=True, timeout=300, env=environment)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    prefix = tmp_path / 'install' / 'balance_monitor'
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'balance_monitor'
    assert marker.is_file()
    assert (prefix / 'share' / 'balance_monitor' / 'package.xml').is_file()
    scenarios = {path.name: path for path in (
        prefix / 'share' / 'balance_monitor' / 'config' / 'scenarios').glob('*.yaml')}
    assert len(scenarios) >= 6
    configs = {path.name for path in (prefix / 'share' / 'balance_monitor' / 'config').glob(
        '*.yaml')}
    assert {'talos.yaml', 'g1.yaml', 'go2.yaml'} <= configs
    assert (prefix / 'share' / 'balance_monitor' / 'config' / 'balance_monitor.rviz').is_file()
    for name in EXECUTABLES:
        executable = prefix / 'lib' / 'balance_monitor' / name
        assert executable.is_file() and os.access(executable, os.X_OK), name
    # The installed command runs from the install tree.
    run = subprocess.run([str(prefix / 'lib' / 'balance_monitor' / 'balance-monitor'),
                          'analyze', str(scenarios['double_support_flat.yaml']), '--json'],
                         capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(next(prefix.rglob(
                             'site-packages')))))
    assert run.returncode == 0, run.stderr
    # What every ROS tutorial does: source install/setup.bash (colcon-bash), then ros2 run,
    # which finds the package's prefix in the ament index and runs lib/<package>/<name>.
    setup_bash = tmp_path / 'install' / 'setup.bash'
    assert setup_bash.is_file() and (tmp_path / 'install' / 'setup.sh').is_file()
    clean = {name: value for name, value in os.environ.items()
             if name not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH')}
    probe = ('import os, balance_monitor\n'
             'from ament_index_python.packages import get_package_prefix\n'
             "print(os.environ['AMENT_PREFIX_PATH'], balance_monitor.__file__, "
             "get_package_prefix('balance_monitor'), sep='\\n')\n")
    sourced = subprocess.run(
        ['bash', '-c', 'source "$1" && "$2" -c "$3" && "$4" analyze "$5" --json', 'bash',
         str(setup_bash), sys.executable, probe,
         str(prefix / 'lib' / 'balance_monitor' / 'balance_monitor'),
         str(scenarios['double_support_flat.yaml'])],
        capture_output=True, text=True, timeout=120, env=clean, cwd=tmp_path)
    assert sourced.returncode == 0, sourced.stderr
    ament_prefix_path, module, found, *report = sourced.stdout.splitlines()
    assert str(prefix) in ament_prefix_path.split(os.pathsep)
    assert Path(module).is_relative_to(prefix) and Path(found) == prefix
    analysis, reference = json.loads('\n'.join(report)), json.loads(run.stdout)
    analysis.pop('timing_ms'), reference.pop('timing_ms')
    assert analysis == reference
    # The installed launch file starts installed executables with the installed parameter file.
    launch_file = prefix / 'share' / 'balance_monitor' / 'launch' / 'balance_monitor.launch.py'
    share = prefix / 'share' / 'balance_monitor'
    talos = str(share / 'config' / 'talos.yaml')
    assert launched(launch_file, share, {}) == [('monitor', '', [talos])]
    three = launched(launch_file, share, {'separate_processes': 'true', 'namespace': 'robot1',
                                          'config': str(share / 'config' / 'g1.yaml')})
    assert three == [(name, 'robot1', [str(share / 'config' / 'g1.yaml')])
                     for name in ('contact_estimator', 'chebyshev_solver', 'balance_region')]
    for executable, _, parameter_files in three + launched(launch_file, share, {}):
        path = prefix / 'lib' / 'balance_monitor' / executable
        assert path.is_file() and os.access(path, os.X_OK), executable
        assert all(os.path.isfile(path) for path in parameter_files)
    with pytest.raises(AssertionError, match='separate_processes: yes'):
        launched(launch_file, share, {'separate_processes': 'yes'})


def launched(launch_file, share, arguments: dict) -> list:
    """
    Return ``(executable, namespace, parameter files)`` of each node a launch file starts.

    :param share: what ``FindPackageShare('balance_monitor')`` finds.
    :param arguments: the ``name:=value`` given on the command line.
    """
    entities, values = described(launch_file, arguments)

    def evaluated(value) -> str:
        kind = type(value).__name__
        if isinstance(value, str):
            return value
        if kind == 'LaunchConfiguration':
            return evaluated(values[value.args[0]])
        if kind == 'PathJoinSubstitution':
            return os.path.join(*map(evaluated, value.args[0]))
        assert kind == 'FindPackageShare' and value.args == ('balance_monitor',), kind
        return str(share)

    started = []
    for node in entities:
        if type(node).__name__ != 'Node':
            continue
        condition = node.kwargs['condition']
        flag = evaluated(condition.args[0])
        assert flag in ('true', 'false')
        if (flag == 'true') == (type(condition).__name__ == 'IfCondition'):
            # A name would rename every node of monitor's process (and their parameters).
            assert node.kwargs['package'] == 'balance_monitor' and 'name' not in node.kwargs
            started.append((node.kwargs['executable'], evaluated(node.kwargs['namespace']),
                            [evaluated(path) for path in node.kwargs['parameters']]))
    return started


def test_the_rviz_configuration_shows_what_the_nodes_publish_with_qos_they_offer():
    # A display whose QoS the publisher cannot offer (transient-local asked of a volatile
    # topic) receives nothing, silently: each must ask for what the node offers.
    rviz = yaml.safe_load((REPOSITORY / 'config' / 'balance_monitor.rviz').read_text())
    manager = rviz['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == next(
        spec.default for spec in ESTIMATOR_PARAMETERS if spec.name == 'world_frame')
    offered = {'robot_description': LATCHED_QOS, 'region/markers': OUTPUT_QOS,
               'region/polygon': LATCHED_QOS, 'contacts/frames': OUTPUT_QOS}
    shown = {}
    for display in manager['Displays']:
        topic = display.get('Topic') or display.get('Description Topic')
        if topic:
            shown[topic['Value']] = topic
    assert set(shown) == set(offered)
    for name, topic in shown.items():
        qos = offered[name]
        transient = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert topic['Durability Policy'] == ('Transient Local' if transient else 'Volatile')
        assert topic['Reliability Policy'] == 'Reliable' and \
            qos.reliability == ReliabilityPolicy.RELIABLE


def test_the_parameter_reference_documents_every_parameter():
    readme = (REPOSITORY / 'docs' / 'parameters.md').read_text()
    specs = ESTIMATOR_PARAMETERS + CONTACT_PARAMETERS + SOLVER_PARAMETERS + REGION_PARAMETERS
    missing = [spec.name for spec in specs
               if f"| `{spec.name.replace('{name}', '<name>')}` |" not in readme]
    assert not missing
