# Copyright 2026 The rectifier_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Shared pytest fixtures: a private rclpy context, a bounded spin helper, DDS kept local.

Importing this file makes any ROS traffic of the test run stay on this machine, also when
pytest is started directly (an IDE) instead of through ``scripts/test``: missing variables are
set to the values of ``scripts/env.sh``. Values set explicitly to something non-local make
the session stop before any rclpy test runs.
"""

import os
import sys
import time

import pytest

_LOCAL_DDS = {
    'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
    'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
}
for _name, _value in _LOCAL_DDS.items():
    os.environ.setdefault(_name, _value)
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ.setdefault('MPLBACKEND', 'Agg')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')


def dds_environment_problems(environ=os.environ):
    """Return the reasons (empty if none) why DDS traffic could leave this machine."""
    problems = [
        f'{name}={environ.get(name)!r} (must be {value!r})'
        for name, value in _LOCAL_DDS.items() if environ.get(name) != value]
    if environ.get('ROS_STATIC_PEERS'):
        problems.append(f'ROS_STATIC_PEERS={environ["ROS_STATIC_PEERS"]!r} (must be empty)')
    return problems


@pytest.fixture(autouse=True, scope='session')
def dds_stays_local():
    """Stop the session if rclpy tests would run with a non-local DDS configuration."""
    if 'rclpy' in sys.modules:
        problems = dds_environment_problems()
        if problems:
            pytest.exit('refusing to run rclpy tests: ' + '; '.join(problems), returncode=3)


@pytest.fixture
def ros_context():
    """
    Yield a fresh, initialised ``rclpy.context.Context``; shut it down afterwards.

    Pass it on as ``context=`` to nodes and executors (``Node(..., context=ros_context)``,
    ``SingleThreadedExecutor(context=ros_context)``).
    """
    rclpy = pytest.importorskip('rclpy')
    problems = dds_environment_problems()
    if problems:
        pytest.fail('non-local DDS configuration: ' + '; '.join(problems))
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


def spin_until(executor, predicate, timeout, period=0.02):
    """
    Spin ``executor`` until ``predicate()`` is true; give up after ``timeout`` seconds.

    Returns the last value of ``predicate()`` (falsy on timeout), so tests can write
    ``assert spin_until(executor, lambda: received, 5.0)``. Each ``spin_once`` waits at most
    ``period`` seconds, and the loop stops early when the executor's context is shut down.
    """
    deadline = time.monotonic() + timeout
    result = predicate()
    while not result:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or not executor.context.ok():
            break
        executor.spin_once(timeout_sec=min(period, remaining))
        result = predicate()
    return result


@pytest.fixture(name='spin_until')
def spin_until_fixture():
    """Return :func:`spin_until`, for tests that prefer a fixture to an import."""
    return spin_until


@pytest.fixture
def planner_process():
    """Start gait planner processes (``make(*ros_args)``); kill what still runs afterwards."""
    from faults_util import PlannerProcess
    made = []

    def make(*ros_args):
        made.append(PlannerProcess(*ros_args))
        return made[-1]

    yield make
    for p in made:
        p.close()
