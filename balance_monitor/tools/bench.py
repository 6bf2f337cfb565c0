# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Benchmarks: p50 and p99 of the Chebyshev hot path and of the polygon, per solver and size.

The Chebyshev figure is the nodes' hot path: the contact set keeps its shape while its poses
move a little every frame (a few millimetres and milliradians), so the solver is updated in
place and warm-started. The polygon figure computes the region at 1 mm from scratch of data
(the solver stays set up, as in the region node when the contact set changes).
"""

import contextlib
import os
import time

from balance_monitor.core.chebyshev import ChebyshevSolver
from balance_monitor.core.contact import Contact
from balance_monitor.core.polygon import PolygonComputer
import numpy as np

MASS_KG = 90.0
GRAVITY_MPS2 = 9.81
MIN_SECONDS = 1.0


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


def run_benchmarks(solvers, contact_counts, runs: int, seed: int = 0,
                   min_seconds: float = MIN_SECONDS) -> list:
    """
    Time both computations; return one row per (computation, solver, size).

    :param solvers: backend names.
    :param contact_counts: numbers of surface contacts.
    :param runs: least number of runs per row (``runs`` jittered frames, cycled).
    :param seed: jitter seed.
    :param min_seconds: least total time measured per row [s].
    """
    with _one_cpu():
        return _timed_rows(solvers, contact_counts, runs, seed, min_seconds)


def _timed_rows(solvers, contact_counts, runs: int, seed: int, min_seconds: float) -> list:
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
            computer = PolygonComputer(solver, precision_m=1e-3)
            rows.append(_row('polygon_1mm', solver, count, _samples(
                lambda contacts: computer.compute(contacts, MASS_KG, GRAVITY_MPS2),
                frames, runs, min_seconds)))
    return rows


def _row(name: str, solver: str, count: int, samples: list) -> dict:
    p50, p99 = _percentiles(samples)
    return {'name': name, 'solver': solver, 'contacts': count, 'runs': len(samples),
            'p50_us': round(p50, 1), 'p99_us': round(p99, 1)}


def format_table(rows: list) -> str:
    """Return the rows as an aligned text table."""
    lines = [f'{"name":<12} {"solver":<6} {"contacts":>8} {"runs":>6} {"p50 [us]":>10}'
             f' {"p99 [us]":>10}']
    for row in rows:
        lines.append(f'{row["name"]:<12} {row["solver"]:<6} {row["contacts"]:>8}'
                     f' {row["runs"]:>6} {row["p50_us"]:>10.1f} {row["p99_us"]:>10.1f}')
    return '\n'.join(lines)
