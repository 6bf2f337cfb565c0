# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The ``balance-monitor`` command.

``balance-monitor analyze SCENARIO.yaml [--com X Y] [--precision M] [--solver S] [--json]
[--plot FILE.png]``, ``balance-monitor check-config CONFIG.yaml [--urdf FILE] [--joints
NAME=VALUE ...] [--contacts NAME ...] [--base-pose X Y Z ROLL PITCH YAW] [--json] [--plot
FILE.png]``, ``balance-monitor bench [--json] [--runs N] [--solvers S ...] [--precision M]
[--scenario FILE.yaml ...]`` and
``balance-monitor latency [--layouts L ...] [--duration S] [--rate HZ] [--config YAML] [--pin]
[--stall-ms MS] [--handler-times]``
(the live nodes over DDS), ``balance-monitor make-recording OUT``, ``balance-monitor replay BAG -o
OUT``, ``balance-monitor play BAG [--clock [HZ]] [--ros-args ...]``, ``balance-monitor record
OUT --topics ... [--ros-args ...]`` and
``balance-monitor sim SCENE.yaml [-o OUT] [--duration S] [--ros] [--realtime] [--report
FILE.json] [--plot DIR]`` (MuJoCo with the monitor in the loop).
Bad input exits with status 2 and one line on standard error.
"""

import argparse
from importlib import metadata
import json
import math
import os
from pathlib import Path
import sys
from typing import Optional, Sequence

from balance_monitor.core.analysis import analysis_summary, analysis_to_dict, analyze
from balance_monitor.core.errors import (EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_INTERRUPTED,
                                         EXIT_NOT_BALANCED, EXIT_TERMINATED, InputError)
from balance_monitor.core.margin import DEFAULT_THIN_MARGIN_M
from balance_monitor.core.polygon import DEFAULT_PRECISION_M
from balance_monitor.core.qp_backends import DEFAULT_SOLVER, FALLBACK_SOLVER, SOLVER_NAMES
from balance_monitor.core.scenario import ScenarioError
from balance_monitor.nodes.stop_signals import sigterm_as_interrupt, Terminated
from balance_monitor.params.scenario_file import load_scenario
from balance_monitor.params.specs import bundled_config
from balance_monitor.tools.bench import (format_table, MIN_SECONDS, run_benchmarks,
                                         run_scenario_benchmarks)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit 2."""

    def error(self, message):
        """Print one line and exit with status 2."""
        self.exit(EXIT_BAD_INPUT, f'{self.prog}: error: {message}\n')


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:   # argparse would say "invalid _finite value"
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'expected a finite number, got {text}')
    return value


def _positive(text: str) -> float:
    value = _finite(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f'expected a positive number, got {text}')
    return value


def _not_negative(text: str) -> float:
    value = _finite(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f'expected a number not below 0, got {text}')
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f'expected an integer >= 0, got {text}')
    return value


def _joint_position(text: str) -> tuple:
    name, equals, value = text.partition('=')
    if not name or not equals:
        raise argparse.ArgumentTypeError(f'expected NAME=VALUE, got {text!r}')
    try:
        return name, _finite(value)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f'{name}: expected a finite number, got {value!r}'
                                         ) from None


def _remap(text: str) -> tuple:
    source, separator, target = text.partition(':=')
    if not source or not separator or not target:
        raise argparse.ArgumentTypeError(f'expected NAME:=TOPIC, got {text!r}')
    return source, target


def _version() -> str:
    try:
        return metadata.version('balance_monitor')
    except metadata.PackageNotFoundError:   # run from a source tree that is not installed
        return 'unknown (not installed)'


