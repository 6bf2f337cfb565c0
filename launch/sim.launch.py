# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Simulate a scene live: ``ros2 launch balance_monitor sim.launch.py scene:=slope_wall``.

Starts ``balance-monitor sim SCENE --ros --external-nodes`` (Talos in MuJoCo: its sensors and
``/clock`` on DDS) and the ``monitor`` node with the scene's parameter file (its
``monitor_config``) and ``use_sim_time:=true``. The launch ends when the simulation does.

Arguments (``name:=value``):

* ``scene``: a scene installed in ``share/balance_monitor/config/sim`` by name
  (``slope_wall``, ``slope_wall_track``, ...), or the path of a scene file (default
  ``slope_wall``).
* ``namespace``: the namespace of the simulation and the nodes, e.g. ``robot1`` (default:
  none).
* ``realtime``: ``true`` (default) paces the simulation to the wall clock, for RViz or a
  controller; ``false`` runs it in lock-step with the nodes, as fast as they answer.
* ``duration``: simulated time [s] (default: the scene's).
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare
import yaml

PACKAGE = 'balance_monitor'


def scene_file(scene: str, share: str) -> str:
    """
    Return the scene file a ``scene`` argument names.

    :param scene: an installed scene's name (``slope_wall``) or a file's path.
    :param share: the package's share directory.
    :raises RuntimeError: no such file (the message names where it was looked for).
    """
    folder = os.path.join(share, 'config', 'sim')
    path = scene if scene.endswith(('.yaml', '.yml')) or os.sep in scene else \
        os.path.join(folder, f'{scene}.yaml')
    if not os.path.isfile(path) or _read(path).get('monitor_config') is None:
        installed = sorted(name[:-5] for name in os.listdir(folder) if name.endswith('.yaml')
                           and 'monitor_config' in _read(os.path.join(folder, name))) \
            if os.path.isdir(folder) else []
        raise RuntimeError(f'scene:={scene}: no scene file {path} (installed scenes: '
                           f'{", ".join(installed) or "none"})')
    return os.path.abspath(path)


def _read(path: str) -> dict:
    """Return a YAML file's top-level mapping (empty if it is none)."""
    with open(path) as stream:
        content = yaml.safe_load(stream)
    return content if isinstance(content, dict) else {}


def monitor_config(scene_path: str) -> str:
    """Return the parameter file a scene names (its ``monitor_config``, relative to it)."""
    scene = _read(scene_path)
    if not isinstance(scene.get('monitor_config'), str):
        raise RuntimeError(f'{scene_path}: monitor_config: missing (the parameter file of the '
                           'nodes)')
    return os.path.normpath(os.path.join(os.path.dirname(scene_path), scene['monitor_config']))


def _nodes(context, share) -> list:
    """Return the simulation and the monitor, for the arguments' values."""
    scene = scene_file(LaunchConfiguration('scene').perform(context), share.perform(context))
    namespace = LaunchConfiguration('namespace').perform(context)
    realtime = LaunchConfiguration('realtime').perform(context)
    duration = LaunchConfiguration('duration').perform(context)
    arguments = ['sim', scene, '--ros', '--external-nodes']
    if realtime == 'true':
        arguments.append('--realtime')
    if duration:
        arguments += ['--duration', duration]
    return [
        Node(package=PACKAGE, executable='balance-monitor', namespace=namespace,
             arguments=arguments, output='screen', on_exit=Shutdown()),
        # No name: it would rename the three nodes of monitor's process.
        Node(package=PACKAGE, executable='monitor', namespace=namespace, output='screen',
             parameters=[monitor_config(scene), {'use_sim_time': True}]),
    ]


def generate_launch_description() -> LaunchDescription:
    """Return the simulation of a scene and the monitor on its sensors."""
    return LaunchDescription([
        DeclareLaunchArgument('scene', default_value='slope_wall',
                              description='an installed scene by name (config/sim), or a '
                                          'scene file'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the simulation and the nodes (none by '
                                          'default)'),
        DeclareLaunchArgument('realtime', default_value='true', choices=['true', 'false'],
                              description='true: paced to the wall clock; false: lock-step '
                                          'with the nodes, as fast as they answer'),
        DeclareLaunchArgument('duration', default_value='',
                              description="simulated time [s] (default: the scene's)"),
        OpaqueFunction(function=_nodes, args=[FindPackageShare(PACKAGE)]),
    ])
