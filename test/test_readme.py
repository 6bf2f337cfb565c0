# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The README's examples (the core from Python, check-config) print what the README shows."""

from pathlib import Path
import re

from balance_monitor.cli.main import main
from balance_monitor.robot.robots import robots_directory, TALOS_URDF
import pytest

README = Path(__file__).resolve().parents[1] / 'README.md'


def section(title: str) -> str:
    """Return a README section's text, from its heading to the next one of its level."""
    text = README.read_text()
    start = text.index(f'\n## {title}\n')
    end = text.find('\n## ', start + 1)
    return text[start:end if end >= 0 else len(text)]


@pytest.mark.parametrize('example', [0, 1])   # contacts by hand; a robot model's
def test_the_python_examples_print_what_the_readme_shows(capsys, example):
    text = section('The core from Python')
    codes = re.findall(r'```python\n(.*?)```', text, re.DOTALL)
    shown = re.findall(r'```text\n(.*?)```', text, re.DOTALL)
    assert len(codes) == len(shown) == 2
    exec(compile(codes[example], str(README), 'exec'), {})
    assert capsys.readouterr().out == shown[example]


def test_the_check_config_example_prints_what_the_readme_shows(capsys):
    text = section('`balance-monitor check-config`: a parameter file on your robot, '
                   'before it runs')
    lines = re.search(r'```\n\$ (balance-monitor check-config .*?)```', text,
                      re.DOTALL).group(1).splitlines()
    end = next(index for index, line in enumerate(lines) if not line.endswith('\\'))
    words = ' '.join(line.rstrip('\\') for line in lines[:end + 1]).split()[1:]
    urdf = str(robots_directory() / TALOS_URDF)
    arguments = [urdf if word.startswith('$ROBOTS/') else
                 str(README.parent / word) if word.startswith('config/') else word
                 for word in words]
    assert main(arguments) == 0
    printed = capsys.readouterr().out.splitlines()
    # Every line shown is printed, in order ('...' stands for lines left out; times vary).
    kept = [line for line in lines[end + 1:] if line.strip() != '...'
            and not line.strip().startswith('time:')]
    remaining = iter(printed)
    assert len(kept) > 10 and all(line in remaining for line in kept), printed
