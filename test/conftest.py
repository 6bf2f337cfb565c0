# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Fixtures, and the run's own DDS domain.

Every run of the suite takes a DDS domain no other run of it holds (a lock file per domain,
held until the run ends), and talks on localhost only, so parallel runs and other ROS
processes on the machine do not hear each other; each test module then takes a domain of its
own, so that what one module's nodes leave in the graph (a process ending, an endpoint DDS
has not yet forgotten) is not heard by the next. The node processes the tests start inherit
it. ``ROS_DOMAIN_ID`` set by the caller is ignored: a fixed number is what lets a stray
``balance-monitor play`` feed the tests.
"""

import fcntl
import os
from pathlib import Path
import tempfile

from balance_monitor.params.scenario_file import load_scenario
from helpers import SCENARIO_FILES
import pytest

# Fast DDS maps domain d to UDP ports 7400 + 250 d + ...: 232 is the highest that fits. The
# low domains are the ones people use by hand.
_DOMAINS = range(120, 233)
_held = []


def _allocate_domain(required: bool = True) -> int:
    start = os.getpid() % len(_DOMAINS)
    for offset in range(len(_DOMAINS)):
        domain = _DOMAINS[(start + offset) % len(_DOMAINS)]
        lock = open(Path(tempfile.gettempdir()) / f'balance_monitor_test_domain_{domain}.lock',
                    'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        _held.append(lock)
        return domain
    if required:
        raise RuntimeError(f'every DDS domain of {_DOMAINS} is held by another test run')
    return -1


def pytest_configure(config):
    """Give the run its own DDS domain, before any test creates a context."""
    if 'BALANCE_MONITOR_TEST_DOMAIN' not in os.environ:
        os.environ['BALANCE_MONITOR_TEST_DOMAIN'] = str(_allocate_domain())
    os.environ['ROS_DOMAIN_ID'] = os.environ['BALANCE_MONITOR_TEST_DOMAIN']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


@pytest.fixture(autouse=True, scope='module')
def module_domain():
    """Give the module a DDS domain of its own (the run's when every other one is taken)."""
    domain = _allocate_domain(required=False)
    run_domain = os.environ['BALANCE_MONITOR_TEST_DOMAIN']
    os.environ['ROS_DOMAIN_ID'] = run_domain if domain < 0 else str(domain)
    yield int(os.environ['ROS_DOMAIN_ID'])
    os.environ['ROS_DOMAIN_ID'] = run_domain


def pytest_report_header(config):
    """Say which domain the run uses."""
    return f'DDS domain: {os.environ["ROS_DOMAIN_ID"]} (localhost only)'


@pytest.fixture(params=SCENARIO_FILES, ids=[path.stem for path in SCENARIO_FILES])
def scenario(request):
    """Each bundled scenario."""
    return load_scenario(request.param)
