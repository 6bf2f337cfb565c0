# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``make demo``: the whole pipeline on the bundled Talos recording, live and offline.

1. Makes the recording (``OUT/recording``, with its ground truth) unless it is there.
2. Live: starts the three node executables and a recorder of their outputs (``OUT/live``),
   waits until all of them are in the DDS graph, and ``play`` feeds them the recording.
3. Offline: replays the recording (``OUT/replay``, ``OUT/report.json``, ``OUT/plots``).
4. Checks that the live and offline margins agree, and prints a short summary.
5. Simulates ``config/sim/slope_wall.yaml`` (Talos in MuJoCo, pushed toward the wall until it
   falls) with ``balance-monitor sim``, offline and live (``--ros``: the real nodes over DDS,
   in lock-step) at once (``OUT/sim/offline``, ``OUT/sim/live``: report, plots, bag), and
   checks that their margins agree frame by frame.

Usage: ``python -m balance_monitor.tools.demo --out DIR``. Exit status 1 when live and
offline disagree, or a simulation fails.
"""

import argparse
import json
import math
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from balance_monitor.bag.margin_agreement import compare_margins
from balance_monitor.bag.play_record import play
from balance_monitor.bag.recording import make_recording
from balance_monitor.bag.replay import Replay
from balance_monitor.bag.sim_bag import margins_by_log_time
from balance_monitor.core.errors import EXIT_INTERRUPTED
from balance_monitor.nodes.stop_signals import sigterm_as_interrupt
from balance_monitor.params.specs import bundled_config
from balance_monitor.tools.graph_wait import (await_subscriptions, expected_subscriptions,
                                              GraphNotReady)
from balance_monitor.tools.plots import save_replay_plots
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

NODES = ('contact_estimator', 'chebyshev_solver', 'balance_region')
RECORDED = ('com', 'contacts', 'com_target', 'chebyshev/com_radius', 'region/margin',
            'region/target_margin', 'region/polygon')
# The longest the nodes and the recorder may take to be in the graph [s] (on this 2-core
# machine ~1.2 s, or ~3.6 s when discovery waits for Fast DDS's first periodic announcement).
GRAPH_TIMEOUT_S = 60.0
# Live and offline polygons may come from different noisy samples when the live graph drops
# messages: margins then differ by the sensor noise, far below the polygon's 1 mm precision.
AGREEMENT_TOLERANCE_M = 2e-4
SIM_SCENE = 'sim/slope_wall.yaml'
# The simulation's frames go to the live nodes in lock-step: each margin comes from the same
# inputs through the same stages as offline.
SIM_AGREEMENT_M = 2e-4


def _recording(out: Path, config: Path) -> Path:
    bag = out / 'recording'
    truth = out / 'recording_truth.json'
    if bag.exists() and truth.exists():
        print(f'using {bag}')
        return bag
    shutil.rmtree(bag, ignore_errors=True)
    started = time.perf_counter()
    truth.write_text(json.dumps(make_recording(bag, config)))
    print(f'made {bag} in {time.perf_counter() - started:.1f} s')
    return bag


def _live(bag: Path, live: Path, config: Path) -> None:
    binaries = Path(sys.executable).parent
    nodes = [subprocess.Popen([str(binaries / name), '--ros-args', '--params-file', str(config),
                               '--log-level', 'warn']) for name in NODES]
    recorder = subprocess.Popen([str(binaries / 'balance-monitor'), 'record', str(live),
                                 '--topics', *RECORDED], stdout=subprocess.DEVNULL)
    processes = dict(zip(NODES, nodes), record=recorder)
    context = Context()
    # Ctrl-C and SIGTERM stay the demo's (KeyboardInterrupt), as without rclpy.
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('balance_monitor_demo', context=context)
    try:
        waited_s = await_subscriptions(
            node, expected_subscriptions(config, RECORDED, one_process=False), GRAPH_TIMEOUT_S,
            lambda: next((f'{name} ended with status {process.returncode}'
                          for name, process in processes.items()
                          if process.poll() is not None), None))
        print(f'live: the three nodes and the recorder in the graph after {waited_s:.1f} s')
        started = time.perf_counter()
        sent = play(bag, context=context)
        time.sleep(1.0)   # the last outputs
        print(f'live: played {sent} messages in {time.perf_counter() - started:.1f} s into '
              'the three nodes')
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for process in processes.values():
            process.send_signal(signal.SIGINT)
        for process in processes.values():
            process.wait(timeout=20)


def _sim_outcome(report: dict) -> str:
    """Return what a simulation's report says of the margin and the fall, in one line."""
    fall, margin = report['fall'], report['margin']
    first = margin['first_negative_s']
    if not fall['detected']:
        return f'no fall; margin min {margin["min"] * 1e3:.1f} mm'
    truth = (f'fall (ground truth: {fall["cause"]} of {fall["contact"]}) at '
             f't = {fall["time_s"]:.3f} s')
    if first is None or first > fall['time_s']:
        lowest_m = margin.get('min_before_fall', margin['min'])
        return f'{truth}; the margin stayed above zero before it (min {lowest_m * 1e3:.1f} mm)'
    return (f'margin below zero from t = {first:.3f} s, {truth}, '
            f'{fall["time_s"] - first:.3f} s later')


