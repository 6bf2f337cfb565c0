# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""Helpers shared by the tests: paths, the bundled scenarios, random contact sets."""

from pathlib import Path

from balance_monitor.core import qp_backends
from balance_monitor.core.contact import Contact
from balance_monitor.core.status import Status
import numpy as np

REPOSITORY = Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPOSITORY / 'config' / 'scenarios'
SCENARIO_FILES = sorted(SCENARIO_DIR.glob('*.yaml'))
# (contacts, reference CoM [m]) for 500 kg on three tiny rectangles and a wall, balanced only
# by r* = 5 mN. Found by fuzzing: the pinned DAQP (constraints.txt) cycles on its radius stage
# (exitflag -2).
RADIUS_STAGE_CYCLES_500_KG = (
    [Contact('c0', (9.735787676232112, -19.70964138058308, 0.00786007933708778),
             (0.08113418299879772, 0.09684153395077416, 0.12019474627706757,
              0.9846787215221877), 1.0, 0.0001, 0.05, 100000.0),
     Contact('c1', (10.095699651176838, -19.745173243087017, -0.008130211081218577),
             (-0.1542430882608336, -0.09611108931710685, 0.01484270752036192,
              0.9832351815651761), 0.01, 0.0001, 0.0001, 100000.0),
     Contact('c2', (10.2370766211087, -20.095359425668004, 0.0023016801435611052),
             (0.21709413367115415, 0.17624870282023658, 0.07612988502722286,
              0.9570845168978008), 2.0, 0.0001, 0.0001, 300.0),
     Contact('c3', (9.46231254563835, -20.91630872881579, 1.0),
             (-0.7071067811865475, 0.0, 0.0, 0.7071067811865476), 1.0, 0.0001, 0.0001,
             50.0)],
    (9.91285037814614, -20.067066131941655))


def quaternion(axis, angle_rad):
    """Return the x y z w quaternion of a rotation about an axis."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (*(np.sin(angle_rad / 2.0) * axis), float(np.cos(angle_rad / 2.0)))


def random_contact_set(rng, point_probability=0.4):
    """Return 1-4 random contacts near a humanoid's feet and hands, mixing points and surfaces."""
    contacts = []
    for index in range(int(rng.integers(1, 5))):
        if index < 2 or rng.random() < 0.5:
            position = (rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.1))
            axis, angle = rng.normal(size=3), rng.uniform(0.0, 0.35)
        else:
            position = (rng.uniform(0.2, 0.7), rng.uniform(-0.5, 0.5), rng.uniform(0.6, 1.3))
            axis, angle = rng.normal(size=3), rng.uniform(0.3, 1.6)
        if rng.random() < point_probability:
            half_length = half_width = 0.0
        else:
            half_length, half_width = rng.uniform(0.02, 0.12), rng.uniform(0.02, 0.07)
        contacts.append(Contact(f'c{index}', position, quaternion(axis, angle),
                                rng.uniform(0.3, 1.0), half_length, half_width,
                                float(rng.uniform(200.0, 1500.0))))
    return contacts


def make_daqp_fail(monkeypatch, how):
    """Make every DAQP solve fail: with a failed status, or at its set-up (SetupFailure)."""
    if how == 'status':
        def solve(backend, problem, changed=qp_backends.EVERYTHING):
            return qp_backends.QpSolution(Status.FAILED, np.full(problem.matrix.shape[1], np.nan),
                                          0, 0.0, 'daqp made to fail')
        monkeypatch.setattr(qp_backends.DaqpBackend, 'solve', solve)
    else:
        def setup(backend, problem):
            raise qp_backends.SetupFailure('daqp made to fail')
        monkeypatch.setattr(qp_backends.DaqpBackend, '_setup', setup)


def count_highs(monkeypatch) -> tuple:
    """Count the HiGHS backends made and the HiGHS instances they create, from now on."""
    backends, instances = [], []
    backend_init, silent_highs = qp_backends.HighsBackend.__init__, qp_backends._silent_highs

    def counted_init(backend):
        backends.append(backend)
        backend_init(backend)

    monkeypatch.setattr(qp_backends.HighsBackend, '__init__', counted_init)
    monkeypatch.setattr(qp_backends, '_silent_highs',
                        lambda: instances.append(silent_highs()) or instances[-1])
    return backends, instances
