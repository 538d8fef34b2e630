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
Load: 1,000 ``~/plan_gait`` calls from 4 concurrent clients.

The planner runs as a separate process (SMR scenario, a few ms per plan) so that its
resident memory can be read with psutil.  Every call must be answered with a successful
plan, and the RSS must stay flat: less than 5 MB growth between the end of the warm-up
(the first 100 answers: imports, DDS buffers and allocator pools have settled) and the end.
"""

import json
from pathlib import Path
import signal

import psutil
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rectifier_ros.testing.harness import spin_until
from rectifier_ros.testing.processes import START_TIMEOUT
from std_srvs.srv import Trigger

ROOT = Path(__file__).resolve().parent.parent

CLIENTS = 4
CALLS = 1000
WARM_UP = 100
#: Requests each client keeps in flight (they queue in the planner's service).
IN_FLIGHT = 2
RSS_GROWTH_LIMIT = 5 * 1024 * 1024


def test_thousand_plan_calls_from_four_clients(ros_context, planner_process):
    p = planner_process('--params-file', str(ROOT / 'config' / 'smr.yaml'),
                        '-p', 'plan_on_start:=false', '--log-level', 'warn')
    process = psutil.Process(p.proc.pid)
    node = rclpy.create_node('gait_planner_load_probe', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    name = f'{p.namespace}/gait_planner/plan_gait'
    clients = [node.create_client(Trigger, name) for _ in range(CLIENTS)]
    answers = []
    sent = [0] * CLIENTS
    rss = {}

    def send(k):
        if sum(sent) >= CALLS:
            return
        sent[k] += 1
        clients[k].call_async(Trigger.Request()).add_done_callback(
            lambda future, k=k: done(k, future))

    def done(k, future):
        answers.append(future.result())
        if len(answers) == WARM_UP:
            rss['warm'] = process.memory_info().rss
        send(k)

    try:
        assert spin_until(executor, lambda: all(c.service_is_ready() for c in clients),
                          START_TIMEOUT), p.text()
        for k in range(CLIENTS):
            for _ in range(IN_FLIGHT):
                send(k)
        # A few ms per plan; the bound only guards against a hang.
        assert spin_until(executor, lambda: len(answers) == CALLS, 600.0), \
            f'{len(answers)} of {CALLS} answered'
        rss['end'] = process.memory_info().rss
    finally:
        executor.shutdown()
        node.destroy_node()
    assert sum(sent) == CALLS and all(s > 0 for s in sent)
    assert all(a.success for a in answers)
    assert {json.loads(a.message)['status'] for a in answers} == {'ok'}
    growth = rss['end'] - rss['warm']
    print(f'planner RSS after warm-up {rss["warm"] / 2**20:.1f} MiB, growth over '
          f'{CALLS - WARM_UP} calls {growth / 2**10:.0f} KiB')
    assert growth < RSS_GROWTH_LIMIT
    assert p.stop(signal.SIGTERM) == 0
