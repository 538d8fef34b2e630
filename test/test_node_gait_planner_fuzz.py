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
Fuzz the planner's parameters through the real parameter services.

Each example sends one random ``set_parameters_atomically`` request through an
``AsyncParameterClient`` (valid and invalid values, wrong types, read-only names),
then calls ``~/plan_gait``.  A rejected set must leave every parameter as it was; an
accepted one must hold the values sent; every plan must answer with a documented status,
and a successful one must meet its speed constraint.  The examples are derandomized so
that every run replays the same sequence.
"""

import json
import math
from pathlib import Path

from geometry_msgs.msg import TwistStamped
from hypothesis import given, HealthCheck, Phase, settings
from hypothesis import strategies as st
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rectifier_ros.core.objectives import OBJECTIVES
from rectifier_ros.nodes.planner_params import STATUSES
from rectifier_ros.nodes.ros_util import parameter_values
from std_srvs.srv import Trigger

SMR = Path(__file__).resolve().parent.parent / 'config' / 'smr.yaml'
NO_START = ['-p', 'plan_on_start:=false']
#: A met speed constraint: the gait is scaled to hit the target exactly (round-off only;
#: 1e-6 leaves room for the badly conditioned extreme models the fuzzer builds).
RTOL_SPEED = 1e-6
EXAMPLES = 60
#: The node keeps its state from one example to the next, so shrinking a failure would
#: replay a different history (and takes minutes): report the first failing example.
NO_SHRINK = (Phase.explicit, Phase.generate)

_specials = st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, 1e300, -1.0])
_wrong = st.one_of(st.booleans(), st.integers(-3, 3), st.text(max_size=4),
                   st.lists(st.floats(-1, 1), min_size=1, max_size=2))


def _mostly(valid, invalid):
    """Draw valid values three times as often as the special / invalid ones."""
    return st.one_of(valid, valid, valid, invalid)


VALUES = {
    'speed': _mostly(st.floats(-3, 3), _specials),
    'objective': st.sampled_from(list(OBJECTIVES) + ['power+0.1*torque', 'shape+torque',
                                                     'nonsense', '', '-1*power', 'power+']),
    'frequency': st.one_of(st.just(0.0), st.just(0.0), st.floats(0.01, 20), _specials),
    # A bound makes the solver bisect beta (3.2): up to ~2 s per plan, so rarely.
    'max_amplitude': st.one_of(st.just(0.0), st.just(0.0), st.just(0.0),
                               st.floats(0.01, 2), _specials),
    'amplitude_measure': st.sampled_from(['shape_norm', 'shape_max', 'actuator_max',
                                          'actuator_norm', 'bogus']),
    'samples_per_cycle': st.integers(-5, 5000),
    'model': st.sampled_from(['smr', 'link_chain']),
    'scenario': st.sampled_from(['leech', '']),
    'smr.mass': _mostly(st.floats(0.01, 5), _specials),
    'smr.friction': _mostly(st.floats(0.01, 5), _specials),
    'smr.actuator_loss': _mostly(st.floats(0, 5), _specials),
    'smr.bearing_friction': _mostly(st.floats(0.01, 5), _specials),
    'smr.disk_inertia': _mostly(st.floats(0.01, 5), _specials),
    'joint_names': st.lists(st.text(max_size=3), max_size=3),
    'cmd_vel_deadband': _mostly(st.floats(0, 1), _specials),
    'max_shape_amplitude': _mostly(st.floats(0.1, 3), _specials),
    'max_shape_amplitude_measure': st.sampled_from(['shape_norm', 'actuator_max', 'x']),
    'allow_large_amplitude': st.booleans(),
    'replan_on_change': st.booleans(),
}
#: A search range is set in one atomic request: (0, 0) = automatic range again.
RANGE = ('frequency_min', 'frequency_max')
RANGES = st.one_of(st.just((0.0, 0.0)), st.just((0.0, 0.0)),
                   st.tuples(st.floats(0.01, 20), st.floats(0.01, 20)),
                   st.tuples(_specials, st.floats(0.01, 20)))
GROUPS = [(name,) for name in sorted(VALUES)] + [RANGE] * 4


def _parameter(name, value, empty_type):
    if isinstance(value, list) and not value:
        return Parameter(name, empty_type, [])
    return Parameter(name, value=value)


@st.composite
def parameter_sets(draw):
    """1-2 groups of parameters, with plausible values or values of the wrong type."""
    groups = draw(st.lists(st.sampled_from(GROUPS), min_size=1, max_size=2, unique=True))
    out = []
    for group in groups:
        if group == RANGE:
            out += [Parameter(n, value=v) for n, v in zip(RANGE, draw(RANGES))]
            continue
        name = group[0]
        value = draw(st.one_of(VALUES[name], _wrong) if draw(st.integers(0, 6)) == 0
                     else VALUES[name])
        empty = draw(st.sampled_from([Parameter.Type.STRING_ARRAY,
                                      Parameter.Type.DOUBLE_ARRAY]))
        out.append(_parameter(name, value, empty))
    return out


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        return list(a) == list(b)
    try:
        return a == b and type(a) is type(b)
    except TypeError:
        return list(a) == list(b)


def test_fuzzed_parameter_sets_through_the_parameter_services(planner):
    h = planner(params_file=SMR, cli=NO_START)
    client = AsyncParameterClient(h.probe, h.name)
    assert h.spin_until(client.services_are_ready, 10.0)
    trigger = h.probe.create_client(Trigger, f'{h.name}/plan_gait')
    assert h.spin_until(trigger.service_is_ready, 10.0)
    stats = {'accepted': 0, 'rejected': 0, 'ok': 0, 'failed': 0}

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
              phases=NO_SHRINK, suppress_health_check=[HealthCheck.too_slow])
    @given(parameter_sets())
    def one_set(params):
        before = parameter_values(h.node)
        future = client.set_parameters_atomically(params)
        assert h.spin_until(future.done, 30.0), 'set_parameters_atomically not answered'
        result = future.result().result
        after = parameter_values(h.node)
        if result.successful:
            stats['accepted'] += 1
            for p in params:
                assert _same(after[p.name], p.value), p.name
        else:
            stats['rejected'] += 1
            assert result.reason
            assert set(after) == set(before)
            for name in before:
                assert _same(after[name], before[name]), name
        call = trigger.call_async(Trigger.Request())
        assert h.spin_until(call.done, 60.0), 'plan_gait not answered'
        response = call.result()
        payload = json.loads(response.message)          # strict JSON (no NaN)
        assert payload['status'] in STATUSES
        assert response.success == (payload['status'] == 'ok')
        assert payload['status'] != 'error', payload.get('message')
        if response.success:
            stats['ok'] += 1
            assert payload['frequency'] > 0 and payload['published']
            assert payload['speed_predicted'] == \
                pytest.approx(payload['speed_target'], rel=RTOL_SPEED)
        else:
            stats['failed'] += 1
            assert payload['message']

    one_set()
    print('planner fuzz:', stats)
    # The sequence must exercise both outcomes, or it tested nothing.
    assert min(stats.values()) >= 5, stats
    assert h.node.counts['rejected_parameter_sets'] >= stats['rejected']


def test_fuzzed_cmd_vel_keeps_the_node_serving(planner):
    h = planner(params_file=SMR, cli=['-p', 'cmd_vel_min_interval:=0.05'])
    pub = h.probe.create_publisher(TwistStamped, '/cmd_vel', 10)
    assert h.spin_until(lambda: h.node.gait is not None, 10.0)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)

    @settings(max_examples=10, deadline=None, derandomize=True, database=None,
              phases=NO_SHRINK)
    @given(st.lists(st.one_of(st.floats(-200, 200), _specials), min_size=3, max_size=8))
    def burst(values):
        received = h.node.counts['cmd_vel_received']     # bursts fit the depth-10 queue
        for k, x in enumerate(values):
            # The SMR's speed is its disk's rotation, angular.z = -speed (REP 103,
            # models/base_link.py); a linear velocity (every third message) is rejected.
            msg = TwistStamped()
            msg.twist.angular.z = float(x)
            if k % 3 == 2:
                msg.twist.linear.y = float(x)
            pub.publish(msg)
        assert h.spin_until(
            lambda: h.node.counts['cmd_vel_received'] == received + len(values), 10.0)
        h.spin_for(0.1)                                   # let a trailing plan run
        speed = h.node.get_parameter('speed').value
        assert math.isfinite(speed) and speed != 0.0 and abs(speed) <= 100.0
        ok, payload = h.call_plan()
        assert payload['status'] in STATUSES and payload['status'] != 'error'
        if ok:
            assert payload['speed_target'] == speed

    burst()
    assert h.node.counts['cmd_vel_ignored_nonfinite'] > 0
    assert h.node.counts['cmd_vel_rejected'] > 0      # |x| > 100 m/s, linear velocities
