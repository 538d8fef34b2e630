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
see conftest.py), then stops it with SIGTERM or SIGINT: exit status 0 and no traceback,
also while a slow plan is being computed (a 250-link chain: its frequency search takes
several seconds, so the signal deterministically arrives mid-solve).
"""

import itertools
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from conftest import spin_until
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rectifier_ros.nodes.ros_util import LATCHED_QOS
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

ROOT = Path(__file__).resolve().parent.parent
MODULE = 'rectifier_ros.nodes.gait_planner'
_COUNTER = itertools.count()
#: Bounds on waits (s): generous, because two cores are shared with other test runs.
START_TIMEOUT = 60.0
EXIT_TIMEOUT = 30.0


class PlannerProcess:
    """A planner subprocess in its own namespace, its output collected by threads."""

    def __init__(self, *ros_args):
        self.namespace = f'/gp_proc_{os.getpid()}_{next(_COUNTER)}'
        env = dict(os.environ)
        env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(ROOT), env.get('PYTHONPATH')]))
        env.update(PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
        self.proc = subprocess.Popen(
            [sys.executable, '-m', MODULE, '--ros-args', '-r', f'__ns:={self.namespace}',
             *ros_args],
            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.out, self.err = [], []
        self._readers = [threading.Thread(target=self._read, args=(s, box), daemon=True)
                         for s, box in ((self.proc.stdout, self.out),
                                        (self.proc.stderr, self.err))]
        for t in self._readers:
            t.start()
        self.seen = threading.Event()
        self._wanted = None

    def _read(self, stream, box):
        for line in stream:
            box.append(line)
            if self._wanted and self._wanted in line:
                self.seen.set()

    def wait_for_line(self, text, timeout):
        """Wait until a line containing ``text`` appears; False on timeout or exit."""
        self._wanted = text
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if any(text in line for line in self.err + self.out):
                return True
            if self.proc.poll() is not None:
                return False
            self.seen.wait(0.1)
        return False

    def stop(self, sig):
        self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout=EXIT_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            pytest.fail(f'planner did not exit within {EXIT_TIMEOUT} s of {sig!r}')
        for t in self._readers:
            t.join(timeout=5.0)
        return rc

    def text(self):
        return ''.join(self.err) + ''.join(self.out)

    def close(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def planner_process():
    made = []

    def make(*ros_args):
        made.append(PlannerProcess(*ros_args))
        return made[-1]

    yield make
    for p in made:
        p.close()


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
        rc = p.proc.wait(timeout=START_TIMEOUT)
    except subprocess.TimeoutExpired:
        pytest.fail('planner with invalid parameters kept running')
    for t in p._readers:
        t.join(timeout=5.0)
    assert rc == 2
    assert 'speed must be nonzero' in p.text() and 'Traceback' not in p.text()
