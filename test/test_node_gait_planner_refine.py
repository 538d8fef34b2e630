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
The planner's ``refine`` parameter: plans run off the executor, newer requests supersede.

The refinement entry (``plan_job.refine_scenario``) is replaced by a test double that
blocks on an Event, so a plan is "long" for as long as the test wants, and what the node
answers meanwhile is counted, not timed.  One test runs the real refinement of the leech.
"""

import json
from pathlib import Path
import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rectifier_ros.nodes import plan_job
from rectifier_ros.refine import RefineResult
from std_srvs.srv import Trigger

CONFIG = Path(__file__).resolve().parent.parent / 'config'
SMR, LEECH = CONFIG / 'smr.yaml', CONFIG / 'leech.yaml'
REFINE = ['-p', 'plan_on_start:=false', '-p', 'refine:=nonlinear',
          '-p', 'cmd_vel_min_interval:=0.0']
#: The refined gait's nonlinear speed within 0.5 % of the target (the refinement's tolerance).
SPEED_RTOL = 5e-3


class SlowRefinement:
    """Stands in for ``refine_scenario``: blocks each call until ``release`` is set."""

    def __init__(self, status='ok'):
        self.status = status
        self.entered = threading.Semaphore(0)
        self.release = threading.Event()
        self.calls = []

    def __call__(self, scenario, result):
        self.calls.append(float(scenario.planning['speed']))
        self.entered.release()
        assert self.release.wait(60.0)
        gait = result.gait
        if self.status != 'ok':
            return RefineResult('failed', 'refinement did not converge: test double',
                                bilinear=gait, speed_target=gait.speed_target)
        return RefineResult('ok', 'test double', bilinear=gait, gait=gait,
                            speed_target=gait.speed_target, speed_nonlinear=gait.speed,
                            cost=gait.cost, cost_bilinear_optimum=gait.cost,
                            cost_speed_corrected=gait.cost, iterations=3, refine_time=0.5)


def _plan_async(h):
    assert h.spin_until(h.client.service_is_ready, 10.0)
    return h.client.call_async(Trigger.Request())


def _entered(h, double):
    return h.spin_until(lambda: double.entered.acquire(blocking=False), 30.0)


def _values(msg, name):
    for status in msg.status:
        if status.hardware_id == name:
            return status.level, {kv.key: kv.value for kv in status.values}
    return None, None


def test_callbacks_are_answered_while_a_refinement_runs(planner, monkeypatch):
    double = SlowRefinement()
    monkeypatch.setattr(plan_job, 'refine_scenario', double)
    h = planner(params_file=SMR, cli=REFINE)
    gaits = h.subscribe()
    diags = h.subscribe('/diagnostics', DiagnosticArray, 10)
    params = AsyncParameterClient(h.probe, h.name)
    pub = h.probe.create_publisher(TwistStamped, '/cmd_vel', 10)
    assert h.spin_until(lambda: params.services_are_ready() and
                        pub.get_subscription_count() > 0, 10.0)
    future = _plan_async(h)
    assert _entered(h, double)
    # The refinement is blocked.  Parameters are read and set through the services ...
    got = params.get_parameters(['refine', 'speed'])
    assert h.spin_until(got.done, 10.0)
    assert [v.string_value for v in got.result().values[:1]] == ['nonlinear']
    changed = params.set_parameters([Parameter('max_shape_amplitude', value=2.0)])
    assert h.spin_until(changed.done, 10.0) and changed.result().results[0].successful
    # ... /diagnostics is published and says a plan runs ...
    diags.clear()
    assert h.spin_until(lambda: any(_values(d, h.name)[1] and
                                    _values(d, h.name)[1]['planning'] == 'running'
                                    for d in diags), 10.0)
    # ... and cmd_vel is taken: a new target, a request that supersedes the service's.
    received = h.node.counts['cmd_vel_received']
    speed = 1.25
    msg = TwistStamped()
    msg.twist.angular.z = h.node.axes.twist_from_model(speed)[2]      # the SMR's disk
    pub.publish(msg)
    assert h.spin_until(lambda: h.node.counts['cmd_vel_received'] == received + 1, 10.0)
    assert h.spin_until(lambda: h.value('speed') == speed, 10.0)
    assert not future.done() and not gaits and h.node.planning
    double.release.set()
    assert h.spin_until(future.done, 30.0)
    answer = future.result()
    p = json.loads(answer.message)
    # The service call is answered by the newest plan (cmd_vel's); the older result
    # (the refinement that was blocked) is discarded: one gait is published.
    assert answer.success and p['trigger'] == 'cmd_vel' and p['speed_target'] == speed
    assert p['refine'] == 'nonlinear' and p['refine_status'] == 'ok'
    assert p['refine_iterations'] == 3 and p['refine_time'] == 0.5
    # Superseded: the service's plan (ran, discarded) and the re-plan of the parameter
    # change (waited, replaced by cmd_vel's, never ran).
    assert double.calls == [1.0, speed]
    assert h.node.counts['plans_superseded'] == 2
    assert h.spin_until(lambda: gaits, 10.0)
    h.spin_for(0.2)
    assert len(gaits) == 1
    assert h.node.gait.speed_target == speed


def test_a_newer_request_supersedes_waiting_and_running_ones(planner, monkeypatch):
    double = SlowRefinement()
    monkeypatch.setattr(plan_job, 'refine_scenario', double)
    h = planner(params_file=SMR, cli=REFINE)
    gaits = h.subscribe()
    first = _plan_async(h)
    assert _entered(h, double)                       # 1.0 runs (blocked)
    for k, speed in enumerate((1.1, 1.2, 1.3)):      # each re-plans; 1.1 and 1.2 only wait
        assert h.node.set_parameters([Parameter('speed', value=speed)])[0].successful
        assert h.spin_until(lambda: h.node.counts['plan_attempts'] == k + 2, 10.0)
    second = _plan_async(h)
    assert h.spin_until(lambda: h.node.counts['plan_attempts'] == 5, 10.0)
    double.release.set()
    assert h.spin_until(lambda: first.done() and second.done(), 30.0)
    for future in (first, second):
        p = json.loads(future.result().message)
        assert future.result().success and p['trigger'] == 'service'
        assert p['speed_target'] == 1.3
    # Ran: the first (discarded when it ended) and the newest; the three between never ran.
    assert double.calls == [1.0, 1.3]
    assert h.node.counts['plans_superseded'] == 4
    assert h.node.counts['plans_served'] == 1
    assert h.spin_until(lambda: gaits, 10.0)
    h.spin_for(0.2)
    assert len(gaits) == 1 and h.node.gait.speed_target == 1.3


def test_a_failed_refinement_keeps_the_last_gait_and_says_why(planner, monkeypatch):
    h = planner(params_file=SMR, cli=['-p', 'plan_on_start:=false',
                                      '-p', 'replan_on_change:=false'])
    gaits = h.subscribe()
    ok, p = h.call_plan()
    assert ok and p['refine'] == 'none' and 'refine_status' not in p
    assert h.spin_until(lambda: gaits, 10.0)
    good = h.node.gait
    double = SlowRefinement(status='failed')
    double.release.set()
    monkeypatch.setattr(plan_job, 'refine_scenario', double)
    assert h.set_params({'refine': 'nonlinear', 'speed': 1.4}).successful
    diags = h.subscribe('/diagnostics', DiagnosticArray, 10)
    ok, p = h.call_plan()
    assert not ok and p['status'] == 'refine_failed'
    assert p['message'] == 'refinement did not converge: test double'
    assert p['published'] is False and p['latched_gait'] is True
    assert p['refine'] == 'nonlinear' and p['refine_status'] == 'failed'
    h.spin_for(0.2)
    assert len(gaits) == 1 and h.node.gait is good

    def warned():
        found = [_values(d, h.name) for d in diags]
        return [f for f in found if f[1] and f[1].get('last_outcome') == 'refine_failed']

    level, values = h.spin_until(warned, 5.0)[0]
    assert level == DiagnosticStatus.WARN
    assert values['last_reason'] == 'refinement did not converge: test double'
    assert values['refine'] == 'nonlinear' and values['speed_target'] == '1.0'


def test_refine_parameter_is_checked(planner):
    h = planner(params_file=SMR, cli=['-p', 'plan_on_start:=false'])
    result = h.set_params({'refine': 'quadratic'})
    assert not result.successful and 'refine' in result.reason
    assert h.value('refine') == 'none'


def test_real_leech_refinement_through_the_node(planner):
    h = planner(params_file=LEECH, cli=REFINE)
    gaits = h.subscribe()
    targets = h.subscribe('/gait_target', TwistStamped)
    ok, p = h.call_plan(timeout=300.0)
    assert ok, p['message']
    assert p['refine'] == 'nonlinear' and p['refine_status'] == 'ok'
    assert p['speed_target'] == -0.157
    assert p['speed_nonlinear'] == pytest.approx(-0.157, rel=SPEED_RTOL)
    assert p['cost'] <= p['cost_speed_corrected']
    assert p['cost_bilinear_optimum'] > 0 and p['refine_iterations'] > 0
    assert p['refine_time'] > 0
    assert h.spin_until(lambda: gaits and targets, 10.0)
    assert gaits[-1].header.stamp == targets[-1].header.stamp
    assert targets[-1].twist.linear.x == pytest.approx(0.157, rel=1e-12)   # forward
    assert h.node.gait.omega == pytest.approx(p['frequency'], rel=1e-9)


def test_a_plan_ending_after_the_node_is_destroyed_is_dropped(planner, monkeypatch):
    double = SlowRefinement()
    monkeypatch.setattr(plan_job, 'refine_scenario', double)
    h = planner(params_file=SMR, cli=REFINE)
    _plan_async(h)
    assert _entered(h, double)
    node = h.node
    thread = node._worker._thread
    errors = []
    monkeypatch.setattr(threading, 'excepthook', errors.append)
    h.executor.remove_node(node)
    h.nodes.remove(node)
    node.destroy_node()                        # the worker ends after its plan
    double.release.set()
    thread.join(30.0)
    assert not thread.is_alive() and errors == []
