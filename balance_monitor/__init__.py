# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
balance_monitor: static balance of multi-contact robots.

The Python API is the ROS-free core: describe the contacts, then ask for the Chebyshev centre
(CoM target and proven CoM radius), the static-equilibrium polygon and the margins::

    from balance_monitor import analyze, load_scenario
    analysis = analyze(load_scenario('config/scenarios/hand_on_wall.yaml'))

The sub-packages are the layers, each importing only those below it: ``core`` (numerics),
``robot`` (pinocchio model, contact estimator), ``params`` (parameter specs and files),
``pipeline`` (the nodes' stages, without rclpy), ``nodes`` (ROS 2), ``bag`` (recordings),
``sim`` (MuJoCo), ``tools`` and ``cli`` (programs).
"""

from balance_monitor.core.analysis import Analysis, analysis_to_dict, analyze
from balance_monitor.core.chebyshev import ChebyshevResult, ChebyshevSolver
from balance_monitor.core.com_radius import ComRadius
from balance_monitor.core.contact import centroid_m, Contact, ContactError
from balance_monitor.core.errors import BalanceMonitorError, InputError
from balance_monitor.core.margin import Margin, margin, signed_distance_m
from balance_monitor.core.polygon import EquilibriumPolygon, PolygonComputer
from balance_monitor.core.scenario import Scenario, ScenarioError
from balance_monitor.core.status import Status
from balance_monitor.params.scenario_file import load_scenario

__all__ = [
    'Analysis', 'analysis_to_dict', 'analyze', 'BalanceMonitorError', 'centroid_m',
    'ChebyshevResult', 'ChebyshevSolver', 'ComRadius', 'Contact', 'ContactError',
    'EquilibriumPolygon', 'InputError', 'load_scenario', 'Margin', 'margin', 'PolygonComputer',
    'Scenario', 'ScenarioError', 'signed_distance_m', 'Status',
]
