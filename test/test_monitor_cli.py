# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""monitor's command line: --without, node-name remappings, and every executable's --help."""

from pathlib import Path
import signal
import subprocess
import sys
import time

from balance_monitor.nodes.monitor import NODE_CLASSES, node_renames
import pytest
from ros_harness import Harness, TALOS_CONFIG, talos_parameters
from test_nodes import stand

BIN = Path(sys.executable).parent
EXECUTABLES = ('monitor', 'contact_estimator', 'chebyshev_solver', 'balance_region')
STAGES = ('contact_estimator', 'chebyshev_solver', 'balance_region')


def start(*arguments: str) -> subprocess.Popen:
    """Start an executable with talos.yaml and more ROS arguments."""
    command, *options = arguments
    ros_index = options.index('--ros-args') if '--ros-args' in options else len(options)
    own, ros = options[:ros_index], options[ros_index + 1:]
    return subprocess.Popen([str(BIN / command), *own, '--ros-args', '--params-file',
                             str(TALOS_CONFIG), *ros], stderr=subprocess.PIPE, text=True)


def stop(process: subprocess.Popen) -> None:
    """End a process with Ctrl-C; it must exit 0."""
    process.send_signal(signal.SIGINT)
    try:
        code = process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    assert code == 0, process.stderr.read()


def node_names(live: Harness) -> set:
    """Return the names of the nodes in the graph but the harness's."""
    return {name for name in live.node.get_node_names() if name != 'test_harness'}


def test_a_global_node_name_is_a_prefix_and_a_nodes_own_rule_wins():
    assert node_renames(['--ros-args', '-p', 'a:=1', '-r', '__node:=left']) == {
        stage: f'left_{stage}' for stage in STAGES}
    assert node_renames(['--ros-args', '-r', 'balance_region:__node:=region', '--remap',
                         '__name:=left', '-r', '__node:=right']) == {
        'contact_estimator': 'left_contact_estimator',
        'chebyshev_solver': 'left_chebyshev_solver', 'balance_region': 'region'}
    # rcl applies per-node rules itself; outside --ros-args nothing is a rule.
    assert node_renames(['--ros-args', '-r', 'contact_estimator:__node:=estimator']) == {}
    assert node_renames(['-r', '__node:=left', '--ros-args', '--', '-r', '__node:=x']) == {}


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('rules, expected', [
    (['-r', '__node:=left'],
     {'left_contact_estimator', 'left_chebyshev_solver', 'left_balance_region'}),
    (['-r', 'contact_estimator:__node:=estimator', '-r', 'balance_region:__node:=region'],
     {'estimator', 'chebyshev_solver', 'region'}),
])
def test_monitor_gives_each_of_its_nodes_a_name_of_its_own(rules, expected):
    # A global -r __node:=left named all three nodes left.
    process = start('monitor', '--ros-args', *rules)
    live = Harness([])
    try:
        assert live.spin_until(lambda: node_names(live) >= expected, timeout_s=30.0), \
            node_names(live)
        # Each reports under its name on /diagnostics, and no node has another's.
        assert live.spin_until(lambda: {status.name for array in live.received['/diagnostics']
                                        for status in array.status} >= expected,
                               timeout_s=30.0)
        names = live.node.get_node_names()   # (a node of an earlier test may linger too)
        assert 'left' not in names and all(names.count(name) == 1 for name in expected), names
    finally:
        live.close()
        stop(process)


@pytest.mark.ros
@pytest.mark.slow
def test_monitor_without_its_estimator_hears_one_of_another_process():
    # A contact estimator of one's own (here the package's, in this process): monitor's
    # solver and region subscribe over DDS to its contacts and com.
    process = start('monitor', '--without', 'contact_estimator')
    live = Harness([lambda context: NODE_CLASSES[0](context=context,
                                                    parameter_overrides=talos_parameters())])
    try:
        def subscribers(topic: str) -> set:
            return {info.node_name for info in live.node.get_subscriptions_info_by_topic(topic)}
        assert live.spin_until(lambda: {'chebyshev_solver', 'balance_region'} <= (
            subscribers('/contacts') & subscribers('/com')), timeout_s=30.0)
        assert live.node.get_node_names().count('contact_estimator') == 1   # this one
        live.publish_description()
        assert live.spin_until(lambda: live.nodes[0].stage.estimator is not None)
        stand(live, topic='region/margin')
        assert live.last('region/margin').data == pytest.approx(live.margin_of_last_com_m(),
                                                                abs=1e-6)
    finally:
        live.close()
        stop(process)


@pytest.mark.parametrize('options, says', [
    (['--without', 'contact_estimator', '--without', 'chebyshev_solver', '--without',
      'balance_region'], 'monitor: --without leaves no node to run'),
    (['--without', 'estimator'], "argument --without: invalid choice: 'estimator'"),
])
def test_monitor_refuses_a_without_that_names_no_stage_or_leaves_none(options, says):
    completed = subprocess.run([str(BIN / 'monitor'), *options], capture_output=True,
                               text=True, timeout=60)
    assert completed.returncode == 2
    assert says in completed.stderr


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('executable', EXECUTABLES)
def test_help_prints_the_usage_and_exits_0_without_a_node(executable):
    live = Harness([])
    try:
        before = node_names(live)
        process = subprocess.Popen([str(BIN / executable), '--help', '--ros-args',
                                    '--params-file', str(TALOS_CONFIG)],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        seen = set()
        deadline = time.monotonic() + 60.0
        while process.poll() is None and time.monotonic() < deadline:
            seen |= node_names(live)
            live.spin_for(0.01)
        out, errors = process.communicate(timeout=30)
        seen |= node_names(live)
    finally:
        live.close()
    assert process.returncode == 0, errors
    assert out.startswith(f'usage: {executable} [options] [--ros-args ...]')
    assert '--ros-args' in out and '--params-file' in out
    # Its nodes would have the stages' names (a node of an earlier test may linger too).
    assert (seen - before) & set(STAGES) == set(), seen
