# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Start the balance monitor: ``ros2 launch balance_monitor balance_monitor.launch.py``.

Arguments (``name:=value``):

* ``config``: the parameter file of the three nodes (default: the installed
  ``config/talos.yaml``).
* ``namespace``: the nodes' namespace, e.g. ``robot1`` (default: none). Their topics are
  relative, so they then read ``/robot1/joint_states`` and so on.
* ``separate_processes``: ``false`` (default) runs ``monitor``, the three nodes in one process
  (the lowest latency); ``true`` runs ``contact_estimator``, ``chebyshev_solver`` and
  ``balance_region`` as three processes.

No node name is given: each node keeps its own, which the parameter file's sections and
``/diagnostics`` use (in ``monitor`` a name given to the process would prefix all three).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'balance_monitor'
NODE_EXECUTABLES = ('contact_estimator', 'chebyshev_solver', 'balance_region')


def generate_launch_description() -> LaunchDescription:
    """Return the monitor, or its three nodes, with the parameter file and namespace given."""
    config = LaunchConfiguration('config')
    namespace = LaunchConfiguration('namespace')
    separate_processes = LaunchConfiguration('separate_processes')

    def node(executable: str, condition) -> Node:
        return Node(package=PACKAGE, executable=executable, namespace=namespace,
                    parameters=[config], output='screen', condition=condition)

    return LaunchDescription([
        DeclareLaunchArgument(
            'config',
            default_value=PathJoinSubstitution([FindPackageShare(PACKAGE), 'config',
                                                'talos.yaml']),
            description='parameter file of contact_estimator, chebyshev_solver and '
                        'balance_region'),
        DeclareLaunchArgument('namespace', default_value='',
                              description="the nodes' namespace (none by default)"),
        DeclareLaunchArgument(
            'separate_processes', default_value='false', choices=['true', 'false'],
            description='true: three processes; false: monitor, the three in one process'),
        node('monitor', UnlessCondition(separate_processes)),
        *(node(executable, IfCondition(separate_processes))
          for executable in NODE_EXECUTABLES),
    ])