def _simulation(out: Path) -> int:
    """Simulate slope_wall offline and live at once; print what they said; return the status."""
    scene = bundled_config(SIM_SCENE)
    folder = out / 'sim'
    shutil.rmtree(folder, ignore_errors=True)
    command = [str(Path(sys.executable).parent / 'balance-monitor'), 'sim', str(scene)]
    processes = {}
    started = time.perf_counter()
    try:
        for mode, options in (('offline', []), ('live', ['--ros'])):
            (folder / mode).mkdir(parents=True)
            with open(folder / mode / 'log.txt', 'w') as log:   # its summary and warnings
                processes[mode] = subprocess.Popen(
                    [*command, '-o', str(folder / mode / 'bag'), '--report',
                     str(folder / mode / 'report.json'), '--plot', str(folder / mode / 'plots'),
                     *options], stdout=log, stderr=subprocess.STDOUT)
        for mode, process in processes.items():
            if process.wait() != 0:
                lines = (folder / mode / 'log.txt').read_text().strip().splitlines()
                print(f'demo: balance-monitor sim ({mode}) ended with status '
                      f'{process.returncode}: {lines[-1] if lines else ""}', file=sys.stderr)
                return 1
    finally:
        for process in processes.values():
            if process.poll() is None:   # interrupted: the live one stops its nodes
                process.send_signal(signal.SIGINT)
                process.wait(timeout=30)
    wall_s = time.perf_counter() - started
    report = json.loads((folder / 'offline' / 'report.json').read_text())
    offline = margins_by_log_time(folder / 'offline' / 'bag')
    live = margins_by_log_time(folder / 'live' / 'bag')
    both = sorted(set(offline) & set(live))
    largest_m = max((abs(offline[stamp] - live[stamp]) for stamp in both), default=math.inf)
    print(f'sim: {scene.stem} (Talos in MuJoCo), {report["simulated_s"]:.2f} s simulated '
          f'offline and live (monitor over DDS, lock-step) at once in {wall_s:.1f} s')
    print(f'sim offline: {_sim_outcome(report)}')
    print(f'sim live vs offline: {len(both)} margins of the same frames (of {len(offline)} '
          f'offline), largest difference {largest_m * 1e3:.3f} mm')
    print(f'wrote {folder}/offline and {folder}/live (report.json, plots, bag)')
    if len(both) < 0.99 * len(offline) or largest_m > SIM_AGREEMENT_M:
        print("demo: the simulation's live and offline margins disagree", file=sys.stderr)
        return 1
    return 0


def main(argv=None) -> int:
    """Run the demo; return the exit status (130 when stopped by Ctrl-C or SIGTERM)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', type=Path, default=Path('out'))
    arguments = parser.parse_args(argv)
    try:
        with sigterm_as_interrupt():   # the nodes it started are stopped either way
            return _demo(arguments.out)
    except KeyboardInterrupt:
        print('demo: interrupted', file=sys.stderr)
        return EXIT_INTERRUPTED
    except GraphNotReady as error:
        print(f'demo: the live nodes did not start: {error}', file=sys.stderr)
        return 1


def _demo(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    config = bundled_config('talos.yaml')
    bag = _recording(out, config)
    for stale in ('live', 'replay', 'plots'):
        shutil.rmtree(out / stale, ignore_errors=True)
    _live(bag, out / 'live', config)
    replay = Replay(bag, out / 'replay', config)
    report = replay.run()
    (out / 'report.json').write_text(json.dumps(report, indent=2))
    save_replay_plots(out / 'plots', replay.timeline, replay.thin_margin_m)
    agreement = compare_margins(out / 'live', out / 'replay', AGREEMENT_TOLERANCE_M)
    truth = json.loads((out / 'recording_truth.json').read_text())
    margin = report['margin']
    crossing = margin['negative_intervals'][0][0] if margin['negative_intervals'] else None
    print(f'offline: margin min {margin["min"] * 1e3:.1f} mm, below zero from t = '
          f'{crossing:.3f} s (ground truth {truth["first_negative_s"]:.3f} s); replay '
          f'{report["speed_x_realtime"]:.2f}x real time' if crossing is not None else
          f'offline: margin min {margin["min"] * 1e3:.1f} mm, never below zero')
    print(f'live vs offline: {agreement.live_count} live margins of {agreement.offline_count}, '
          f'{agreement.within_tolerance * 100:.1f} % within '
          f'{agreement.tolerance_m * 1e3:.1f} mm (largest difference '
          f'{agreement.max_difference_m * 1e3:.3f} mm)')
    print(f'wrote {out}/replay, {out}/live, {out}/report.json and {out}/plots')
    status = 0
    if not agreement.agree:
        print('demo: live and offline margins disagree', file=sys.stderr)
        status = 1
    return _simulation(out) or status


if __name__ == '__main__':
    sys.exit(main())
