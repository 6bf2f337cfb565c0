# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
``make scenarios``: analyse every bundled scenario, print a table, write the plots and the JSON.

Usage: ``python -m balance_monitor.tools.scenario_demo --scenarios DIR --out DIR``.
"""

import argparse
import json
from pathlib import Path
import sys

from balance_monitor.core.analysis import analysis_to_dict, analyze
from balance_monitor.core.scenario import ScenarioError
from balance_monitor.params.scenario_file import load_scenario
from balance_monitor.tools.plots import save_top_view


def _cell(value, scale: float = 1.0, digits: int = 1) -> str:
    return '-' if value is None else f'{value * scale:.{digits}f}'


def main(argv=None) -> int:
    """Run the demo; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--scenarios', type=Path, required=True)
    parser.add_argument('--out', type=Path, required=True)
    arguments = parser.parse_args(argv)
    files = sorted(arguments.scenarios.glob('*.yaml'))
    if not files:
        print(f'demo: no scenario files in {arguments.scenarios}', file=sys.stderr)
        return 2
    plots = arguments.out / 'plots'
    plots.mkdir(parents=True, exist_ok=True)
    header = (f'{"scenario":<24} {"status":<10} {"verts":>5} {"area m2":>8} {"r N":>9}'
              f' {"r_com mm":>9} {"bound":<26} {"margin mm":>9} {"cons.":>6} {"cheb ms":>7}'
              f' {"poly ms":>7}')
    print(header)
    print('-' * len(header))
    results = []
    for path in files:
        try:
            scenario = load_scenario(path)
        except ScenarioError as error:
            print(f'demo: {error}', file=sys.stderr)
            return 2
        analysis = analyze(scenario)
        results.append(analysis_to_dict(analysis))
        chebyshev, polygon, margins = analysis.chebyshev, analysis.polygon, analysis.margin
        print(f'{scenario.name:<24} {analysis.status:<10} {len(polygon.vertices_m):>5}'
              f' {polygon.area_m2:>8.4f} {chebyshev.radius_n:>9.3f}'
              f' {chebyshev.r_com_m * 1e3:>9.1f} {chebyshev.com_radius.bound:<26}'
              f' {_cell(margins.distance_m, 1e3):>9} {_cell(margins.conservativeness, 1, 3):>6}'
              f' {chebyshev.solve_time_s * 1e3:>7.3f} {polygon.compute_time_s * 1e3:>7.3f}')
        target = chebyshev.com_target_m if chebyshev.ok else None
        save_top_view(plots / f'{scenario.name}.png', polygon, scenario.contacts, target,
                      chebyshev.r_com_m, title=f'{scenario.name} ({analysis.status})')
    (arguments.out / 'analysis.json').write_text(json.dumps(results, indent=2) + '\n')
    print(f'\nwrote {arguments.out / "analysis.json"} and {len(files)} plots in {plots}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