def build_parser() -> argparse.ArgumentParser:
    """Return the command-line parser."""
    parser = _Parser(prog='balance-monitor',
                     description='Static balance of a multi-contact robot: contact wrench '
                                 'cones, Chebyshev centre, equilibrium polygon and margins.')
    parser.add_argument('--version', action='version', version=f'%(prog)s {_version()}')
    commands = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    analyze_parser = commands.add_parser('analyze', help='analyse one contact set from a file')
    analyze_parser.add_argument('scenario', help='scenario YAML file')
    analyze_parser.add_argument('--com', nargs=2, type=_finite, metavar=('X', 'Y'),
                                help='CoM to evaluate [m, world]; also the target reference')
    analyze_parser.add_argument('--precision', type=_positive, default=DEFAULT_PRECISION_M,
                                metavar='M', help='polygon precision [m] (default 0.001)')
    analyze_parser.add_argument('--solver', choices=SOLVER_NAMES, default=DEFAULT_SOLVER)
    analyze_parser.add_argument('--json', action='store_true', help='print one JSON object')
    analyze_parser.add_argument('--plot', metavar='FILE.png', help='write a top view')
    check_parser = commands.add_parser(
        'check-config', help="place a parameter file's contacts on a URDF and analyse them")
    check_parser.add_argument('config', help='parameter file (YAML, as the nodes take it)')
    check_parser.add_argument('--urdf', metavar='FILE',
                              help="the robot's URDF (default: the file's urdf_path)")
    check_parser.add_argument('--joints', nargs='+', type=_joint_position, default=[],
                              metavar='NAME=VALUE',
                              help='joint positions [rad or m]; the others are at zero')
    check_parser.add_argument('--contacts', nargs='+', metavar='NAME',
                              help='the candidates to analyse together (default: all)')
    check_parser.add_argument('--base-pose', nargs=6, type=_finite, default=[0.0] * 6,
                              metavar=('X', 'Y', 'Z', 'ROLL', 'PITCH', 'YAW'),
                              help="the base's pose in the world frame [m, rad] (default: "
                                   'at the origin, level)')
    check_parser.add_argument('--namespace', default='/', metavar='NS',
                              help="the nodes' namespace (default /): the file's sections "
                                   'apply as they do to nodes in it')
    check_parser.add_argument('--json', action='store_true', help='print one JSON object')
    check_parser.add_argument('--plot', metavar='FILE.png', help='write a top view')
    bench_parser = commands.add_parser('bench', help='time the solvers (p50, p99)')
    bench_parser.add_argument('--json', action='store_true', help='print a JSON list')
    bench_parser.add_argument('--runs', type=int, default=1000,
                              help='least number of runs per figure')
    bench_parser.add_argument('--min-seconds', type=float, default=MIN_SECONDS, metavar='S',
                              help='least time measured per figure (default 1 s: more runs '
                                   'for fast figures)')
    # OSQP only on request: its 1000 runs of each figure take a quarter of an hour.
    bench_parser.add_argument('--solvers', nargs='+', choices=SOLVER_NAMES,
                              default=[DEFAULT_SOLVER, FALLBACK_SOLVER],
                              help=f'backends to time (default: {DEFAULT_SOLVER} '
                                   f'{FALLBACK_SOLVER}; osqp is slow)')
    bench_parser.add_argument('--contacts', nargs='+', type=int, choices=(1, 2, 3, 4),
                              help="numbers of the built-in scene's surface contacts (default: "
                                   '1 2 3 4, none with --scenario)')
    bench_parser.add_argument('--precision', type=_positive, default=DEFAULT_PRECISION_M,
                              metavar='M', help='polygon precision [m] (default 0.001)')
    bench_parser.add_argument('--scenario', action='append', default=[], metavar='FILE.yaml',
                              help="time a scenario file's contact set, the contacts or the "
                                   'reference CoM moving 1 mm a call (repeatable)')
    latency_parser = commands.add_parser('latency', help='latency of the live nodes over DDS')
    latency_parser.add_argument('--layouts', nargs='+',
                                choices=('monitor', 'three_processes', 'traffic_only'),
                                default=['monitor', 'three_processes'],
                                help='traffic_only: a node with the same traffic and no work, '
                                     'the baseline (default: monitor three_processes)')
    latency_parser.add_argument('--duration', type=_positive, default=20.0, metavar='S',
                                help='feeding time per layout [s] (default 20)')
    latency_parser.add_argument('--rate', type=_positive, default=500.0, metavar='HZ',
                                help='joint-state rate [Hz] (default 500)')
    latency_parser.add_argument('--config', default=None, metavar='YAML',
                                help='parameter file (default: the bundled talos.yaml)')
    latency_parser.add_argument('--pin', action='store_true',
                                help='run the feeder on the first CPU and the nodes on the others')
    latency_parser.add_argument('--stall-ms', type=_not_negative, default=0.0, metavar='MS',
                                help='stop the nodes this long once a second (default 0: never)')
    latency_parser.add_argument('--handler-times', action='store_true',
                                help='start the nodes with handler_timing on and print each '
                                     "input's handler CPU time")
    latency_parser.add_argument('--json', action='store_true', help='print a JSON list')
    make_parser = commands.add_parser('make-recording',
                                      help='generate the Talos multi-contact recording')
    make_parser.add_argument('out', help='bag folder to create')
    make_parser.add_argument('--timeline', choices=('lean_on_wall', 'single_support'),
                             default='lean_on_wall')
    make_parser.add_argument('--seed', type=_seed, default=1, help='noise seed (default 1)')
    make_parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                             help='storage of the bag written (default: mcap)')
    make_parser.add_argument('--config', default=None, metavar='YAML',
                             help='parameter file (default: the bundled talos.yaml)')
    make_parser.add_argument('--truth', default=None, metavar='FILE.json',
                             help='write the ground truth (time, true margin)')
    replay_parser = commands.add_parser('replay', help='replay a rosbag2 recording offline')
    replay_parser.add_argument('bag', help='rosbag2 folder or file (MCAP or sqlite3)')
    replay_parser.add_argument('-o', '--out', required=True, help='output bag folder (new)')
    replay_parser.add_argument('--config', default=None, metavar='YAML',
                               help='parameter file (default: the bundled talos.yaml)')
    replay_parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                               help='storage of the output bag (default: mcap)')
    replay_parser.add_argument('--namespace', default='/', metavar='NS',
                               help="the nodes' namespace on the robot (default /): topics "
                                    'are read and written under it')
    replay_parser.add_argument('--remap', nargs='+', type=_remap, default=[],
                               metavar='NAME:=TOPIC',
                               help="read (and write) the nodes' topic NAME as TOPIC, as a "
                                    "node's -r NAME:=TOPIC does")
    replay_parser.add_argument('--start', type=_finite, default=0.0, metavar='S',
                               help="replay from S [s from the bag's first message], as nodes "
                                    'started then would run (default 0)')
    replay_parser.add_argument('--end', type=_finite, default=None, metavar='S',
                               help='replay up to S [s from the first message] (default: the '
                                    'end)')
    replay_parser.add_argument('--plot', default=None, metavar='DIR', help='write PNG plots')
    replay_parser.add_argument('--report', default=None, metavar='FILE.json',
                               help='write the JSON report')
    replay_parser.add_argument('--plot-at', nargs='+', type=_finite, default=None, metavar='T',
                               help='draw the top views at these times [s from the first '
                                    'message] (default: start, first hand contact, lowest '
                                    'margin)')
    replay_parser.add_argument('--thin-margin', type=float, default=DEFAULT_THIN_MARGIN_M,
                               metavar='M', help='margins below M [m] are reported as thin '
                               f'(default {DEFAULT_THIN_MARGIN_M})')
    sim_parser = commands.add_parser(
        'sim', help='simulate a scene (MuJoCo) with the monitor in the loop')
    sim_parser.add_argument('scene', help='scene YAML file (config/sim/*.yaml)')
    sim_parser.add_argument('-o', '--out', default=None,
                            help='bag folder to write (new): sensors, outputs, sim/fall')
    sim_parser.add_argument('--duration', type=_positive, default=None, metavar='S',
                            help="simulated time [s] (default: the scene's)")
    sim_parser.add_argument('--ros', action='store_true',
                            help='publish on DDS to the real nodes (default: the stages in '
                                 'this process)')
    sim_parser.add_argument('--realtime', action='store_true',
                            help='pace the simulation to the wall clock')
    sim_parser.add_argument('--report', default=None, metavar='FILE.json',
                            help='write the JSON report')
    sim_parser.add_argument('--plot', default=None, metavar='DIR',
                            help='write PNG plots (top views, margins)')
    sim_parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                            help='storage of the bag written (default: mcap)')
    sim_parser.add_argument('--external-nodes', action='store_true',
                            help='with --ros: the nodes are started by the user (ros2 launch '
                                 'balance_monitor sim.launch.py), not by this command')
    _add_ros_args(sim_parser)
    play_parser = commands.add_parser('play', help='publish a bag into DDS at recorded timing')
    play_parser.add_argument('bag', help='rosbag2 folder or file')
    play_parser.add_argument('--rate', type=_positive, default=1.0, help='speed factor')
    play_parser.add_argument('--loop', action='store_true', help='play again at the end')
    play_parser.add_argument('--topics', nargs='+', default=None, metavar='T',
                             help='publish only these topics (default: all); each is published '
                                  "under the node's namespace (-r __ns:=/robot1), but those "
                                  'ROS keeps in the root: /clock, /diagnostics, /tf, '
                                  '/tf_static, /rosout, /parameter_events')
    play_parser.add_argument('--clock', nargs='?', type=_positive, const=100.0, default=None,
                             metavar='HZ',
                             help="publish the bag's time on /clock HZ times a second of wall "
                                  'time (default HZ: 100), as ros2 bag play --clock: held at '
                                  "the bag's start until the first message, then running at "
                                  "--rate, never past the next message's time")
    _add_ros_args(play_parser)
    record_parser = commands.add_parser('record', help='record topics from DDS to MCAP')
    record_parser.add_argument('out', help='bag folder to create')
    record_parser.add_argument('--topics', nargs='+', required=True,
                               help="topics to record (relative ones under the node's "
                                    'namespace)')
    record_parser.add_argument('--duration', type=_positive, default=None, metavar='S',
                               help='stop after S seconds (default: at Ctrl-C)')
    _add_ros_args(record_parser)
    return parser


