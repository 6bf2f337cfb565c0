# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Evaluate a launch file without launch and launch_ros, which PyPI does not have."""

import runpy
import sys
import types


class _Recorded:
    """A stand-in for a launch class: keeps what it was built with."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(_Recorded):
    def perform(self, context) -> str:
        return context[self.args[0]]


class FindPackageShare(_Recorded):
    def perform(self, context) -> str:
        assert self.args == ('balance_monitor',)
        return context['__share__']


def _stub_modules() -> dict:
    """
    Return stand-ins for the modules of launch and launch_ros.

    Each class records its arguments, for the tests to evaluate as ``ros2 launch`` would. The
    names are Jazzy's; a class a launch file names that is not here (a typo, or one of another
    distribution) fails its import.
    """
    classes = {name: type(name, (_Recorded,), {}) for name in (
        'LaunchDescription', 'DeclareLaunchArgument', 'OpaqueFunction', 'Shutdown',
        'IfCondition', 'UnlessCondition', 'PathJoinSubstitution', 'Node')}
    classes['LaunchConfiguration'] = LaunchConfiguration
    classes['FindPackageShare'] = FindPackageShare
    members = {'launch': ['LaunchDescription'],
               'launch.actions': ['DeclareLaunchArgument', 'OpaqueFunction', 'Shutdown'],
               'launch.conditions': ['IfCondition', 'UnlessCondition'],
               'launch.substitutions': ['LaunchConfiguration', 'PathJoinSubstitution'],
               'launch_ros': [], 'launch_ros.actions': ['Node'],
               'launch_ros.substitutions': ['FindPackageShare']}
    modules = {}
    for module_name, names in members.items():
        module = modules[module_name] = types.ModuleType(module_name)
        module.__dict__.update({name: classes[name] for name in names})
    return modules


def launch_file_globals(path) -> dict:
    """Run a launch file with the stand-ins imported; return its globals."""
    stubs = _stub_modules()
    saved = {name: sys.modules.get(name) for name in stubs}
    sys.modules.update(stubs)
    try:
        return runpy.run_path(str(path))
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name)
            else:
                sys.modules[name] = module


def described(path, arguments: dict) -> tuple:
    """
    Return a launch file's entities and its arguments' values, as ``ros2 launch`` would.

    :param arguments: the ``name:=value`` given on the command line; the others take their
        defaults, and every value must be one of its declared choices.
    :return: ``(entities, values)``, values by argument name.
    """
    entities = launch_file_globals(path)['generate_launch_description']().args[0]
    declared = {entity.args[0]: entity.kwargs for entity in entities
                if type(entity).__name__ == 'DeclareLaunchArgument'}
    assert set(arguments) <= set(declared), 'undeclared arguments'
    values = {name: arguments.get(name, declaration.get('default_value'))
              for name, declaration in declared.items()}
    for name, declaration in declared.items():
        choices = declaration.get('choices')
        assert choices is None or values[name] in choices, f'{name}: {values[name]}'
    return entities, values
