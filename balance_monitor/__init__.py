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

import importlib

# The public API by the module that defines it: imported when first used, so that importing
# one module of the package (``balance_monitor.core.errors``) does not load every solver.
_EXPORTS = {
    'balance_monitor.core.analysis': ('Analysis', 'analysis_to_dict', 'analyze'),
    'balance_monitor.core.chebyshev': ('ChebyshevResult', 'ChebyshevSolver'),
    'balance_monitor.core.com_radius': ('ComRadius',),
    'balance_monitor.core.contact': ('centroid_m', 'Contact', 'ContactError'),
    'balance_monitor.core.errors': ('BalanceMonitorError', 'InputError'),
    'balance_monitor.core.margin': ('Margin', 'margin', 'signed_distance_m'),
    'balance_monitor.core.polygon': ('EquilibriumPolygon', 'PolygonComputer'),
    'balance_monitor.core.scenario': ('Scenario', 'ScenarioError'),
    'balance_monitor.core.status': ('Status',),
    'balance_monitor.params.scenario_file': ('load_scenario',),
}
_MODULES = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULES, key=str.lower)


def __getattr__(name: str):
    """Import a name of the public API when first used."""
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    """List the public API with the module's own names."""
    return sorted(set(globals()) | set(__all__))