def _add_ros_args(parser: argparse.ArgumentParser) -> None:
    """Give a sub-command that runs a node ``--ros-args``: all that follows is rclpy's."""
    # REMAINDER: argparse keeps whatever follows (-r, -p, --params-file, ...) for rclpy, up to
    # a '--' that ends the section, as in any ROS executable.
    parser.add_argument('--ros-args', nargs=argparse.REMAINDER, action='extend', default=None,
                        dest='ros_args', metavar='ARG',
                        help="the node's ROS arguments, to the end or to '--': -r "
                             '__ns:=/robot1, -r FROM:=TO, -p use_sim_time:=true, '
                             '--params-file FILE, --log-level LEVEL')


def _rclpy_args(arguments) -> list:
    """Return the command line rclpy is initialised with: the ``--ros-args`` given, if any."""
    if arguments.ros_args is None:
        return ['balance-monitor']
    return ['balance-monitor', '--ros-args', *arguments.ros_args]


def run_play(arguments) -> int:
    """Run ``play``; return the exit status."""
    from balance_monitor.bag.play_record import play, PlayStopped
    try:
        sent = play(Path(arguments.bag), arguments.rate, arguments.loop, topics=arguments.topics,
                    clock_hz=arguments.clock, args=_rclpy_args(arguments))
    except PlayStopped as stopped:   # Ctrl-C or SIGTERM: how a play is often ended
        sent = stopped.sent
    print(f'published {sent} messages')
    return 0


