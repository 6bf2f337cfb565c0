# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""``balance-monitor analyze`` and ``bench``: output, plots and every kind of bad input."""

import json
import os
from pathlib import Path
import re
import subprocess
import sys

from balance_monitor.cli.main import main
from helpers import REPOSITORY, SCENARIO_DIR
import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.slow

GOOD = yaml.safe_load((SCENARIO_DIR / 'hand_on_wall.yaml').read_text())


def run_cli(*arguments):
    """Run the installed command in a subprocess (as a user would)."""
    command = Path(sys.executable).parent / 'balance-monitor'
    return subprocess.run([str(command), *map(str, arguments)], capture_output=True, text=True,
                          timeout=120)


def test_json_output_has_the_documented_fields():
    completed = run_cli('analyze', SCENARIO_DIR / 'hand_on_wall.yaml', '--json', '--com',
                        '0.1', '0.0')
    assert completed.returncode == 0, completed.stderr
    result = json.loads(completed.stdout)
    assert set(result) == {'name', 'status', 'polygon', 'chebyshev', 'margin', 'timing_ms'}
    assert result['name'] == 'hand_on_wall' and result['status'] == 'feasible'
    assert set(result['polygon']) == {'vertices', 'area', 'precision'}
    assert {'radius', 'r_cwc', 'r_com', 'r_com_bound', 'com', 'wrenches'} <= \
        set(result['chebyshev'])
    assert set(result['chebyshev']['wrenches']) == {'left_foot', 'right_foot', 'left_hand'}
    assert all(len(w) == 6 for w in result['chebyshev']['wrenches'].values())
    assert result['chebyshev']['com'][2] == 0.9
    assert result['margin']['com'] == [0.1, 0.0]
    assert result['margin']['distance'] > 0.0
    assert set(result['timing_ms']) == {'chebyshev', 'polygon'}


def test_infeasible_json_has_null_polygon_and_exit_status_1():
    scenario = SCENARIO_DIR / 'infeasible_wall_only.yaml'
    completed = run_cli('analyze', scenario, '--json')
    # 1, not 2: the file is good; the set balances nothing, and stderr says so in one line.
    assert completed.returncode == 1
    assert completed.stderr == (f'balance-monitor analyze: {scenario}: infeasible: no CoM '
                                'position is balanced: the region is empty\n')
    result = json.loads(completed.stdout)
    assert result['status'] == 'infeasible' and result['polygon'] is None
    assert result['margin']['distance'] is None


def test_summary_and_plot(tmp_path, capsys):
    plot = tmp_path / 'top.png'
    assert main(['analyze', str(SCENARIO_DIR / 'slope_and_board.yaml'), '--plot', str(plot),
                 '--com', '0.3', '0.1']) == 0
    out = capsys.readouterr().out
    assert 'slope_and_board: feasible' in out and 'r_com' in out
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and plot.stat().st_size > 10000


def _write(tmp_path, document, name='bad.yaml'):
    path = tmp_path / name
    if isinstance(document, bytes):
        path.write_bytes(document)
    else:
        path.write_text(yaml.safe_dump(document) if not isinstance(document, str) else document)
    return path


def _with_contact(**changes):
    document = json.loads(json.dumps(GOOD))
    document['contacts'][2].update(changes)
    return document


def _without(key):
    document = json.loads(json.dumps(GOOD))
    del document['contacts'][2][key]
    return document


