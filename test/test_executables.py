# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The node executables as separate processes: same outputs, clean shutdown, clear start errors."""

import json
import os
from pathlib import Path
import queue
import signal
import subprocess
import sys
import threading
import time

from balance_monitor.cli.main import main
from balance_monitor.nodes.base import ros_arguments
from balance_monitor.params.parameter_file import read_config
from balance_monitor.params.specs import ParameterFileError
from balance_monitor.robot.robot_model import RobotModel
from balance_monitor.robot.robots import talos_urdf
from balance_monitor.tools.graph_wait import await_subscriptions, expected_subscriptions
from balance_monitor.tools.latency_bench import _Feeder, format_latency
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import pytest
import rclpy
from rclpy.context import Context
from ros_harness import first_margin, Harness, OUTPUTS, TALOS_CONFIG
from test_nodes import publish_until, stand, STANDING_LOAD_N

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BIN = Path(sys.executable).parent
LAYOUTS = {'monitor': [['monitor']],
           'three_processes': [['contact_estimator'], ['chebyshev_solver'], ['balance_region']]}


@pytest.mark.parametrize('layout', sorted(LAYOUTS))
def test_executables_publish_the_margin_of_the_core(layout):
    processes = [subprocess.Popen([str(BIN / command[0]), '--ros-args', '--params-file',
                                   str(TALOS_CONFIG)], stderr=subprocess.PIPE, text=True)
                 for command in LAYOUTS[layout]]
    live = Harness([])
    try:
        # Processes started together come up seconds apart on a loaded machine: wait until
        # the graph has their subscriptions (and the harness's), or one of them has ended.
        await_subscriptions(live.node, expected_subscriptions(
            TALOS_CONFIG, list(OUTPUTS), one_process=layout == 'monitor'), 60.0,
            failed=lambda: next((f'{process.args[0]} ended with status {process.returncode}'
                                 for process in processes if process.poll() is not None),
                                None))
        live.publish_description()
        stand(live, topic='region/margin')
        # Between processes the sensor-data subscriptions may drop a message under load: the
        # state is constant, so publish it again until the solver has answered.
        assert publish_until(live, lambda: live.publish_state(live.configuration(),
                                                              STANDING_LOAD_N),
                             lambda: live.last('chebyshev/com_radius') is not None
                             and live.last('chebyshev/com_radius').data > 0.03)
        assert live.last('region/margin').data == pytest.approx(live.margin_of_last_com_m(),
                                                                abs=1e-6)
    finally:
        live.close()
        for process in processes:
            process.send_signal(signal.SIGINT)
        codes = [process.wait(timeout=10) for process in processes]
    assert codes == [0] * len(processes), [process.stderr.read() for process in processes]