def run_record(arguments) -> int:
    """Run ``record``; return the exit status."""
    from balance_monitor.bag.play_record import record
    counts = record(Path(arguments.out), arguments.topics, arguments.duration,
                    args=_rclpy_args(arguments))
    if counts is None:
        print('balance-monitor record: interrupted while looking for the topics: nothing '
              'written', file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f'wrote {arguments.out}: ' + ', '.join(f'{topic} {count}'
                                                 for topic, count in counts.items()))
    return 0


def run_make_recording(arguments) -> int:
    """Run ``make-recording``; return the exit status."""
    from balance_monitor.bag.recording import make_recording
    out = Path(arguments.out)
    if out.exists():
        raise ValueError(f'{out}: already exists')
    config = Path(arguments.config) if arguments.config else bundled_config('talos.yaml')
    _warn_of_file('make-recording', arguments.config)
    truth = make_recording(out, config, arguments.timeline, arguments.seed,
                           storage=arguments.storage)
    if arguments.truth:
        Path(arguments.truth).write_text(json.dumps(truth))
    crossing = truth['first_negative_s']
    print(f'wrote {out} ({arguments.timeline}, seed {arguments.seed}); true margin below zero '
          f'from t = {crossing:.3f} s' if crossing is not None else
          f'wrote {out}; the true margin stays positive')
    return 0


