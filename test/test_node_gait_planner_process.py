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
The gait_planner as a separate process (``python -m rectifier_ros.nodes.gait_planner``).

The test process talks to it over DDS (shared memory, localhost, the test run's domain;
see rectifier_ros/testing/dds.py), then stops it with SIGTERM or SIGINT: exit status 0
and no traceback, also while a slow plan is being computed (a 250-link chain: its
frequency search takes several seconds, so the signal deterministically arrives
mid-solve).
"""

import json
from pathlib import Path
import signal
import subprocess

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rectifier_ros.nodes.ros_util import LATCHED_QOS
from rectifier_ros.testing.harness import spin_until
from rectifier_ros.testing.processes import START_TIMEOUT
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

ROOT = Path(__file__).resolve().parent.parent


def test_plan_over_dds_then_sigterm_exits_cleanly(ros_context, planner_process):
    p = planner_process('--params-file', str(ROOT / 'config' / 'smr.yaml'),
                        '-p', 'plan_on_start:=false')
    node = rclpy.create_node('gait_planner_process_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        client = node.create_client(Trigger, f'{p.namespace}/gait_planner/plan_gait')
        assert spin_until(executor, client.service_is_ready, START_TIMEOUT), p.text()
        future = client.call_async(Trigger.Request())
        assert spin_until(executor, future.done, START_TIMEOUT), p.text()
        response = future.result()
        payload = json.loads(response.message)
        assert response.success and payload['status'] == 'ok', payload
        # closed form of the SMR power optimum at w = 1: omega = 1 + sqrt(1/3)
        assert payload['frequency'] == pytest.approx(1.0 + 3 ** -0.5, rel=1e-7)
        # the latched gait reaches a subscriber in another process (transient local)
        gaits = []
        node.create_subscription(JointTrajectory, f'{p.namespace}/gait', gaits.append,
                                 LATCHED_QOS)
        assert spin_until(executor, lambda: gaits, START_TIMEOUT)
        assert list(gaits[0].joint_names) == ['rho_1', 'rho_2'] and len(gaits[0].points) == 64
    finally:
        executor.shutdown()
        node.destroy_node()
    rc = p.stop(signal.SIGTERM)
    assert rc == 0, p.text()
    assert 'Traceback' not in p.text()


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_during_a_plan_exits_cleanly(planner_process, sig):
    p = planner_process('--params-file', str(ROOT / 'config' / 'leech.yaml'),
                        '-p', 'link_chain.n_links:=250')
    assert p.wait_for_line('planning (start)', START_TIMEOUT), p.text()
    rc = p.stop(sig)
    text = p.text()
    assert rc == 0, text
    assert 'Traceback' not in text
    assert 'gait published' not in text          # the signal arrived during the solve


def test_invalid_startup_parameters_exit_with_status_2(planner_process):
    p = planner_process('--params-file', str(ROOT / 'config' / 'smr.yaml'),
                        '-p', 'speed:=0.0')
    try:
        rc = p.wait(timeout=START_TIMEOUT)
    except subprocess.TimeoutExpired:
        pytest.fail('planner with invalid parameters kept running')
    assert rc == 2
    assert 'speed must be nonzero' in p.text() and 'Traceback' not in p.text()
