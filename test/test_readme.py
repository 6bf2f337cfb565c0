# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The README and docs/: examples print what they show, tables follow the code, links resolve."""

import argparse
from pathlib import Path
import re

from balance_monitor.cli.main import build_parser, main
from balance_monitor.params import parameter_docs
from balance_monitor.params.specs import CONTACT_PARAMETERS, NODE_PARAMETERS
from balance_monitor.params.topic_names import INPUT_TOPICS, OUTPUT_TOPICS
from balance_monitor.pipeline.routes import in_process_topics
from balance_monitor.robot.robots import robots_directory, TALOS_URDF
import pytest

REPOSITORY = Path(__file__).resolve().parents[1]
README = REPOSITORY / 'README.md'
DOCS = REPOSITORY / 'docs'
PARAMETERS = DOCS / 'parameters.md'
README_MAX_LINES = 300


def section(path: Path, title: str) -> str:
    """Return a Markdown section's text, from its '## ' heading to the next one."""
    text = path.read_text(encoding='utf-8')
    start = text.index(f'\n## {title}\n')
    end = text.find('\n## ', start + 1)
    return text[start:end if end >= 0 else len(text)]


def examples(text: str) -> list:
    """Return the (code, printed) pairs of a text: each python block and the text block after."""
    return re.findall(r'```python\n(.*?)```\s*\n[^`]*?```text\n(.*?)```', text, re.DOTALL)


def run_example(code: str, shown: str, capsys, where: Path) -> None:
    exec(compile(code, str(where), 'exec'), {})
    assert capsys.readouterr().out == shown


def test_the_readme_python_example_prints_what_it_shows(capsys, monkeypatch):
    pairs = examples(section(README, 'Python API'))
    assert len(pairs) == 1
    code, shown = pairs[0]
    assert code.startswith('from balance_monitor import ')   # the package's own exports
    monkeypatch.chdir(REPOSITORY)
    run_example(code, shown, capsys, README)


def python_api_examples() -> list:
    return examples((DOCS / 'python-api.md').read_text(encoding='utf-8'))


@pytest.mark.parametrize('index', range(len(python_api_examples())))
def test_the_python_api_page_examples_print_what_they_show(capsys, monkeypatch, index):
    monkeypatch.chdir(REPOSITORY)   # scenario files are named from the repository's root
    code, shown = python_api_examples()[index]
    run_example(code, shown, capsys, DOCS / 'python-api.md')


def test_the_python_api_page_has_examples():
    assert len(python_api_examples()) >= 2


def test_the_check_config_example_prints_what_it_shows(capsys):
    text = section(DOCS / 'cli.md', '`balance-monitor check-config`')
    lines = re.search(r'```text\n\$ (balance-monitor check-config .*?)```', text,
                      re.DOTALL).group(1).splitlines()
    end = next(index for index, line in enumerate(lines) if not line.endswith('\\'))
    words = ' '.join(line.rstrip('\\') for line in lines[:end + 1]).split()[1:]
    urdf = str(robots_directory() / TALOS_URDF)
    arguments = [urdf if word.startswith('$ROBOTS/') else
                 str(REPOSITORY / word) if word.startswith('config/') else word
                 for word in words]
    assert main(arguments) == 0
    printed = capsys.readouterr().out.splitlines()
    # Every line shown is printed, in order ('...' stands for lines left out; times vary).
    kept = [line for line in lines[end + 1:] if line.strip() != '...'
            and not line.strip().startswith('time:')]
    remaining = iter(printed)
    assert len(kept) > 10 and all(line in remaining for line in kept), printed


def test_the_readme_is_short():
    assert len(README.read_text(encoding='utf-8').splitlines()) <= README_MAX_LINES


def test_the_parameter_reference_is_what_the_specs_give():
    assert PARAMETERS.read_text(encoding='utf-8') == parameter_docs.render(), \
        'docs/parameters.md is stale: run make docs'


def test_the_parameter_reference_check_fails_for_a_stale_file(tmp_path, capsys):
    current = tmp_path / 'parameters.md'
    assert parameter_docs.main([str(current)]) == 0
    assert parameter_docs.main(['--check', str(current)]) == 0
    current.write_text(current.read_text().replace('| 0.5 |', '| 0.25 |', 1))
    assert parameter_docs.main(['--check', str(current)]) == 1
    assert 'stale' in capsys.readouterr().err
    assert parameter_docs.main(['--check', str(tmp_path / 'missing.md')]) == 1


def test_every_parameter_of_the_specs_has_its_row_in_each_of_its_nodes_tables():
    text = PARAMETERS.read_text(encoding='utf-8')
    tables = dict(re.findall(r'^##+ (.+?)\n(.*?)(?=^##+ |\Z)', text, re.DOTALL | re.MULTILINE))
    expected = {f'`{node}`': specs for node, specs in NODE_PARAMETERS.items()}
    expected['Per contact (`contact_estimator`)'] = CONTACT_PARAMETERS
    assert set(expected) <= set(tables)
    for title, specs in expected.items():
        names = re.findall(r'^\| `([^`]+)` \|', tables[title], re.MULTILINE)
        assert names == [spec.name.replace('{name}', '<name>') for spec in specs], title
        for spec in specs:   # the default as a parameter file would write it
            row = next(line for line in tables[title].splitlines()
                       if line.startswith(f"| `{spec.name.replace('{name}', '<name>')}` |"))
            cells = [cell.strip() for cell in row.strip('|').split(' | ')]
            assert cells[1] == spec.kind
            if spec.kind == 'double':
                assert float(cells[2]) == spec.default and ('.' in cells[2] or 'e' in cells[2])


