# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""The README's examples run and print what the README shows."""

from pathlib import Path
import re

README = Path(__file__).resolve().parents[1] / 'README.md'


def section(title: str) -> str:
    """Return a README section's text, from its heading to the next one of its level."""
    text = README.read_text()
    start = text.index(f'\n## {title}\n')
    end = text.find('\n## ', start + 1)
    return text[start:end if end >= 0 else len(text)]


def test_the_python_example_prints_what_the_readme_shows(capsys):
    text = section('The core from Python')
    code = re.search(r'```python\n(.*?)```', text, re.DOTALL).group(1)
    shown = re.search(r'```text\n(.*?)```', text, re.DOTALL).group(1)
    exec(compile(code, str(README), 'exec'), {})
    assert capsys.readouterr().out == shown