@pytest.mark.parametrize('signal_number', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_a_waiting_node_with_status_0(signal_number):
    # Ctrl-C, or a process manager's SIGTERM: the DDS entities are torn down, status 0.
    process = subprocess.Popen([str(BIN / 'chebyshev_solver'), '--ros-args', '--params-file',
                                str(TALOS_CONFIG)], stderr=subprocess.PIPE, text=True)
    live = Harness([])
    try:
        assert live.spin_until(lambda: any(status.name == 'chebyshev_solver'
                                           for array in live.received['/diagnostics']
                                           for status in array.status), timeout_s=20.0)
    finally:
        live.close()
        process.send_signal(signal_number)
        try:
            code = process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            raise
    assert code == 0, process.stderr.read()


def test_ctrl_c_ends_a_busy_node_between_callbacks():
    # SIGINT while the node works: rclpy's own handler raised KeyboardInterrupt inside a
    # callback, which the executor reported as FATAL with a traceback (3 runs in 3).
    process = subprocess.Popen([str(BIN / 'monitor'), '--ros-args', '--params-file',
                                str(TALOS_CONFIG)], stderr=subprocess.PIPE, text=True)
    live = Harness([])
    try:
        live.publish_description()
        stand(live, topic='region/margin')
        q = live.configuration()
        for step in range(300):   # 500 Hz for 0.6 s, the signal halfway
            live.publish_state(q, STANDING_LOAD_N)
            if step == 150:
                process.send_signal(signal.SIGINT)
            live.spin_for(0.002)
    finally:
        live.close()
        try:
            code = process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            raise
    errors = process.stderr.read()
    assert code == 0, errors
    assert 'FATAL' not in errors and 'Traceback' not in errors, errors


def estimator_with(*parameters: str) -> subprocess.CompletedProcess:
    """Run contact_estimator on talos.yaml with ``-p`` overrides, until it exits."""
    arguments = [str(BIN / 'contact_estimator'), '--ros-args', '--params-file',
                 str(TALOS_CONFIG)]
    for parameter in parameters:
        arguments += ['-p', parameter]
    return subprocess.run(arguments, capture_output=True, text=True, timeout=30)


def test_a_node_with_invalid_parameters_exits_2_with_the_reason():
    completed = estimator_with('contacts.left_foot.force_off_n:=500.0')
    assert completed.returncode == 2
    assert "parameter 'contacts.left_foot.force_off_n': 500.0 N must be below force_on_n" in \
        completed.stderr


@pytest.mark.parametrize('line, value, node_says, reader_says', [
    ('force_off_n: 30.0', 'force_off_n: 30',
     "'contacts.left_foot.force_off_n' to '30' of type 'INTEGER', expecting type 'DOUBLE' (ROS 2 "
     'converts no type: write doubles with a decimal point, 30.0 for 30)',
     "'contacts.left_foot.force_off_n': 30 is read as an integer, and the node takes a double "
     'only (ROS 2 converts none): write 30.0'),
    ('input_queue_depth: 200 ', 'input_queue_depth: 200.0 ',
     "'input_queue_depth' to '200.0' of type 'DOUBLE', expecting type 'INTEGER' (ROS 2 converts "
     'no type: write integers without a decimal point)',
     "'input_queue_depth': 200.0 is read as a double, and the node takes an integer only: "
     'write 200'),
    ('half_width: 0.06', 'half_width: [0.06]',
     "'contacts.left_foot.half_width' to '[0.06]' of type 'DOUBLE_ARRAY', expecting type "
     "'DOUBLE'",
     "'contacts.left_foot.half_width': [0.06] is read as doubles, and the node takes a double "
     'only'),
    ('offset_xyz: [0.0, 0.0, -0.05]', 'offset_xyz: [0, 0.0, -0.05]',
     'Sequence should be of same type',
     "'contacts.left_hand.offset_xyz': [0, 0.0, -0.05] mixes types: rcl reads a list of one "
     'type only (write [0.0, 0.0, -0.05])'),
])
def test_a_value_the_node_refuses_for_its_type_is_refused_by_the_file_reader_too(
        tmp_path, line, value, node_says, reader_says):
    # ROS 2 types a file's values as YAML writes them and converts none: replay and
    # check-config took 30 for a double, where the node would not start.
    params = tmp_path / 'params.yaml'
    params.write_text(TALOS_CONFIG.read_text().replace(line, value, 1))
    completed = subprocess.run([str(BIN / 'contact_estimator'), '--ros-args', '--params-file',
                                str(params)], capture_output=True, text=True, timeout=30)
    assert completed.returncode == 2
    assert node_says in completed.stderr.splitlines()[-1]
    with pytest.raises(ParameterFileError) as refused:
        read_config(params)
    assert str(refused.value) == f'{params}: parameter {reader_says}'


def first_words(arguments: list, count: int, timeout_s: float = 20.0) -> list:
    """
    Start an executable; return the first ``count`` lines of its standard error, then stop it.

    Fewer lines when it says less within ``timeout_s``. Read by a thread: a select on the pipe
    misses lines that the reader has already buffered.
    """
    process = subprocess.Popen(arguments, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stderr],
                     daemon=True).start()
    words, deadline = [], time.monotonic() + timeout_s
    try:
        while len(words) < count and deadline > time.monotonic():
            try:
                words.append(lines.get(timeout=deadline - time.monotonic()))
            except queue.Empty:
                break
    finally:
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 0
    return words