def test_the_readme_key_parameters_are_parameters():
    names = {parameter_docs.table_name(spec) for specs in NODE_PARAMETERS.values()
             for spec in specs} | {parameter_docs.table_name(spec) for spec in CONTACT_PARAMETERS}
    rows = re.findall(r'^\| (`[^|]+) \|', section(README, 'Key parameters'), re.MULTILINE)
    shown = [name for row in rows for name in re.findall(r'`([^`]+)`', row)]
    assert len(shown) >= 8
    # A short name after the first of a row ('half_width') stands for the same contact's.
    unknown = [name for name in shown if name not in names
               and f'contacts.<name>.{name}' not in names]
    assert not unknown


def test_the_topic_tables_list_every_topic_of_the_nodes():
    readme = re.findall(r'^\| `([^`]+)` \|', section(README, 'Topics'), re.MULTILINE)
    interface = section(DOCS / 'ros-interface.md', 'Topics')
    expected = INPUT_TOPICS + OUTPUT_TOPICS + ('/diagnostics',)
    assert sorted(readme) == sorted(expected)
    missing = [topic for topic in expected if f'`{topic}`' not in interface]
    assert not missing


def test_the_readme_marks_the_topics_monitor_hands_on_in_process():
    rows = re.findall(r'^\| `([^`]+)` \|(.*)$', section(README, 'Topics'), re.MULTILINE)
    marked = sorted(topic for topic, rest in rows if '¹' in rest)
    assert marked == sorted(in_process_topics())
    running = section(README, 'Running the nodes')
    assert all(f'`{topic}`' in running for topic in in_process_topics())


def test_the_readme_install_names_rosdep_and_every_keyless_dependency_with_its_floor():
    running = section(README, 'Running the nodes')
    assert 'rosdep install --from-paths src --ignore-src -y' in running
    package = (REPOSITORY / 'package.xml').read_text(encoding='utf-8')
    keyless = re.search(r'KEYLESS[^:]*:\s*([^>]*?)\s*-->', package, re.DOTALL).group(1).split()
    setup = (REPOSITORY / 'setup.py').read_text(encoding='utf-8')
    assert len(keyless) >= 4
    for name in keyless:
        floor = re.search(rf"'({re.escape(name)}>=[^']+)'", setup).group(1)
        assert f"'{floor}'" in running, floor


def sub_commands() -> list:
    parser = build_parser()
    action = next(action for action in parser._actions
                  if isinstance(action, argparse._SubParsersAction))
    return sorted(action.choices)


def test_every_cli_sub_command_is_in_the_readme_command_table():
    text = section(README, 'Command line')
    listed = re.findall(r'^\| `balance-monitor ([a-z-]+)[ `]', text, re.MULTILINE)
    assert len(sub_commands()) >= 8
    missing = sorted(set(sub_commands()) - set(listed))
    assert not missing, f'not in the README command table: {missing}'
    assert len(listed) == len(set(listed))


def test_every_option_in_the_readme_command_table_is_the_command_s():
    parser = build_parser()
    action = next(action for action in parser._actions
                  if isinstance(action, argparse._SubParsersAction))
    rows = re.findall(r'^\| `balance-monitor ([a-z-]+) ([^`]*)`', section(README, 'Command line'),
                      re.MULTILINE)
    assert rows
    for command, usage in rows:
        options = {option for sub_action in action.choices[command]._actions
                   for option in sub_action.option_strings}
        shown = re.findall(r'(?<![\w-])(--?[a-z][a-z-]*)', usage)
        unknown = [option for option in shown if option not in options]
        assert not unknown, (command, unknown)


def test_the_simulation_page_lists_every_bundled_scene():
    scenes = sorted(path.name for path in (REPOSITORY / 'config' / 'sim').glob('*.yaml')
                    if 'monitor_config' in path.read_text(encoding='utf-8'))
    table = section(DOCS / 'simulation.md', 'Scenes (`config/sim/`)')
    listed = re.findall(r'^\| `([a-z_]+\.yaml)` \|', table, re.MULTILINE)
    assert len(scenes) >= 4 and sorted(listed) == scenes


def markdown_files() -> list:
    return [README] + sorted(DOCS.glob('*.md'))


@pytest.mark.parametrize('path', markdown_files(), ids=lambda path: path.name)
def test_relative_links_resolve(path):
    text = path.read_text(encoding='utf-8')
    broken = []
    for target in re.findall(r'\]\(([^)\s]+)\)', text):
        if re.match(r'[a-z]+:', target) or target.startswith('#'):
            continue
        file_name, _, anchor = target.partition('#')
        linked = (path.parent / file_name).resolve()
        if not linked.exists():
            broken.append(target)
        elif anchor and linked.suffix == '.md':
            headings = re.findall(r'^#+ (.+)$', linked.read_text(encoding='utf-8'), re.MULTILINE)
            slugs = {re.sub(r'[^\w\- ]', '', heading.lower()).replace(' ', '-')
                     for heading in headings}
            if anchor not in slugs:
                broken.append(target)
    assert not broken


def test_the_readme_picture_is_a_small_png():
    pictures = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', README.read_text(encoding='utf-8'))
    assert pictures
    for picture in pictures:
        data = (REPOSITORY / picture).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) < 200_000
