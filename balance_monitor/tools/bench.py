# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Benchmarks: p50 and p99 of the Chebyshev hot path and of the polygon, per solver and size.

The Chebyshev figure is the nodes' hot path: the contact set keeps its shape while its poses
move a little every frame (a few millimetres and milliradians), so the solver is updated in
place and warm-started. The polygon figure computes the region at the precision (1 mm by
default) from scratch of data (the solver stays set up, as in the region node when the contact
set changes).

On a scenario file's contact set (:func:`run_scenario_benchmarks`) the frames move by
:data:`STEP_M` a call: each contact along its own horizontal circle (``chebyshev`` and the
polygon), or the reference CoM along one around the contacts' centroid, the contacts still
(``chebyshev_com``).
"""

import contextlib
import math
import os
import time
from typing import Sequence

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.contact import centroid_m, Contact
from balance_monitor.core.polygon import DEFAULT_PRECISION_M, PolygonComputer
from balance_monitor.core.scenario import Scenario
import numpy as np

MASS_KG = 90.0
GRAVITY_MPS2 = 9.81
MIN_SECONDS = 1.0
# A scenario's frames: points of a circle, consecutive ones STEP_M apart (a radius of 16 mm).
STEP_M = 1e-3
CIRCLE_STEPS = 100


def _quaternion(axis, angle_rad: float) -> tuple:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (*(np.sin(angle_rad / 2.0) * axis), float(np.cos(angle_rad / 2.0)))


# Feet on flat ground and on a slope, a hand on a wall and one on a tilted board.
_SCENE = (
    ('left_foot', (0.0, 0.1, 0.0), ((1.0, 0.0, 0.0), 0.0), 0.7, 0.1, 0.05, 1500.0),
    ('right_foot', (0.05, -0.12, 0.08), ((0.0, 1.0, 0.0), -0.25), 0.7, 0.1, 0.05, 1500.0),
    ('left_hand', (0.35, 0.45, 1.1), ((1.0, 0.0, 0.0), 1.2), 0.5, 0.04, 0.04, 300.0),
    ('right_hand', (0.55, -0.3, 0.9), ((0.0, 1.0, 0.0), -0.6), 0.6, 0.04, 0.04, 300.0),
)


def scene(count: int, rng: np.random.Generator = None) -> list:
    """
    Return the benchmark scene's first ``count`` surface contacts, poses jittered by ``rng``.

    :param count: 1 to 4.
    :param rng: jitter of a few millimetres and milliradians, or None for the nominal poses.
    """
    contacts = []
    for name, position, (axis, angle), friction, length, width, force in _SCENE[:count]:
        position = np.asarray(position)
        if rng is not None:
            position = position + rng.normal(scale=0.003, size=3)
            angle = angle + rng.normal(scale=0.003)
        contacts.append(Contact(name, tuple(position), _quaternion(axis, angle), friction,
                                length, width, force))
    return contacts


def _percentiles(samples_s: list) -> tuple:
    micros = np.asarray(samples_s) * 1e6
    return float(np.percentile(micros, 50)), float(np.percentile(micros, 99))


def _samples(run, frames: list, runs: int, min_seconds: float) -> list:
    """
    Time ``run(frame)`` cycling through the frames, ``runs`` times and for ``min_seconds``.

    1000 Chebyshev solves take 0.1 s: a figure over so short a spell moved by 2x when the VM
    stalled during it, so fast computations are timed for longer.
    """
    samples, total = [], 0.0
    while len(samples) < runs or total < min_seconds:
        frame = frames[len(samples) % len(frames)]
        start = time.perf_counter()
        run(frame)
        elapsed = time.perf_counter() - start
        samples.append(elapsed)
        total += elapsed
    return samples


@contextlib.contextmanager
def _one_cpu():
    """
    Keep this process on one CPU while timing, then give it back its CPUs.

    Unpinned on this 2-vCPU VM, the process moved between the CPUs and the Chebyshev figure
    jumped from ~70 us to ~110 us for seconds at a time; pinned, it stayed within 68-76 us.
    """
    if not hasattr(os, 'sched_setaffinity'):
        yield
        return
    allowed = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {max(allowed)})
    try:
        yield
    finally:
        os.sched_setaffinity(0, allowed)


def polygon_row_name(precision_m: float) -> str:
    """Return the name of the polygon's rows at a precision [m]: ``polygon_1mm`` at 1 mm."""
    return f'polygon_{precision_m * 1e3:g}mm'


def run_benchmarks(solvers, contact_counts, runs: int, seed: int = 0,
                   min_seconds: float = MIN_SECONDS,
                   precision_m: float = DEFAULT_PRECISION_M) -> list:
    """
    Time both computations on the built-in scene; return one row per (computation, solver, size).

    :param solvers: backend names.
    :param contact_counts: numbers of surface contacts.
    :param runs: least number of runs per row (``runs`` jittered frames, cycled).
    :param seed: jitter seed.
    :param min_seconds: least total time measured per row [s].
    :param precision_m: the polygon's precision [m].
    """
    with _one_cpu():
        return _timed_rows(solvers, contact_counts, runs, seed, min_seconds, precision_m)


