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
The pytest fixtures of the suite: DDS kept local, a private rclpy context, node harnesses.

Importing this file makes any ROS traffic of the test run stay on this machine, also when
pytest is started directly (an IDE) instead of through ``scripts/test``: missing variables
get the values of ``rectifier_ros.testing.dds`` (those of ``scripts/env.sh``).  Values set
explicitly to something non-local make the session stop before any rclpy test runs.
Helpers the fixtures build on live in ``rectifier_ros.testing`` (harness, node processes)
and ``faults_util.py`` (the closed loop of the multi-process tests).
"""

import itertools
import os
from pathlib import Path
import sys

import pytest
from rectifier_ros.testing import dds

dds.run_environment(os.environ)

ROOT = Path(__file__).resolve().parent.parent
_COUNTER = itertools.count()

#: Test modules that need no ROS graph and assert no wall-clock bound: ``scripts/test`` runs
#: them on every core (``-m parallel_safe -n N``) before the others, which run one at a time
#: on a quiet machine.  test_parallel_safe_modules checks that none of them uses ROS.
PARALLEL_SAFE = frozenset({
    'test_architecture_doc', 'test_batoid_analyses', 'test_batoid_figures',
    'test_batoid_frequency', 'test_batoid_model', 'test_bench_baselines', 'test_cli_dispatch',
    'test_command_stream', 'test_core_fuzz', 'test_core_solver', 'test_cpg', 'test_flake8',
    'test_frames_base_link', 'test_harmonic', 'test_launch_files', 'test_link_chain_bilinear',
    'test_link_chain_body_frame', 'test_link_chain_gaits', 'test_link_chain_model',
    'test_link_chain_posture', 'test_link_chain_turning', 'test_model_families',
    'test_parallel_safe_modules', 'test_pep257', 'test_refine', 'test_regulated_swim',
    'test_scenario_files', 'test_search_validation', 'test_simulate', 'test_stream_frequency',
    'test_streamed_plant', 'test_twist_regulator',
})


def pytest_collection_modifyitems(config, items):
    """Mark the tests of the :data:`PARALLEL_SAFE` modules ``parallel_safe``."""
    for item in items:
        if Path(str(item.fspath)).stem in PARALLEL_SAFE:
            item.add_marker(pytest.mark.parallel_safe)


@pytest.fixture(autouse=True, scope='session')
def dds_stays_local():
    """Stop the session if rclpy tests would run with a non-local DDS configuration."""
    if 'rclpy' in sys.modules:
        problems = dds.problems()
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
    problems = dds.problems()
    if problems:
        pytest.fail('non-local DDS configuration: ' + '; '.join(problems))
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def spin_until():
    """Return :func:`rectifier_ros.testing.harness.spin_until` (bounded spinning)."""
    from rectifier_ros.testing.harness import spin_until as function
    return function


@pytest.fixture
def planner(ros_context):
    """Make gait planner harnesses (``make(**PlannerHarness kwargs)``); close them after."""
    from rectifier_ros.testing.harness import PlannerHarness
    made = []

    def make(**kwargs):
        made.append(PlannerHarness(ros_context, **kwargs))
        return made[-1]

    yield make
    for h in made:
        h.close()


@pytest.fixture
def planner_process():
    """
    Start gait planner processes, each in a namespace of its own; kill what still runs after.

    ``make(*ros_args)`` runs ``python -m rectifier_ros.nodes.gait_planner --ros-args
    -r __ns:=<ns> *ros_args`` from this checkout and returns its ``NodeProcess``.
    """
    from rectifier_ros.testing.processes import ProcessGroup
    group = ProcessGroup(root=ROOT)

    def make(*ros_args):
        namespace = f'/gp_proc_{os.getpid()}_{next(_COUNTER)}'
        return group.start('gait_planner', namespace=namespace, ros_args=ros_args)

    yield make
    group.kill_all()


@pytest.fixture
def loop_factory():
    """Yield ``make(params_file)`` -> ``faults_util.Loop``; every loop made is cleaned up."""
    from faults_util import Loop, SCENARIO
    made = []

    def make(params_file=SCENARIO):
        made.append(Loop(params_file))
        return made[-1]

    try:
        yield make
    finally:
        for item in made:
            item.close()


@pytest.fixture
def loop(loop_factory):
    """Yield a ``faults_util.Loop`` on config/leech.yaml, cleaned up whatever happens."""
    return loop_factory()
