# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Packaging of balance_monitor (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'balance_monitor'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    python_requires='>=3.11',
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml') + glob('config/*.rviz')),
        (f'share/{PACKAGE}/config/scenarios', glob('config/scenarios/*.yaml')),
        (f'share/{PACKAGE}/config/sim', glob('config/sim/*.yaml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
    ],
    # Floors: the oldest versions the test suite passes with, those of a stock Jazzy user on
    # Ubuntu 24.04 (make test-jazzy); ROS packages (rclpy, messages, launch) come from the ROS
    # distribution, not from here (package.xml). colcon does not install these.
    install_requires=[
        'setuptools', 'numpy>=1.26', 'scipy>=1.11', 'matplotlib>=3.6', 'PyYAML>=6.0',
        'pin>=3.8', 'example-robot-data>=6.0', 'rosbags>=0.11', 'osqp>=1.1', 'daqp>=0.11',
        'highspy>=1.16', 'mujoco>=4.2',
    ],
    zip_safe=True,
    maintainer='balance_monitor maintainers',
    maintainer_email='balance-monitor@users.noreply.github.com',
    description='Monitor the static balance of a multi-contact humanoid: wrench cones, the '
                'Chebyshev centre, the equilibrium polygon and the CoM margins.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'balance-monitor = balance_monitor.cli.main:main',
            # The same command under a ROS-style name: ros2 run balance_monitor balance_monitor.
            'balance_monitor = balance_monitor.cli.main:main',
            'contact_estimator = balance_monitor.nodes.contact_estimator_node:main',
            'chebyshev_solver = balance_monitor.nodes.chebyshev_solver_node:main',
            'balance_region = balance_monitor.nodes.balance_region_node:main',
            'monitor = balance_monitor.nodes.monitor:main',
        ],
    },
)
