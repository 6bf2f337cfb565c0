# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The parameter reference, ``docs/parameters.md``, rendered from the parameter specs.

``python -m balance_monitor.params.parameter_docs [FILE]`` writes it (``make docs``; default:
the source tree's ``docs/parameters.md``); ``--check`` writes nothing and exits 1 when the file
differs from what the specs give.
"""

import argparse
from pathlib import Path
import sys
from typing import Optional, Sequence

from balance_monitor.params.specs import CONTACT_PARAMETERS, NODE_PARAMETERS, ParameterSpec

DEFAULT_OUTPUT = Path(__file__).resolve().parents[2] / 'docs' / 'parameters.md'

HEADER = """\
<!-- Generated from balance_monitor/params/specs.py by `make docs`; do not edit. -->
# Parameters

Every parameter of the three nodes, as they declare it (`ros2 param describe` shows the same
type, unit and range). `monitor` runs the three nodes and declares each one's parameters under
that node's name.

* A parameter file gives each node its section: `/**:`, the node's name with its namespace
  (`/robot1/contact_estimator:`) or wildcards (`/**/contact_estimator:`; a bare
  `contact_estimator:` is the root namespace's only), then `ros__parameters:`.
* A double needs its decimal point or an exponent (`mass: 90.0`, `precision: 1e-3`): ROS 2
  reads `90` as an integer and converts no type, and the node then exits with status 2.
* A parameter the node does not declare is ignored by rclpy without a word; the nodes log a
  warning for each one a `--params-file` or a `-p` override sets, with the closest name.
  `balance-monitor check-config FILE.yaml` reports the same before the robot runs.
* `world_frame`, `mass` and `gravity` are declared by several nodes: give them once, under
  `/**:`, so that the nodes agree.
* An update at run time is checked as a start-up value is; an invalid one is rejected with its
  reason and changes nothing. Read-only parameters are set at start-up only.
"""

# Lines under a node's table.
NOTES = {
    'chebyshev_solver': 'The bundled configurations (`config/talos.yaml`, `g1.yaml`, '
                        '`go2.yaml`) set `max_solve_rate: 100.0`.\n',
}

CONTACT_HEADER = """\
### Per contact (`contact_estimator`)

For each name in `contacts.names`, `<name>` standing for it:
"""


def _number(value) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)


def _default(spec: ParameterSpec) -> str:
    value = spec.default
    if spec.kind == 'string':
        return f'`{value}`' if value else "''"
    if spec.kind == 'double_array':
        return '[' + ', '.join(repr(float(item)) for item in value) + ']'
    if spec.kind == 'string_array':
        return '[' + ', '.join(f'`{item}`' for item in value) + ']'
    if spec.kind == 'bool':
        return 'true' if value else 'false'
    if spec.kind == 'double':
        return repr(float(value))   # with its decimal point, as a parameter file needs it
    return str(value)


def _range(spec: ParameterSpec) -> str:
    if spec.minimum is None and spec.maximum is None:
        return ''
    low = '' if spec.minimum is None else _number(spec.minimum)
    high = '' if spec.maximum is None else _number(spec.maximum)
    return f'[{low}, {high}]'


def _cell(text: str) -> str:
    # Markdown would take <topic> for an HTML tag and hide it.
    return (text.replace('|', '\\|').replace('<', '&lt;').replace('>', '&gt;')
            .replace('\n', ' '))


def table_name(spec: ParameterSpec) -> str:
    """Return a parameter's name as the table shows it (``contacts.<name>.friction``)."""
    return spec.name.replace('{name}', '<name>')


def _table(specs: Sequence[ParameterSpec]) -> str:
    rows = ['| parameter | type | default | unit | range | read-only | description |',
            '|---|---|---|---|---|---|---|']
    for spec in specs:
        rows.append('| ' + ' | '.join((
            f'`{table_name(spec)}`', spec.kind, _cell(_default(spec)), spec.unit,
            _range(spec), 'yes' if spec.read_only else '', _cell(spec.description))) + ' |')
    return '\n'.join(rows) + '\n'


def render() -> str:
    """Return the text of ``docs/parameters.md``."""
    parts = [HEADER]
    for node, specs in NODE_PARAMETERS.items():
        parts.append(f'## `{node}`\n\n{_table(specs)}')
        if node in NOTES:
            parts.append(NOTES[node])
        if node == 'contact_estimator':
            parts.append(f'{CONTACT_HEADER}\n{_table(CONTACT_PARAMETERS)}')
    return '\n'.join(parts)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write the reference, or with ``--check`` say whether it is current; return the status."""
    parser = argparse.ArgumentParser(prog='parameter_docs', description=__doc__.split('\n')[1])
    parser.add_argument('output', nargs='?', default=str(DEFAULT_OUTPUT),
                        help='file to write (default: docs/parameters.md)')
    parser.add_argument('--check', action='store_true',
                        help='write nothing; exit 1 when the file is not what the specs give')
    arguments = parser.parse_args(argv)
    output = Path(arguments.output)
    text = render()
    if arguments.check:
        current = output.read_text(encoding='utf-8') if output.is_file() else None
        if current != text:
            print(f'{output} is stale: run make docs', file=sys.stderr)
            return 1
        return 0
    output.parent.mkdir(parents=True, exist_ok=True)
    output.write_text(text, encoding='utf-8')
    print(f'wrote {output}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