@pytest.mark.parametrize('document, words', [
    (_without('friction'), ["'left_hand'", "'friction'", 'missing']),
    (_with_contact(position=[0.0, 1.0]), ["'left_hand'", "'position'", 'expected 3']),
    (_with_contact(orientation=[0, 0, 0, 0]), ["'left_hand'", "'orientation'", 'norm']),
    (_with_contact(orientation=[0, 0, 1, 1]), ["'left_hand'", "'orientation'", 'unit']),
    (_with_contact(friction=-0.1), ["'left_hand'", "'friction'", 'non-negative']),
    (_with_contact(half_width=-0.01), ["'left_hand'", "'half_width'", 'non-negative']),
    (_with_contact(position=[0.0, float('nan'), 1.0]), ["'left_hand'", "'position'", 'NaN']),
    (_with_contact(max_normal_force=0.0), ["'left_hand'", "'max_normal_force'", 'positive']),
    (_with_contact(frcition=0.5), ["'left_hand'", "'frcition'", 'unknown']),
    (_with_contact(position=[2e200, 0.0, 1.0]), ['left_hand is', 'out of range', 'overflow']),
    (_with_contact(friction=1.7e308), ['friction 1.7e+308', 'out of range', 'overflow']),
    (_with_contact(friction='high'), ["'left_hand'", "'friction'", 'number']),
    ({**GOOD, 'masss': 3.0}, ["'masss'", 'unknown']),
    ({k: v for k, v in GOOD.items() if k != 'mass'}, ["'mass'", 'missing']),
    ({**GOOD, 'contacts': []}, ["'contacts'", 'non-empty']),
    ({**GOOD, 'mass': 1e308}, ["field 'mass'", 'm g (1e+308 kg x 9.81 m/s^2) overflows']),
    ('contacts: [unclosed', ['not valid YAML', "expected ',' or ']'", '(line 1, column 20)']),
    ('- just\n- a list\n', ['expected a mapping']),
    (b'name: \xff\xfe\n', ['cannot read the scenario file: not UTF-8 text']),
])
def test_bad_input_exits_2_with_one_line(tmp_path, document, words):
    path = _write(tmp_path, document)
    completed = run_cli('analyze', path)
    assert completed.returncode == 2
    assert completed.stdout == ''
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    assert str(path) in lines[0]
    for word in words:
        assert word in lines[0]
    assert 'Traceback' not in completed.stderr


def test_missing_file_and_bad_arguments_exit_2(tmp_path):
    missing = run_cli('analyze', tmp_path / 'nope.yaml')
    assert missing.returncode == 2 and 'nope.yaml' in missing.stderr
    assert 'cannot read the scenario file: No such file or directory' in missing.stderr
    bad_precision = run_cli('analyze', SCENARIO_DIR / 'single_support.yaml', '--precision', '-1')
    assert bad_precision.returncode == 2 and 'positive' in bad_precision.stderr
    bad_com = run_cli('analyze', SCENARIO_DIR / 'single_support.yaml', '--com', 'nan', '0')
    assert bad_com.returncode == 2 and 'finite' in bad_com.stderr