def test_a_node_logs_the_parameters_its_file_sets_that_no_node_declares(tmp_path):
    # rclpy drops them without a word: a misspelt friction kept its default.
    params = tmp_path / 'typo.yaml'
    params.write_text(TALOS_CONFIG.read_text().replace('friction: 0.7', 'frition: 0.7', 1))
    line, = first_words([str(BIN / 'contact_estimator'), '--ros-args', '--params-file',
                         str(params)], 1)
    assert line.startswith('[WARN] ')
    assert line.endswith(f'[contact_estimator]: {params}: /**: contacts.left_foot.frition: no '
                         'balance_monitor node has this parameter (did you mean '
                         'contacts.left_foot.friction?): ignored\n')


def test_a_node_logs_a_parameter_override_no_node_of_its_process_declares():
    # The overrides it has, and another node's, come first: a warning of them would too.
    lines = first_words([str(BIN / 'contact_estimator'), '--ros-args', '--params-file',
                         str(TALOS_CONFIG), '-p', 'contact_estimator:max_rate:=100.0', '-p',
                         'chebyshev_solver:mass:=1.0', '-p', 'contacts.left_foot.frition:=0.5',
                         '-p', 'mass:=90.0'], 2)
    assert [line.split('] ', 2)[-1] for line in lines] == [
        '[contact_estimator]: -p contacts.left_foot.frition: contact_estimator has no such '
        'parameter (did you mean contacts.left_foot.friction?): ignored\n',
        '[contact_estimator]: -p mass: contact_estimator has no such parameter '
        '(chebyshev_solver and balance_region have it): ignored\n']


def test_the_parameters_of_a_command_line_are_those_of_its_ros_args_sections():
    assert ros_arguments(['monitor', '--params-file', 'not_ros.yaml', '-p', 'b:=1',
                          '--ros-args', '-p', 'a:=1', '--params-file', 'a.yaml',
                          '--param', 'monitor:c.d:=x', '--', '--params-file', 'b.yaml',
                          '--ros-args', '--params-file', 'c.yaml']) == (
        ['a.yaml', 'c.yaml'], [('', 'a'), ('monitor', 'c.d')])


def test_a_wrench_topic_that_is_not_a_topic_name_exits_2_with_the_reason():
    # Before it was checked, rclpy's subscription raised a traceback out of the node.
    completed = estimator_with('contacts.left_foot.wrench_topic:=left ankle')
    assert completed.returncode == 2
    assert "parameter 'contacts.left_foot.wrench_topic': 'left ankle' is not a ROS topic" in \
        completed.stderr
    assert 'Traceback' not in completed.stderr


def test_a_urdf_path_that_does_not_parse_exits_2_naming_the_file(tmp_path):
    urdf = tmp_path / 'broken.urdf'
    urdf.write_text('<robot name="broken"')
    completed = estimator_with(f'urdf_path:={urdf}')
    assert completed.returncode == 2
    assert f'contact_estimator: cannot start: urdf_path {urdf}: the URDF does not parse' in \
        completed.stderr


@pytest.mark.parametrize('content, reason', [
    (None, 'Error opening YAML file'),
    ('- a\n- b\n', 'Sequences cannot be key at line 1'),
])
def test_a_params_file_rcl_cannot_read_exits_2_with_one_line(tmp_path, content, reason):
    # rclpy.init raised rcl's error with a traceback, and exit status 1.
    params = tmp_path / 'params.yaml'
    if content is not None:
        params.write_text(content)
    completed = subprocess.run([str(BIN / 'monitor'), '--ros-args', '--params-file',
                                str(params)], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 2
    assert completed.stderr.splitlines()[-1] == (
        f"monitor: cannot start: Couldn't parse params file: '--params-file {params}'. "
        f'Error: {reason}')
    assert 'Traceback' not in completed.stderr


def test_a_teardown_that_hangs_is_ended_by_the_watchdog():
    code = ('import time\n'
            'from balance_monitor.nodes.base import shutdown_watchdog\n'
            'with shutdown_watchdog(0.5):\n'
            '    time.sleep(30)\n')
    completed = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                               timeout=20)
    assert completed.returncode == 1 and 'Timeout' in completed.stderr, completed.stderr


