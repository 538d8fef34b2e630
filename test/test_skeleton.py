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

"""The fixtures of conftest.py, the local DDS settings and the environment of scripts/env.sh."""

import os
from pathlib import Path
import re
import subprocess

import pytest
from rectifier_ros.testing.dds import LOCAL_DDS, problems as dds_environment_problems
from rectifier_ros.testing.dds import RUN_DEFAULTS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_env_sh_keeps_dds_local_and_pins_threads():
    # Source scripts/env.sh in a clean shell and read back what it exports.
    script = '. scripts/env.sh && env -0'
    out = subprocess.run(['bash', '-c', script], cwd=ROOT, capture_output=True, check=True,
                         timeout=30, env={'PATH': os.environ['PATH']}).stdout.decode()
    env = dict(item.split('=', 1) for item in out.split('\0') if '=' in item)
    assert dds_environment_problems(env) == []
    # env.sh exports exactly the values of rectifier_ros.testing.dds.
    assert {k: env.get(k) for k in LOCAL_DDS} == LOCAL_DDS
    assert {k: env.get(k) for k in RUN_DEFAULTS} == RUN_DEFAULTS
    assert env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp'
    assert env['OPENBLAS_NUM_THREADS'] == env['OMP_NUM_THREADS'] == '1'
    assert env['MPLBACKEND'] == 'Agg'
    assert 1 <= int(env['ROS_DOMAIN_ID']) <= 100


def test_env_sh_domain_id_override():
    out = subprocess.run(['bash', '-c', '. scripts/env.sh && echo $ROS_DOMAIN_ID'], cwd=ROOT,
                         capture_output=True, check=True, timeout=30, text=True,
                         env={'PATH': os.environ['PATH'], 'RECTIFIER_ROS_DOMAIN_ID': '42'})
    assert out.stdout.strip() == '42'


def test_conftest_made_this_session_local():
    assert dds_environment_problems() == []


@pytest.mark.parametrize('environ, culprit', [
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}, 'FASTDDS_BUILTIN_TRANSPORTS'),
    ({'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
     'FASTDDS_BUILTIN_TRANSPORTS'),
    ({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
     'ROS_AUTOMATIC_DISCOVERY_RANGE'),
    ({'FASTDDS_BUILTIN_TRANSPORTS': 'SHM', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
      'ROS_STATIC_PEERS': '192.0.2.1'}, 'ROS_STATIC_PEERS'),
])
def test_non_local_dds_is_reported(environ, culprit):
    problems = dds_environment_problems(environ)
    assert len(problems) == 1 and problems[0].startswith(culprit), problems


class FakeExecutor:
    """Stands in for an rclpy executor: counts spin_once calls, never blocks."""

    class _Context:
        def __init__(self):
            self.alive = True

        def ok(self):
            return self.alive

    def __init__(self):
        self.context = self._Context()
        self.timeouts = []

    def spin_once(self, timeout_sec=None):
        self.timeouts.append(timeout_sec)


def test_spin_until_returns_as_soon_as_predicate_holds(spin_until):
    executor = FakeExecutor()
    assert spin_until(executor, lambda: len(executor.timeouts) >= 3, timeout=60.0) is True
    assert len(executor.timeouts) == 3
    assert all(0 < t <= 0.02 for t in executor.timeouts)


def test_spin_until_gives_up_after_timeout(spin_until):
    executor = FakeExecutor()
    assert not spin_until(executor, lambda: False, timeout=0.05, period=0.01)
    assert executor.timeouts, 'spin_once was never called'
    assert all(0 < t <= 0.01 for t in executor.timeouts)


def test_spin_until_stops_when_context_shuts_down(spin_until):
    executor = FakeExecutor()

    def predicate():
        if len(executor.timeouts) == 2:
            executor.context.alive = False
        return False

    assert not spin_until(executor, predicate, timeout=60.0)
    assert len(executor.timeouts) == 2


def test_ros_context_round_trip(ros_context, spin_until):
    # A publisher and a subscription in one private context, over the SHM-only transport.
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    node = Node('skeleton_round_trip', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    try:
        executor.add_node(node)
        received = []
        node.create_subscription(String, 'skeleton_chatter', lambda m: received.append(m.data), 10)
        pub = node.create_publisher(String, 'skeleton_chatter', 10)

        def delivered():
            pub.publish(String(data='hello'))
            return received

        # 20 s: discovery plus delivery take milliseconds here; the margin is for a loaded machine.
        assert spin_until(executor, delivered, timeout=20.0), 'no message in 20 s'
        assert received[0] == 'hello'
    finally:
        executor.shutdown()
        node.destroy_node()
    assert ros_context.ok()


def test_ros_context_is_shut_down_afterwards(ros_context):
    import rclpy
    # Shutting down early must not break the fixture's own try_shutdown.
    rclpy.shutdown(context=ros_context)
    assert not ros_context.ok()


def test_numerical_layers_do_not_import_the_test_scaffolding():
    package = Path(ROOT) / 'rectifier_ros'
    importing = re.compile(r'^\s*(from|import)\s+(rectifier_ros\.testing|\.+testing)\b', re.M)
    layers = [package / name for name in ('core', 'models', 'kernels')
              if (package / name).is_dir()]
    offenders = [str(path.relative_to(package)) for layer in layers
                 for path in sorted(layer.rglob('*.py')) if importing.search(path.read_text())]
    assert layers and not offenders, offenders


def test_run_environment_completes_and_keeps_what_is_set():
    from rectifier_ros.testing import dds
    env = dds.run_environment({'OMP_NUM_THREADS': '2'}, pid=4321)
    assert env['OMP_NUM_THREADS'] == '2'                  # set values are kept
    assert {k: env[k] for k in LOCAL_DDS} == LOCAL_DDS
    assert env['ROS_DOMAIN_ID'] == str(4321 % 100 + 1)
    assert dds.problems(env) == []
    with pytest.raises(RuntimeError, match='ROS_AUTOMATIC_DISCOVERY_RANGE'):
        dds.require_local(dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET'))


def test_node_command_line():
    import sys
    from rectifier_ros.testing.processes import node_command
    cmd = node_command('plant_sim', '/ns', {'flag': True, 'rate': 100.0, 'names': ['a', 'b'],
                                            'scenario': 'smr', 'n': 3},
                       params_file='leech.yaml', args=['--executor=single'],
                       ros_args=['--log-level', 'warn'])
    assert cmd == [sys.executable, '-m', 'rectifier_ros.nodes.plant_sim', '--executor=single',
                   '--ros-args', '-r', '__ns:=/ns', '--params-file', 'leech.yaml',
                   '-p', 'flag:=true', '-p', 'rate:=100.0', '-p', 'names:=[a,b]',
                   '-p', 'scenario:=smr', '-p', 'n:=3', '--log-level', 'warn']