def run_scenario_benchmarks(scenarios: Sequence[Scenario], solvers, runs: int,
                            min_seconds: float = MIN_SECONDS,
                            precision_m: float = DEFAULT_PRECISION_M) -> list:
    """
    Time both computations on scenarios' contact sets; return one row per (computation, solver).

    The rows are :func:`run_benchmarks`'s, with the scenario's name (``scenario``): ``chebyshev``
    (the contacts moving), ``chebyshev_com`` (the reference CoM moving) and the polygon's (the
    contacts moving), each frame :data:`STEP_M` from the last.

    :param scenarios: the scenarios (their contacts, mass, gravity and CoM height).
    :param solvers: backend names.
    :param runs: least number of runs per row (the :data:`CIRCLE_STEPS` frames, cycled).
    :param min_seconds: least total time measured per row [s].
    :param precision_m: the polygon's precision [m].
    :raises ContactRangeError: a scenario whose equilibrium overflows double precision.
    """
    with _one_cpu():
        return [row for scenario in scenarios
                for row in _scenario_rows(scenario, solvers, runs, min_seconds, precision_m)]


def _timed_rows(solvers, contact_counts, runs: int, seed: int, min_seconds: float,
                precision_m: float) -> list:
    rows = []
    reference_com = np.array([0.1, 0.0, 0.9])
    for count in contact_counts:
        rng = np.random.default_rng(seed)
        frames = [scene(count, rng) for _ in range(runs)]
        for solver in solvers:
            chebyshev = ChebyshevSolver(solver)
            chebyshev.solve(frames[0], MASS_KG, GRAVITY_MPS2, reference_com)
            rows.append(_row('chebyshev', solver, count, _samples(
                lambda contacts: chebyshev.solve(contacts, MASS_KG, GRAVITY_MPS2, reference_com),
                frames, runs, min_seconds)))
            computer = PolygonComputer(solver, precision_m=precision_m)
            rows.append(_row(polygon_row_name(precision_m), solver, count, _samples(
                lambda contacts: computer.compute(contacts, MASS_KG, GRAVITY_MPS2),
                frames, runs, min_seconds)))
    return rows


def _circle() -> np.ndarray:
    """Return :data:`CIRCLE_STEPS` x 2 offsets around a circle, :data:`STEP_M` apart [m]."""
    radius = STEP_M / (2.0 * math.sin(math.pi / CIRCLE_STEPS))
    angles = 2.0 * math.pi * np.arange(CIRCLE_STEPS) / CIRCLE_STEPS
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def moving_contacts(contacts: Sequence[Contact]) -> list:
    """
    Return contact sets each :data:`STEP_M` from the last, cyclically.

    Each contact moves along its own horizontal circle, the contacts at phases evenly spread
    around it, so that their relative positions change too; orientations stay.
    """
    circle = _circle()
    frames = []
    for step in range(CIRCLE_STEPS):
        frame = []
        for index, contact in enumerate(contacts):
            dx, dy = circle[(step + index * CIRCLE_STEPS // len(contacts)) % CIRCLE_STEPS]
            x, y, z = contact.position_m
            frame.append(Contact(contact.name, (x + dx, y + dy, z), contact.orientation_xyzw,
                                 contact.friction, contact.half_length_m, contact.half_width_m,
                                 contact.max_normal_force_n))
        frames.append(frame)
    return frames


def _scenario_rows(scenario: Scenario, solvers, runs: int, min_seconds: float,
                   precision_m: float) -> list:
    contacts, mass, gravity = list(scenario.contacts), scenario.mass_kg, scenario.gravity_mps2
    height = scenario.com_height_m
    centre = centroid_m(contacts)
    references = [np.array([centre[0] + dx, centre[1] + dy, height]) for dx, dy in _circle()]
    frames = moving_contacts(contacts)
    rows = []
    for solver in solvers:
        chebyshev = ChebyshevSolver(solver)
        chebyshev.solve(frames[0], mass, gravity, references[0], height)
        rows.append(_row('chebyshev', solver, len(contacts), _samples(
            lambda moved: chebyshev.solve(moved, mass, gravity, references[0], height),
            frames, runs, min_seconds), scenario.name))
        chebyshev.solve(contacts, mass, gravity, references[0], height)
        rows.append(_row('chebyshev_com', solver, len(contacts), _samples(
            lambda reference: chebyshev.solve(contacts, mass, gravity, reference, height),
            references, runs, min_seconds), scenario.name))
        computer = PolygonComputer(solver, precision_m=precision_m)
        rows.append(_row(polygon_row_name(precision_m), solver, len(contacts), _samples(
            lambda moved: computer.compute(moved, mass, gravity), frames, runs, min_seconds),
            scenario.name))
    return rows


def _row(name: str, solver: str, count: int, samples: list, scenario: str = None) -> dict:
    p50, p99 = _percentiles(samples)
    row = {'name': name, 'solver': solver, 'contacts': count, 'runs': len(samples),
           'p50_us': round(p50, 1), 'p99_us': round(p99, 1)}
    if scenario is not None:
        row['scenario'] = scenario
    return row


def format_table(rows: list) -> str:
    """Return the rows as an aligned text table (a scenario column when a row has one)."""
    width = max([12] + [len(row['name']) for row in rows])
    scenarios = [row.get('scenario', '') for row in rows]
    scenario_width = max([len('scenario')] + [len(name) for name in scenarios])
    lead = f'{"scenario":<{scenario_width}} ' if any(scenarios) else ''
    lines = [f'{lead}{"name":<{width}} {"solver":<6} {"contacts":>8} {"runs":>6}'
             f' {"p50 [us]":>10} {"p99 [us]":>10}']
    for row, scenario in zip(rows, scenarios):
        lead = f'{scenario:<{scenario_width}} ' if any(scenarios) else ''
        lines.append(f'{lead}{row["name"]:<{width}} {row["solver"]:<6} {row["contacts"]:>8}'
                     f' {row["runs"]:>6} {row["p50_us"]:>10.1f} {row["p99_us"]:>10.1f}')
    return '\n'.join(lines)