def run_replay(arguments) -> int:
    """Run ``replay``; return the exit status."""
    from balance_monitor.bag.replay import Replay, replay_summary
    # Found out before the replay, not after it.
    if arguments.report:
        _check_writable('--report', Path(arguments.report).resolve().parent)
    if arguments.plot:
        _check_writable('--plot', Path(arguments.plot).resolve(), create=True)
    elif arguments.plot_at is not None:
        raise ValueError('--plot-at: the top views are drawn with --plot DIR')
    remaps = dict(arguments.remap)
    if len(remaps) != len(arguments.remap):
        raise ValueError('--remap: a topic is remapped twice')
    _warn_of_file('replay', arguments.config, arguments.namespace)
    replay = Replay(Path(arguments.bag), Path(arguments.out), arguments.config,
                    arguments.storage, namespace=arguments.namespace,
                    thin_margin_m=arguments.thin_margin, snapshot_times_s=arguments.plot_at,
                    remaps=remaps, start_s=arguments.start, end_s=arguments.end)
    report = replay.run(progress=sys.stderr.isatty())
    if arguments.report:
        Path(arguments.report).write_text(json.dumps(report, indent=2))
    if arguments.plot:
        from balance_monitor.tools.plots import save_replay_plots
        save_replay_plots(Path(arguments.plot), replay.timeline, replay.thin_margin_m)
        for time_s in replay.missed_snapshot_times_s:
            print(f'balance-monitor replay: --plot-at {time_s:g}: no frame had a margin from '
                  'then on (no region): no top view', file=sys.stderr)
    print(replay_summary(report, Path(arguments.out)))
    return 0


# sim --ros: the nodes failed (did not start, stopped answering).
EXIT_SIM_FAILED = 1


def run_sim(arguments) -> int:
    """Run ``sim``; return the exit status."""
    from balance_monitor.sim.report import report_summary
    from balance_monitor.tools.simulate import simulate
    if arguments.report:
        _check_writable('--report', Path(arguments.report).resolve().parent)
    if arguments.plot:
        _check_writable('--plot', Path(arguments.plot).resolve(), create=True)
    for option, given in (('--ros-args', arguments.ros_args is not None),
                          ('--external-nodes', arguments.external_nodes)):
        if given and not arguments.ros:
            raise ValueError(f'{option}: the nodes run over DDS only with --ros')
    try:
        outcome = simulate(Path(arguments.scene), Path(arguments.out) if arguments.out else None,
                           arguments.duration, arguments.ros, arguments.realtime,
                           arguments.ros_args or (), arguments.storage,
                           start_nodes=not arguments.external_nodes,
                           log=lambda line: print(line, file=sys.stderr))
    except RuntimeError as error:
        if not arguments.ros:   # a defect: with its traceback
            raise
        from balance_monitor.tools.sim_bridge import BridgeError
        if not isinstance(error, BridgeError):
            raise
        print(f'balance-monitor sim: {error}', file=sys.stderr)
        return EXIT_SIM_FAILED
    if arguments.report:
        Path(arguments.report).write_text(json.dumps(outcome.report, indent=2))
    if arguments.plot and outcome.trace is not None and len(outcome.trace):
        from balance_monitor.tools.sim_plots import save_sim_plots
        save_sim_plots(Path(arguments.plot), outcome.result, outcome.trace)
    print(report_summary(outcome.report, arguments.out))
    return 0


