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
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='balance_monitor maintainers',
    maintainer_email='balance-monitor@users.noreply.github.com',
    description='Static balance of multi-contact humanoids: wrench cones, Chebyshev centre, '
                'equilibrium polygon and margins.',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'balance-monitor = balance_monitor.cli.main:main',
            'contact_estimator = balance_monitor.nodes.contact_estimator_node:main',
            'chebyshev_solver = balance_monitor.nodes.chebyshev_solver_node:main',
            'balance_region = balance_monitor.nodes.balance_region_node:main',
            'monitor = balance_monitor.nodes.monitor:main',
        ],
    },
)
