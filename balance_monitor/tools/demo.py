# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``make demo``: the whole pipeline on the bundled Talos recording, live and offline.

1. Makes the recording (``OUT/recording``, with its ground truth) unless it is there.
2. Live: starts the three node executables and a recorder of their outputs (``OUT/live``),
   waits until all of them are in the DDS graph, and ``play`` feeds them the recording.
3. Offline: replays the recording (``OUT/replay``, ``OUT/report.json``, ``OUT/plots``).
4. Checks that the live and offline margins agree, and prints a short summary.

Usage: ``python -m balance_monitor.tools.demo --out DIR``. Exit status 1 when they disagree.
"""

import argparse
import json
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
from balance_monitor.cli.main import EXIT_INTERRUPTED
from balance_monitor.nodes.stop_signals import sigterm_as_interrupt
from balance_monitor.params.specs import bundled_config
from balance_monitor.tools.graph_wait import (await_subscriptions, expected_subscriptions,
                                              GraphNotReady)
from balance_monitor.tools.replay_plots import save_replay_plots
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
    if not agreement.agree:
        print('demo: live and offline margins disagree', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
