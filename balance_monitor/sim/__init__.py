# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Physics for the balance monitor: Talos in MuJoCo, standing or falling for real.

Free of ROS (numpy, mujoco, pinocchio, yaml): :func:`load_scene` reads a scene of
``config/sim``, :class:`Simulation` builds it, settles it, and steps physics and a
quasi-static whole-body controller; its sensors are plain data, its falls decided from the
simulator's own state.
"""

from balance_monitor.sim.scene import load_scene, Scene, SceneError
from balance_monitor.sim.simulation import Fall, FallCause, SensorFrame, SensorWrench, Simulation

__all__ = ['Fall', 'FallCause', 'load_scene', 'Scene', 'SceneError', 'SensorFrame',
           'SensorWrench', 'Simulation']