def _print_warnings(command: str, config, warnings: Sequence[str]) -> None:
    """Print a parameter file's warnings, a line each."""
    for warning in warnings:
        print(f'balance-monitor {command}: warning: {config}: {warning}', file=sys.stderr)


def _warn_of_file(command: str, config: Optional[str], namespace: str = '/') -> None:
    """Warn of what looks wrong in a ``--config`` file first: it may explain an error."""
    if config and Path(config).is_file():   # the bundled files have none; a missing one: later
        from balance_monitor.params.parameter_file import ParameterFile
        from balance_monitor.params.topic_names import namespace_name
        try:
            namespace = namespace_name(namespace)
        except ValueError:   # the command refuses it, with the option's name
            return
        _print_warnings(command, config, ParameterFile(config).warnings(namespace))


def _check_writable(option: str, folder: Path, create: bool = False) -> None:
    """
    Raise ValueError unless files can be written into ``folder``.

    :param create: the folder may not exist yet: then its nearest existing parent must be
        writable.
    """
    existing = folder
    while create and not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK):
        raise ValueError(f'{option}: cannot write into {folder}')


def run_latency(arguments) -> int:
    """Run ``latency``; return the exit status."""
    from balance_monitor.tools.latency_bench import format_latency, run_latency as measure
    config = Path(arguments.config) if arguments.config else bundled_config('talos.yaml')
    if not config.is_file():
        raise ValueError(f'{config}: no such parameter file')
    if arguments.stall_ms >= 1000.0:
        raise ValueError(f'--stall-ms: the nodes are stopped once a second, so a stop must be '
                         f'shorter than 1000 ms, got {arguments.stall_ms:g}')
    _warn_of_file('latency', arguments.config)
    rows = [measure(layout, arguments.duration, arguments.rate, config, arguments.pin,
                    arguments.stall_ms, arguments.handler_times)
            for layout in arguments.layouts]
    print(json.dumps(rows, indent=2) if arguments.json else format_latency(rows))
    return 0


def run_analyze(arguments) -> int:
    """Run ``analyze``; return the exit status."""
    scenario = load_scenario(arguments.scenario)
    try:
        analysis = analyze(scenario, arguments.com, arguments.precision, arguments.solver)
    except InputError as error:   # contacts out of double precision's range
        raise ValueError(f'{arguments.scenario}: {error}') from None
    return _finish('analyze', arguments.scenario, analysis, arguments.plot, arguments.com,
                   json.dumps(analysis_to_dict(analysis), indent=2) if arguments.json
                   else analysis_summary(analysis))


def _finish(command: str, source, analysis, plot, measured_xy, text: str) -> int:
    """
    Write the top view if asked and print ``text``; return the exit status.

    :param source: the file analysed, named when no CoM balances (status 1, one line on
        standard error).
    :param measured_xy: the CoM drawn as measured (blue), or None.
    """
    if plot:
        from balance_monitor.tools.plots import save_top_view
        target = analysis.chebyshev.com_target_m if analysis.chebyshev.ok else None
        try:
            save_top_view(plot, analysis.polygon, analysis.scenario.contacts, target,
                          analysis.chebyshev.r_com_m, measured_xy,
                          title=f'{analysis.scenario.name} ({analysis.status})')
        except OSError as error:
            raise ValueError(f'{plot}: cannot write the plot: {error.strerror}') from None
    print(text)
    if analysis.polygon.is_empty:
        print(f'balance-monitor {command}: {source}: {analysis.status}: '
              f'{analysis.polygon.message}', file=sys.stderr)
        return EXIT_NOT_BALANCED
    return 0