@pytest.mark.parametrize('seed', ['-1', 'x', '1.5'])
def test_a_recording_seed_that_is_not_one_is_a_usage_error(tmp_path, capsys, seed):
    # numpy's own message said "expected non-negative integer", without the option.
    with pytest.raises(SystemExit) as usage:
        main(['make-recording', str(tmp_path / 'out'), '--seed', seed])
    assert usage.value.code == 2
    assert f'argument --seed: expected an integer >= 0, got {seed}' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_a_reader_that_closes_the_output_ends_the_command_without_a_word():
    # As `balance-monitor analyze ... | head -1`: a BrokenPipeError was bad input, exit 2.
    process = subprocess.Popen([str(Path(sys.executable).parent / 'balance-monitor'), 'analyze',
                                str(SCENARIO_DIR / 'hand_on_wall.yaml')],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    process.stdout.close()   # long before the analysis prints
    assert (process.wait(timeout=60), process.stderr.read()) == (141, '')


def test_bench_prints_rows(capsys):
    cpus = os.sched_getaffinity(0)
    assert main(['bench', '--json', '--runs', '5', '--min-seconds', '0', '--contacts', '2',
                 '--solvers', 'daqp']) == 0
    assert os.sched_getaffinity(0) == cpus   # pinned while timing only
    rows = json.loads(capsys.readouterr().out)
    assert {row['name'] for row in rows} == {'chebyshev', 'polygon_1mm'}
    for row in rows:
        assert set(row) == {'name', 'solver', 'contacts', 'runs', 'p50_us', 'p99_us'}
        assert row['runs'] == 5 and 0.0 < row['p50_us'] <= row['p99_us']


def test_bench_leaves_osqp_out_unless_asked(capsys):
    assert main(['bench', '--json', '--runs', '1', '--min-seconds', '0', '--contacts', '1']) == 0
    assert {row['solver'] for row in json.loads(capsys.readouterr().out)} == {'daqp', 'highs'}


def test_bench_times_fast_figures_for_at_least_min_seconds(monkeypatch):
    from balance_monitor.tools import bench
    ticks = iter(range(10 ** 6))
    # A clock whose every reading is 1 ms after the last: each timed call takes 1 ms.
    monkeypatch.setattr(bench.time, 'perf_counter', lambda: next(ticks) * 1e-3)
    frames, seen = ['a', 'b', 'c'], []
    samples = bench._samples(seen.append, frames, 5, 0.05)
    assert samples == pytest.approx([1e-3] * 50)   # 0.05 s of them, not only 5
    assert seen == frames * 16 + frames[:2]   # cycled
    assert len(bench._samples(seen.append, frames, 5, 0.0)) == 5


def test_bench_rejects_a_negative_min_seconds():
    result = run_cli('bench', '--min-seconds', '-1')
    assert result.returncode == 2 and '--min-seconds' in result.stderr


def test_bench_times_scenario_files_under_their_names(tmp_path, capsys):
    mine = _write(tmp_path, {**GOOD, 'name': 'my_robot'}, 'mine.yaml')
    assert main(['bench', '--json', '--runs', '3', '--min-seconds', '0', '--solvers', 'daqp',
                 'highs', '--precision', '0.002', '--scenario', str(mine), '--scenario',
                 str(SCENARIO_DIR / 'point_contacts.yaml')]) == 0
    rows = json.loads(capsys.readouterr().out)
    # Only the files' contact sets (no --contacts), each solver's three figures.
    assert [(row['scenario'], row['solver'], row['name'], row['contacts']) for row in rows] == [
        (scenario, solver, name, count)
        for scenario, count in (('my_robot', 3), ('point_contacts', 4))
        for solver in ('daqp', 'highs')
        for name in ('chebyshev', 'chebyshev_com', 'polygon_2mm')]
    for row in rows:
        assert set(row) == {'name', 'solver', 'contacts', 'runs', 'p50_us', 'p99_us', 'scenario'}
        assert row['runs'] == 3 and 0.0 < row['p50_us'] <= row['p99_us']
    # The built-in scene too when asked; the table names the scenarios.
    assert main(['bench', '--runs', '1', '--min-seconds', '0', '--solvers', 'daqp',
                 '--contacts', '1', '--scenario', str(mine)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:2] == ['scenario', 'name'] and len(lines) == 1 + 2 + 3
    assert [line.split()[:2] for line in lines[3:]] == [
        ['my_robot', 'chebyshev'], ['my_robot', 'chebyshev_com'], ['my_robot', 'polygon_1mm']]


@pytest.mark.parametrize('document, words', [
    ({k: v for k, v in GOOD.items() if k != 'mass'}, ["'mass'", 'missing']),
    (_with_contact(position=[2e200, 0.0, 1.0]), ['left_hand is', 'out of range', 'overflow']),
    (None, ['cannot read the scenario file: No such file or directory']),
])
def test_bench_of_a_bad_scenario_file_exits_2_with_one_line(tmp_path, document, words):
    path = tmp_path / 'nope.yaml' if document is None else _write(tmp_path, document)
    # The good file first: nothing is timed before every file is read.
    completed = run_cli('bench', '--runs', '1', '--min-seconds', '0', '--solvers', 'daqp',
                        '--scenario', SCENARIO_DIR / 'hand_on_wall.yaml', '--scenario', path)
    assert (completed.returncode, completed.stdout) == (2, '')
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'balance-monitor bench: {path}: '), \
        completed.stderr
    for word in words:
        assert word in lines[0]


def test_bench_moves_each_scenario_contact_by_one_millimetre_a_frame():
    from balance_monitor.params.scenario_file import load_scenario
    from balance_monitor.tools.bench import moving_contacts, STEP_M
    contacts = load_scenario(SCENARIO_DIR / 'point_contacts.yaml').contacts
    frames = moving_contacts(contacts)
    positions = np.array([[contact.position_m for contact in frame] for frame in frames])
    steps = np.linalg.norm(positions - np.roll(positions, 1, axis=0), axis=2)   # cyclic
    np.testing.assert_allclose(steps, STEP_M, rtol=1e-9)
    assert np.all(positions[:, :, 2] == [contact.position_m[2] for contact in contacts])
    # The contacts move apart and together, not as one body.
    gaps = np.linalg.norm(positions[:, 0] - positions[:, 1], axis=1)
    assert gaps.max() - gaps.min() > STEP_M
    assert all([contact.orientation_xyzw for contact in frame] ==
               [contact.orientation_xyzw for contact in contacts] for frame in frames)


def test_version_is_the_package_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(['--version'])
    version = re.search(r'<version>(.*)</version>', (REPOSITORY / 'package.xml').read_text())
    assert exit_info.value.code == 0
    assert capsys.readouterr().out == f'balance-monitor {version.group(1)}\n'
