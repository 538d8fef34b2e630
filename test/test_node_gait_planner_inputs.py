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
The planner's inputs and its answer: speed floor, unchanged values, cmd_vel types and QoS.

The ``~/plan_gait`` answer is checked against the field table of docs/ros.md (names, order,
when each is sent) and against the rounding the answer documents.
"""

import json
import math
from pathlib import Path
import re

from geometry_msgs.msg import Twist, TwistStamped
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.nodes.gait_planner import GaitPlanner
from rectifier_ros.nodes.messages import cmd_vel_twist
from rectifier_ros.nodes.plan_answer import FIELDS

ROOT = Path(__file__).resolve().parent.parent
SMR = ROOT / 'config' / 'smr.yaml'
NO_START = ['-p', 'plan_on_start:=false']
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


# -- the speed floor ----------------------------------------------------------------------
def test_speed_below_the_cmd_vel_deadband_is_refused_and_the_old_value_stays(planner):
    h = planner(params_file=SMR, cli=NO_START)
    for speed in (1e-9, -5e-4, 0.0):
        result = h.node.set_parameters([Parameter('speed', value=speed)])[0]
        assert not result.successful, speed
        assert 'cmd_vel_deadband = 0.001' in result.reason or 'nonzero' in result.reason
        assert h.value('speed') == 1.0
    assert 'cmd_vel_deadband' in h.node.set_parameters(
        [Parameter('speed', value=1e-9)])[0].reason
    # The floor is the deadband itself: at it a speed is accepted, like a cmd_vel of it.
    assert h.node.set_parameters([Parameter('speed', value=1e-3)])[0].successful
    # Raising the deadband above |speed| is refused for the same reason.
    result = h.node.set_parameters([Parameter('cmd_vel_deadband', value=0.01)])[0]
    assert not result.successful and 'cmd_vel_deadband' in result.reason


def test_speed_below_the_floor_at_start_up_raises_with_the_reason(ros_context):
    from rectifier_ros.testing.harness import node_arguments
    with pytest.raises(InvalidArgumentError, match='cmd_vel_deadband'):
        GaitPlanner(**node_arguments(ros_context, SMR, NO_START + ['-p', 'speed:=1e-09']))


# -- unchanged values ----------------------------------------------------------------------
def test_setting_a_parameter_to_its_value_does_not_replan(planner):
    h = planner(params_file=SMR, cli=['-p', 'cmd_vel_min_interval:=0.0'])
    assert h.spin_until(lambda: h.node.last_outcome is not None, 10.0)
    attempts = h.node.counts['plan_attempts']
    for name in ('speed', 'objective', 'smr.mass', 'max_shape_amplitude'):
        assert h.node.set_parameters([Parameter(name, value=h.value(name))])[0].successful
    h.spin_for(0.5)
    assert h.node.counts['plan_attempts'] == attempts
    # A changed value still re-plans.
    assert h.node.set_parameters([Parameter('speed', value=1.2)])[0].successful
    assert h.spin_until(lambda: h.node.counts['plan_attempts'] == attempts + 1, 10.0)
    assert h.spin_until(lambda: not h.node.planning, 10.0)     # the plan runs in its thread
    assert h.node.gait.speed_target == 1.2


# -- cmd_vel: type and QoS -----------------------------------------------------------------
def _drive(h, msg_type, qos, value, make):
    pub = h.probe.create_publisher(msg_type, '/cmd_vel', qos)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5.0), 'not connected'
    received = h.node.counts['cmd_vel_received']
    # Best effort: repeat until one arrives (the discovery of the reader may lag the writer).
    for _ in range(50):
        pub.publish(make(*h.node.axes.twist_from_model(value)))
        if h.spin_until(lambda: h.node.counts['cmd_vel_received'] > received, 0.1):
            break
    assert h.spin_until(lambda: h.node.gait is not None and
                        h.node.gait.speed_target == value, 10.0)
    h.probe.destroy_publisher(pub)


def _plain(x, y=0.0, z=0.0):
    msg = Twist()
    msg.linear.x, msg.linear.y, msg.angular.z = float(x), float(y), float(z)
    return msg


def _stamped(x, y=0.0, z=0.0):
    msg = TwistStamped()
    msg.twist = _plain(x, y, z)
    return msg


def test_cmd_vel_is_twist_stamped_by_default_and_best_effort_publishers_connect(planner):
    h = planner(params_file=SMR, cli=['-p', 'cmd_vel_min_interval:=0.0'])
    assert h.value('cmd_vel_stamped') is True
    types = dict(h.node.get_subscriber_names_and_types_by_node('gait_planner', '/'))
    assert types['/cmd_vel'] == ['geometry_msgs/msg/TwistStamped']
    _drive(h, TwistStamped, BEST_EFFORT, 1.3, _stamped)
    _drive(h, TwistStamped, RELIABLE, 1.5, _stamped)


def test_cmd_vel_twist_when_not_stamped(planner):
    h = planner(params_file=SMR, cli=['-p', 'cmd_vel_min_interval:=0.0',
                                      '-p', 'cmd_vel_stamped:=false'])
    types = dict(h.node.get_subscriber_names_and_types_by_node('gait_planner', '/'))
    assert types['/cmd_vel'] == ['geometry_msgs/msg/Twist']
    _drive(h, Twist, BEST_EFFORT, 1.3, _plain)
    # Switched at run time: the subscription is re-created with the other type.
    assert h.node.set_parameters([Parameter('cmd_vel_stamped', value=True)])[0].successful
    assert h.spin_until(lambda: dict(h.node.get_subscriber_names_and_types_by_node(
        'gait_planner', '/')).get('/cmd_vel') == ['geometry_msgs/msg/TwistStamped'], 5.0)


def test_cmd_vel_twist_reads_linear_x_y_and_angular_z():
    assert cmd_vel_twist(_plain(-0.2, 0.1, 0.5)) == (-0.2, 0.1, 0.5)
    assert cmd_vel_twist(_stamped(0.3).twist) == (0.3, 0.0, 0.0)


# -- the ~/plan_gait answer ----------------------------------------------------------------
def documented_fields():
    """``[(field, when)]`` of the ``~/plan_gait`` answer table in docs/ros.md, in order."""
    text = (ROOT / 'docs' / 'ros.md').read_text(encoding='utf-8')
    start = text.index('### `~/plan_gait` answer')
    rows = []
    for line in text[start:].splitlines()[1:]:
        m = re.match(r'\| `([a-z_]+)` \| ([^|]+) \|', line)
        if m:
            rows.append((m.group(1), m.group(2).strip()))
        elif rows and not line.startswith('|'):
            break
    return rows


def sent_when(*groups):
    return [name for when, names in FIELDS if when in groups for name in names]


def test_the_docs_list_exactly_the_fields_in_the_order_sent():
    assert documented_fields() == [(name, when) for when, names in FIELDS for name in names]


def _answer(h):
    assert h.spin_until(h.client.service_is_ready, 10.0)
    from std_srvs.srv import Trigger
    future = h.client.call_async(Trigger.Request())
    assert h.spin_until(future.done, 60.0)
    text = future.result().message
    return future.result().success, text, json.loads(text)


def _floats(obj, path=''):
    if isinstance(obj, float):
        yield path, obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _floats(v, f'{path}.{k}')
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _floats(v, f'{path}[{i}]')


def test_answer_fields_order_and_rounding(planner):
    h = planner(params_file=SMR, cli=NO_START + ['-p', 'replan_on_change:=false'])
    every, solver, gait = 'every answer', 'the solver ran', 'the solver returned a gait'
    checked, ok_only = 'the amplitude check ran (ok, amplitude)', 'ok'
    ok, text, p = _answer(h)
    assert ok and text.startswith('{"status": "ok", "message": ')
    assert list(p) == sent_when(every, solver, gait, checked, ok_only)
    for path, x in _floats(p):
        if 'phase' in path:
            assert x == round(x, 6), path                 # 1e-6 rad
        elif path != '.solve_time':
            assert x == float(f'{x:.9e}'), path           # 10 significant digits
    assert len(text) < 1200, len(text)
    # Refused by the amplitude bound: no samples_per_cycle, the check is there.
    assert h.set_params({'max_shape_amplitude': 0.5}).successful
    ok, text, p = _answer(h)
    assert not ok and text.startswith('{"status": "amplitude", "message": "refused: ')
    assert list(p) == sent_when(every, solver, gait, checked)
    # Infeasible: the solver ran, no gait.
    assert h.set_params({'frequency': 1.0}).successful
    ok, text, p = _answer(h)
    assert not ok and p['status'] == 'infeasible'
    assert list(p) == sent_when(every, solver)
    assert math.isfinite(p['solve_time']) and p['published'] is False and p['latched_gait']