def run_check_config(arguments) -> int:
    """Run ``check-config``; return the exit status."""
    from balance_monitor.params.parameter_file import ParameterFile
    from balance_monitor.params.topic_names import namespace_name
    config = Path(arguments.config)
    if not config.is_file():
        raise ValueError(f'{config}: no such parameter file')
    try:
        namespace = namespace_name(arguments.namespace)
    except ValueError as error:
        raise ValueError(f'--namespace: {error}') from None
    parameter_file = ParameterFile(config)
    warnings = parameter_file.warnings(namespace)
    try:
        return _check_config(arguments, config, parameter_file.by_node(namespace), warnings)
    except ValueError:   # a misspelt parameter may be why
        _print_warnings('check-config', config, warnings)
        raise


def _check_config(arguments, config: Path, parameters: dict, warnings: Sequence[str]) -> int:
    """Check the file's contacts on the URDF; print the report; return the exit status."""
    from balance_monitor.params.specs import ESTIMATOR_PARAMETERS, stage_values
    from balance_monitor.params.config_check import (check_config, config_check_summary,
                                                     config_check_to_dict)
    urdf_path = arguments.urdf or stage_values(
        ESTIMATOR_PARAMETERS, parameters['contact_estimator'].__getitem__)['urdf_path']
    if not urdf_path:
        raise ValueError(f'{config}: no urdf_path (the nodes take robot_description): give '
                         '--urdf FILE')
    try:
        urdf = Path(urdf_path).read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f'{urdf_path}: cannot read the URDF: {error}') from None
    joints = dict(arguments.joints)
    if len(joints) != len(arguments.joints):
        raise ValueError('--joints: a joint is given twice')
    check = check_config(parameters, urdf, joints, arguments.contacts, config.name,
                         arguments.base_pose[:3], arguments.base_pose[3:], warnings)
    return _finish('check-config', config, check.analysis, arguments.plot, check.com_m,
                   json.dumps(config_check_to_dict(check), indent=2) if arguments.json
                   else config_check_summary(check))


def _bench_scenario(path: str):
    """Return a scenario file's scenario, its equilibrium checked as ``analyze`` does."""
    from balance_monitor.core.contact import centroid_m
    from balance_monitor.core.equilibrium import build_equilibrium
    scenario = load_scenario(path)
    try:
        build_equilibrium(scenario.contacts, scenario.mass_kg, scenario.gravity_mps2,
                          centroid_m(scenario.contacts))
    except InputError as error:   # contacts out of double precision's range
        raise ValueError(f'{path}: {error}') from None
    return scenario


def run_bench(arguments) -> int:
    """Run ``bench``; return the exit status."""
    if arguments.runs < 1:
        raise ValueError('--runs must be at least 1')
    if not arguments.min_seconds >= 0.0:
        raise ValueError('--min-seconds must be a non-negative number')
    scenarios = [_bench_scenario(path) for path in arguments.scenario]   # all before timing
    counts = arguments.contacts or ([] if scenarios else [1, 2, 3, 4])
    rows = run_benchmarks(arguments.solvers, counts, arguments.runs,
                          min_seconds=arguments.min_seconds, precision_m=arguments.precision)
    rows += run_scenario_benchmarks(scenarios, arguments.solvers, arguments.runs,
                                    arguments.min_seconds, arguments.precision)
    print(json.dumps(rows, indent=2) if arguments.json else format_table(rows))
    return 0


def main(argv=None) -> int:
    """Entry point of ``balance-monitor``."""
    arguments = build_parser().parse_args(argv)
    commands = {'analyze': run_analyze, 'check-config': run_check_config, 'bench': run_bench,
                'latency': run_latency, 'make-recording': run_make_recording,
                'replay': run_replay, 'play': run_play, 'record': run_record,
                'sim': run_sim}
    try:
        with sigterm_as_interrupt():   # SIGTERM cleans up as Ctrl-C does
            return commands[arguments.command](arguments)
    except BrokenPipeError:   # the reader of the output is gone (| head): end without a word
        # Python's own flush at exit would raise it again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except (ScenarioError, ValueError, OSError) as error:
        print(f'balance-monitor {arguments.command}: {error}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except Terminated:
        print(f'balance-monitor {arguments.command}: terminated', file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:   # a replay leaves nothing behind then (see Replay.run)
        print(f'balance-monitor {arguments.command}: interrupted', file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == '__main__':
    sys.exit(main())