@pytest.mark.parametrize('signal_number', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_latency_benchmark_and_its_nodes_with_130(signal_number):
    # To the benchmark alone (kill, a process manager): rclpy's handler shut its context down
    # and let it feed on to the end of the run. The nodes are stopped with it.
    process = subprocess.Popen([str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor',
                                '--duration', '60'], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    assert first_margin(process), process.communicate(timeout=10)   # started and fed
    process.send_signal(signal_number)
    # Far from the 60 s run: an exit that late fails here (a node's teardown watchdog is 5 s).
    out, err = process.communicate(timeout=40)
    assert (process.returncode, out, err) == (130, '', 'balance-monitor latency: interrupted\n')
    with pytest.raises(ProcessLookupError):   # nothing is left of its process group
        os.killpg(process.pid, 0)


def test_a_pinned_latency_run_keeps_the_nodes_off_the_feeders_cpu():
    cpus = sorted(os.sched_getaffinity(0))
    command = [str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor', '--duration',
               '1', '--pin', '--json']
    # With one CPU to use (inherited from this thread), there is none to keep for the nodes.
    os.sched_setaffinity(0, cpus[:1])
    try:
        alone = subprocess.run(command, capture_output=True, text=True, timeout=60)
    finally:
        os.sched_setaffinity(0, cpus)
    assert (alone.returncode, alone.stdout, alone.stderr) == (
        2, '', f'balance-monitor latency: --pin needs two CPUs, one for the feeder and the '
               f'others for the nodes; this process may use only CPU {cpus[:1]}\n')
    if len(cpus) < 2:
        pytest.skip(f'one CPU ({cpus}): a pinned run needs two')
    completed = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    row, = json.loads(completed.stdout)
    # What the kernel says the node process may use, read back at the end of the run.
    assert (row['feeder_cpus'], row['node_cpus']) == (cpus[:1], cpus[1:])
    assert row['sent'] == 500 and row['dropped'] < 500   # the margins came back


def test_the_traffic_baseline_answers_every_joint_state_by_its_stamp():
    # The node with the nodes' traffic and none of their work: matched by the stamp it echoes.
    completed = subprocess.run([str(BIN / 'balance-monitor'), 'latency', '--layouts',
                                'traffic_only', '--duration', '1', '--json'],
                               capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    row, = json.loads(completed.stdout)
    assert (row['layout'], row['sent'], row['dropped']) == ('traffic_only', 500, 0)
    assert 0.0 < row['p50_ms'] <= row['p99_ms'] <= row['max_ms']
    assert row['cpu_percent_of_one_core'] > 0.0


def test_handler_times_say_what_each_node_spends_on_each_input():
    completed = subprocess.run([str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor',
                                '--duration', '2.5', '--handler-times', '--json'],
                               capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    row, = json.loads(completed.stdout)
    wrenches = {'left_ankle_ft', 'right_ankle_ft', 'left_wrist_ft', 'right_wrist_ft'}
    # In the pipeline's order, each node's topics by name.
    assert [(name, list(times)) for name, times in row['handler_cpu_us'].items()] == [
        ('contact_estimator', ['base_pose', 'joint_states', *sorted(wrenches)]),
        ('chebyshev_solver', ['com', 'contacts']),
        ('balance_region', ['chebyshev/com_radius', 'com', 'com_target', 'contacts'])]
    assert all(0.0 < value < 1e5 for times in row['handler_cpu_us'].values()
               for value in times.values())
    # The contacts' handler, with the solve (every fifth: the bundled file's 100 Hz), is the
    # largest of the solver's, by far.
    solver = row['handler_cpu_us']['chebyshev_solver']
    assert solver['contacts'] > 3.0 * solver['com']
    table = format_latency([row]).splitlines()
    assert Path(row['config']).read_text() == TALOS_CONFIG.read_text()
    assert table[0] == (f'{row["config"]}, fed at 500 Hz: outputs at every joint state '
                        '(max_rate), solves at most at 100 Hz (max_solve_rate)')
    assert table[3] == ("monitor: CPU in each input's handler, µs a message (median of the "
                        'reports while feeding)')
    solver_line = next(line for line in table if line.startswith('  chebyshev_solver: '))
    assert solver_line == (f'  chebyshev_solver: com {solver["com"]:.1f}, contacts '
                           f'{solver["contacts"]:.1f} (sum {sum(solver.values()):.1f})')


def test_the_latency_table_says_what_the_file_makes_of_the_input_rate():
    row = {'layout': 'monitor', 'rate_hz': 500.0, 'config': 'fast.yaml', 'max_rate_hz': 250.0,
           'max_solve_rate_hz': 0.0, 'node_cpus': None, 'stalls': 0, 'p50_ms': 1.0,
           'p99_ms': 2.0, 'max_ms': 3.0, 'sent': 10, 'dropped': 0,
           'cpu_percent_of_one_core': 30.0}
    # A rate at or above the input's holds nothing back. The layouts of one run share a line.
    table = format_latency([row, {**row, 'layout': 'three_processes'},
                            {**row, 'max_rate_hz': 0.0, 'max_solve_rate_hz': 500.0}])
    assert table.splitlines()[:2] == [
        'fast.yaml, fed at 500 Hz: outputs at most at 250 Hz (max_rate), solves at every frame '
        '(max_solve_rate)',
        'fast.yaml, fed at 500 Hz: outputs at every joint state (max_rate), solves at every '
        'frame (max_solve_rate)']
    assert table.splitlines()[2].startswith('layout ') and len(table.splitlines()) == 6


def test_the_traffic_baseline_says_what_it_lacks(tmp_path):
    command = [sys.executable, '-m', 'balance_monitor.tools.traffic_baseline']
    alone = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert (alone.returncode, alone.stderr) == (
        2, 'usage: python -m balance_monitor.tools.traffic_baseline CONFIG [--ros-args ...]\n')
    missing = subprocess.run(command + [str(tmp_path / 'none.yaml')], capture_output=True,
                             text=True, timeout=60)
    assert (missing.returncode, missing.stderr) == (
        2, f'traffic_baseline: cannot start: {tmp_path}/none.yaml: cannot read the parameter '
           'file: No such file or directory\n')


def test_nodes_stopped_longer_than_a_shallow_queue_lasts_lose_joint_states_with_it_only(
        tmp_path):
    # Stopped for 30 ms twice (15 joint states each at 500 Hz), as a busy machine stops them:
    # the default 200-deep queues keep every input, 1-deep ones only each topic's newest.
    shallow = tmp_path / 'shallow.yaml'
    shallow.write_text(TALOS_CONFIG.read_text().replace('input_queue_depth: 200 ',
                                                        'input_queue_depth: 1 ', 1))
    dropped = {}
    for config in (TALOS_CONFIG, shallow):
        completed = subprocess.run(
            [str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor', '--duration',
             '2.2', '--stall-ms', '30', '--config', str(config), '--json'],
            capture_output=True, text=True, timeout=120)
        assert completed.returncode == 0, completed.stderr
        row, = json.loads(completed.stdout)
        assert (row['sent'], row['stalls'], row['stall_ms']) == (1100, 2, 30.0)
        dropped[config.name] = row['dropped']
    assert dropped['talos.yaml'] == 0
    assert dropped['shallow.yaml'] >= 20


def test_a_stop_of_a_second_or_more_is_refused(capsys):
    assert main(['latency', '--layouts', 'monitor', '--stall-ms', '1000']) == 2
    assert capsys.readouterr().err == (
        'balance-monitor latency: --stall-ms: the nodes are stopped once a second, so a stop '
        'must be shorter than 1000 ms, got 1000\n')


def test_a_node_that_cannot_start_ends_the_latency_benchmark_at_once(tmp_path):
    # It waited 30 s for answers from a node that had exited, then raised a traceback. The
    # solver's parameters are checked by the node alone (the benchmark reads the estimator's).
    config = tmp_path / 'bad.yaml'
    config.write_text(TALOS_CONFIG.read_text()
                      + 'chebyshev_solver:\n  ros__parameters:\n    radius_tolerance: 0.5\n')
    # Sooner than the 30 s it used to wait: a timeout fails the test.
    completed = subprocess.run([str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor',
                                '--config', str(config)], capture_output=True, text=True,
                               timeout=25)
    assert completed.returncode == 2
    assert completed.stderr.splitlines()[-2:] == [
        'monitor: cannot start: Invalid parameter value (0.5) for parameter. Reason: Parameter '
        'radius_tolerance out of range Min: 0.0, Max: 0.000999, value: 0.5: radius_tolerance',
        'balance-monitor latency: monitor (status 2) ended before answering']


def test_an_invalid_estimator_parameter_ends_the_latency_benchmark_first(capsys, tmp_path):
    config = tmp_path / 'bad.yaml'
    config.write_text(TALOS_CONFIG.read_text().replace('force_off_n: 30.0', 'force_off_n: 90.0',
                                                       1))
    assert main(['latency', '--layouts', 'monitor', '--config', str(config)]) == 2
    assert capsys.readouterr().err == (
        "balance-monitor latency: parameter 'contacts.left_foot.force_off_n': 90.0 N must be "
        'below force_on_n (60.0 N)\n')


def test_another_robots_configuration_is_refused_by_the_latency_benchmark_at_once(capsys):
    # The nodes waited 30 s for a model with the G1's frames, which the Talos feeder never sent.
    config = TALOS_CONFIG.parent / 'g1.yaml'
    assert main(['latency', '--layouts', 'monitor', '--config', str(config)]) == 2
    assert capsys.readouterr().err == (
        f'balance-monitor latency: {config}: the benchmark feeds the Talos, and this is not a '
        'Talos configuration (contact frames not in the model: left_foot: left_ankle_roll_link, '
        'right_foot: right_ankle_roll_link)\n')


@pytest.mark.parametrize('base_pose_type, message_type', [('pose_stamped', PoseStamped),
                                                          ('odometry', Odometry)])
def test_the_latency_benchmark_feeds_the_base_pose_type_the_file_says(base_pose_type,
                                                                      message_type):
    # It always fed a PoseStamped, which an estimator set for an Odometry never receives (it
    # then warns "no base_pose yet" and puts the base at the origin).
    context = Context()
    rclpy.init(context=context)
    try:
        feeder = _Feeder(context, list(RobotModel(talos_urdf()).joint_names), lambda: False,
                         base_pose_type)
        received = []
        feeder.node.create_subscription(message_type, 'base_pose', received.append, 10)
        deadline = time.monotonic() + 10.0
        while not received and time.monotonic() < deadline:
            feeder.publish(0.0)
            feeder.spin(0.05)
        assert received, f'no {message_type.__name__} on base_pose'
        feeder.node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_an_invalid_base_pose_type_ends_the_latency_benchmark_before_any_node(tmp_path):
    config = tmp_path / 'bad.yaml'
    config.write_text(TALOS_CONFIG.read_text().replace(
        'ros__parameters:\n', 'ros__parameters:\n    base_pose_type: tf\n', 1))
    completed = subprocess.run([str(BIN / 'balance-monitor'), 'latency', '--layouts', 'monitor',
                                '--config', str(config)], capture_output=True, text=True,
                               timeout=60)
    assert (completed.returncode, completed.stdout) == (2, '')
    assert completed.stderr == ("balance-monitor latency: parameter 'base_pose_type': expected "
                                "'pose_stamped' or 'odometry', got 'tf'\n")
