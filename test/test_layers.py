# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The sub-packages are layers: each imports only those below it, and ROS only where it may."""

import ast
from pathlib import Path
import subprocess
import sys

import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
# Lowest first: a module may import its own layer and those listed before it.
LAYERS = ('core', 'msg_conversions', 'robot', 'params', 'pipeline', 'nodes', 'bag', 'sim',
          'tools', 'cli')
# Where a module may import rclpy / rosbags (path prefixes relative to the repository).
ALLOWED = {
    'rclpy': ('balance_monitor/nodes/', 'balance_monitor/bag/play_record.py',
              'balance_monitor/tools/'),
    'rosbags': ('balance_monitor/bag/',),
}
ROS_FREE = ('balance_monitor.core', 'balance_monitor.pipeline', 'balance_monitor.params',
            'msg_conversions')


def _modules():
    for folder in ('balance_monitor', 'msg_conversions'):
        yield from sorted((REPOSITORY / folder).rglob('*.py'))


def _layer(path: Path) -> str:
    parts = path.relative_to(REPOSITORY).parts
    if parts[0] == 'msg_conversions':
        return 'msg_conversions'
    return parts[1] if len(parts) > 2 else ''


def _imported(path: Path):
    """Yield (line, top-level module, layer or '') of every import in the file, lazy ones too."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module] + [f'{node.module}.{alias.name}' for alias in node.names]
        else:
            continue
        for name in names:
            parts = name.split('.')
            if parts[0] == 'msg_conversions':
                yield node.lineno, parts[0], 'msg_conversions'
            elif parts[0] == 'balance_monitor' and len(parts) > 1 and parts[1] in LAYERS:
                yield node.lineno, parts[0], parts[1]
            else:
                yield node.lineno, parts[0], ''


def test_every_module_is_in_a_layer():
    loose = [str(path.relative_to(REPOSITORY)) for path in _modules()
             if _layer(path) not in LAYERS and path.name != '__init__.py']
    assert loose == []


def test_no_layer_imports_a_higher_one():
    upward = []
    for path in _modules():
        own = _layer(path)
        if own not in LAYERS:
            continue
        for line, _, layer in _imported(path):
            if layer and LAYERS.index(layer) > LAYERS.index(own):
                upward.append(f'{path.relative_to(REPOSITORY)}:{line} imports {layer}')
    assert upward == []


@pytest.mark.parametrize('library', sorted(ALLOWED))
def test_ros_libraries_are_imported_only_where_allowed(library):
    found = []
    for path in _modules():
        relative = str(path.relative_to(REPOSITORY))
        if any(top == library for _, top, _ in _imported(path)) and not relative.startswith(
                ALLOWED[library]):
            found.append(relative)
    assert found == []


def test_the_ros_free_layers_import_without_rclpy_and_rosbags():
    # Made unimportable, as on a machine without ROS: importing either raises ImportError.
    script = '\n'.join([
        'import importlib, pkgutil, sys',
        "sys.modules['rclpy'] = None",
        "sys.modules['rosbags'] = None",
        f'for name in {ROS_FREE!r}:',
        '    package = importlib.import_module(name)',
        "    for module in pkgutil.walk_packages(package.__path__, name + '.'):",
        '        importlib.import_module(module.name)',
        "print('imported')",
    ])
    completed = subprocess.run([sys.executable, '-c', script], cwd=REPOSITORY,
                               capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == 'imported'


def test_the_public_api_is_exported_and_imported_when_first_used():
    # One module of the package, for its errors, does not load the solvers.
    script = '\n'.join([
        'import sys',
        'import balance_monitor.core.errors',
        "print(sorted(name for name in ('daqp', 'highspy', 'osqp', 'scipy') if name in "
        'sys.modules))',
        'import balance_monitor',
        'exported = [getattr(balance_monitor, name) for name in balance_monitor.__all__]',
        "print(sorted(name for name in ('daqp', 'highspy') if name in sys.modules))",
    ])
    completed = subprocess.run([sys.executable, '-c', script], cwd=REPOSITORY,
                               capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.splitlines() == ['[]', "['daqp', 'highspy']"]
    import balance_monitor
    assert balance_monitor.ChebyshevSolver.__module__ == 'balance_monitor.core.chebyshev'
    with pytest.raises(AttributeError, match="has no attribute 'Solver'"):
        balance_monitor.Solver
