# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``balance-monitor sim SCENE.yaml``: a scene simulated with the monitor in the loop.

Offline (the default) the stages run in this process on the simulated sensors
(:class:`~balance_monitor.sim.offline.PipelineConsumer`), as fast as the machine allows;
``ros=True`` publishes the sensors on DDS to the real nodes instead
(:class:`~balance_monitor.tools.sim_bridge.RosBridge`). With ``out`` the inputs, the monitor's
outputs and the ground-truth fall are written to a bag that ``balance-monitor replay`` reads,
whole or not at all. The result is the report of :mod:`balance_monitor.sim.report`.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence

from balance_monitor.bag.sim_bag import jazzy_typestore, sim_bag
from balance_monitor.core.polygon import DEFAULT_PRECISION_M
from balance_monitor.core.qp_backends import DEFAULT_SOLVER
from balance_monitor.nodes.stop_signals import usable_cpus
from balance_monitor.pipeline.health import LEVEL_NAMES
from balance_monitor.sim.forked import run_forked
from balance_monitor.sim.monitor_trace import MonitorTrace
from balance_monitor.sim.offline import PipelineConsumer
from balance_monitor.sim.report import build_report
from balance_monitor.sim.run import RunResult, SimulationRun
from balance_monitor.sim.scene import load_scene


@dataclass
class SimulationOutcome:
    """
    What a simulation gave.

    :ivar report: the report (see :data:`balance_monitor.sim.report.FIELDS`).
    :ivar result: the ground truth.
    :ivar trace: what the monitor said at each frame (None: nothing heard).
    """

    report: dict
    result: RunResult
    trace: Optional[MonitorTrace]


def simulate(scene_path: Path, out: Optional[Path] = None, duration_s: Optional[float] = None,
             ros: bool = False, realtime: bool = False, ros_args: Sequence[str] = (),
             storage: str = 'mcap', parallel: Optional[bool] = None,
             start_nodes: bool = True,
             log: Callable[[str], None] = lambda line: None) -> SimulationOutcome:
    """
    Simulate a scene with the monitor in the loop.

    :param scene_path: the scene file (``config/sim/*.yaml``).
    :param out: the bag folder to write (must not exist), or None.
    :param duration_s: simulated time [s]; None: the scene's.
    :param ros: run the real nodes over DDS instead of the stages in process.
    :param realtime: pace the simulation to the wall clock.
    :param ros_args: the nodes' ROS arguments (``ros`` only).
    :param storage: the bag's storage, ``mcap`` or ``sqlite3``.
    :param parallel: offline, the physics in a second process (:mod:`~balance_monitor.sim.forked`;
        the same run either way); None: when this process may use two CPUs.
    :param start_nodes: ``ros``: start the nodes (else the user has: ``ros2 launch
        balance_monitor sim.launch.py``).
    :param log: prints a progress line.
    :raises SceneError: a bad scene, a robot that does not settle (one line naming why).
    :raises FileExistsError: ``out`` exists.
    """
    scene = load_scene(scene_path)
    if out is not None and Path(out).exists():
        raise FileExistsError(f'{out}: already exists (never overwritten)')
    if ros:
        from balance_monitor.tools.sim_bridge import RosBridge
        consumer = RosBridge(scene, ros_args, start_nodes=start_nodes, lock_step=not realtime,
                             log=log)
    else:
        consumer = PipelineConsumer(scene)
    if not ros and (parallel if parallel is not None else usable_cpus() >= 2):
        def run():
            return run_forked(scene, consumer, duration_s, realtime)
    else:
        run = SimulationRun(scene, consumer, duration_s, realtime).run
    if out is None:
        result = run()
    else:
        with sim_bag(Path(out), jazzy_typestore(), storage) as bag:
            consumer.recorder = bag
            result = run()
    trace = getattr(consumer, 'trace', None)
    extra = {}
    if isinstance(consumer, PipelineConsumer):
        region = consumer.parameters['balance_region']
        solver = region.get('solver', DEFAULT_SOLVER)
        precision = region.get('precision', DEFAULT_PRECISION_M)
        first = consumer.first_rejection
        extra = {
            'topics': dict(sorted(consumer.counts.items())),
            'rejected_inputs': consumer.rejected_inputs,
            'first_rejection': None if first is None else
            {'stage': first.stage, 'topic': first.topic, 'reason': first.reason},
            'final_health': {name: {'level': LEVEL_NAMES[stage.health.level],
                                    'message': stage.health.message}
                             for name, stage in consumer.pipeline.stages.items()},
        }
    else:
        solver, precision = DEFAULT_SOLVER, DEFAULT_PRECISION_M
    report = build_report(result, trace, getattr(consumer, 'timings_s', None), solver,
                          precision, extra)
    return SimulationOutcome(report, result, trace)
