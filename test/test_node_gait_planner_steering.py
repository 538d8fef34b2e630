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
Steering the planner: cmd_vel in REP 103, the yaw_rate parameter, gait_target, bad input.

The leech's base_link is its model's axes turned by pi (models/base_link.py): a forward
cmd_vel (linear.x > 0) is a negative model speed (head first), and the yaw rate keeps its
sign.  Turning gaits come from the body-frame turning planner
(models/link_chain/turning.py), whose own tests check them against simulation.
"""

import math
from pathlib import Path

from geometry_msgs.msg import TwistStamped
import numpy as np
import pytest
from rclpy.parameter import Parameter

CONFIG = Path(__file__).resolve().parent.parent / 'config'
SMR, LEECH, BOW = (CONFIG / f'{n}.yaml' for n in ('smr', 'leech', 'leech_bow'))
NO_START = ['-p', 'plan_on_start:=false']
FAST = ['-p', 'cmd_vel_min_interval:=0.0']
#: The turning planner's root find meets the yaw rate to xtol = 1e-9 in curvature and the
#: forward speed to 1e-4 relative (plan_turn's defaults).
YAW_RTOL, SPEED_RTOL = 1e-4, 1e-4


def cmd(x=0.0, y=0.0, z=0.0):
    """Return a TwistStamped cmd_vel."""
    msg = TwistStamped()
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z = float(x), float(y), float(z)
    return msg


def _connected(h):
    pub = h.probe.create_publisher(TwistStamped, '/cmd_vel', 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)
    return pub


def _send(h, pub, msg):
    received = h.node.counts['cmd_vel_received']
    pub.publish(msg)
    assert h.spin_until(lambda: h.node.counts['cmd_vel_received'] == received + 1, 10.0)
    assert h.spin_until(lambda: not h.node.planning, 30.0)


def test_rep103_signs_end_to_end_on_the_leech(planner):
    h = planner(params_file=LEECH, cli=NO_START + FAST)
    gaits = h.subscribe()
    targets = h.subscribe('/gait_target', TwistStamped)
    pub = _connected(h)
    _send(h, pub, cmd(x=0.12, z=0.3))                 # forward, counter-clockwise
    assert h.spin_until(lambda: gaits and targets, 10.0)
    # The model's sign: head first is negative speed; the yaw rate keeps its sign.
    assert h.value('speed') == pytest.approx(-0.12, abs=1e-15) and h.value('speed') < 0
    assert h.value('yaw_rate') == 0.3
    p = h.node.last_outcome.payload
    assert p['trigger'] == 'cmd_vel' and p['frame'] == 'body'
    assert p['speed_target'] == h.value('speed')
    assert p['yaw_rate_target'] == 0.3
    assert p['yaw_rate_predicted'] == pytest.approx(0.3, rel=YAW_RTOL)
    assert p['turn_speed_predicted'] == pytest.approx(-0.12, rel=SPEED_RTOL)
    # Counter-clockwise while swimming head first (towards -x) bends the body to kappa < 0
    # (docs/steering.md); the gait's joint offsets carry that posture.
    assert p['curvature'] < 0
    offsets = np.mean([pt.positions for pt in gaits[-1].points], axis=0)
    assert np.all(offsets > 0)
    target = targets[-1]
    assert target.header.frame_id == 'base_link'
    assert target.header.stamp == gaits[-1].header.stamp
    assert target.twist.linear.x == pytest.approx(0.12, abs=1e-15) and target.twist.linear.x > 0
    assert target.twist.angular.z == 0.3
    assert target.twist.linear.y == 0.0 and target.twist.linear.z == 0.0
    # Clockwise: the mirror image.
    _send(h, pub, cmd(x=0.12, z=-0.3))
    q = h.node.last_outcome.payload
    assert q['curvature'] == pytest.approx(-p['curvature'], rel=1e-6)
    assert q['frequency'] == pytest.approx(p['frequency'], rel=1e-9)
    assert h.spin_until(lambda: targets[-1].twist.angular.z == -0.3, 10.0)
    assert targets[-1].twist.linear.x > 0


def test_speed_parameter_keeps_the_model_sign(planner):
    h = planner(params_file=LEECH, cli=NO_START)
    targets = h.subscribe('/gait_target', TwistStamped)
    ok, p = h.call_plan()
    assert ok and p['speed_target'] == -0.157 and p['yaw_rate_target'] == 0.0
    assert p['curvature'] == 0.0                     # straight: exactly no bend
    assert h.spin_until(lambda: targets, 10.0)
    assert targets[-1].twist.linear.x == 0.157 and targets[-1].twist.angular.z == 0.0


def _plan_at(h, yaw_rate):
    assert h.node.set_parameters([Parameter('yaw_rate', value=yaw_rate)])[0].successful
    ok, p = h.call_plan()
    assert ok, p['message']
    return p, h.node.gait


def test_a_yaw_rate_through_zero_moves_the_gait_continuously(planner):
    h = planner(params_file=LEECH, cli=NO_START + ['-p', 'replan_on_change:=false'])
    plans = {w: _plan_at(h, w) for w in (-0.02, -0.001, 0.0, 0.001, 0.02)}
    omega0 = plans[0.0][1].omega
    phi0 = plans[0.0][1].phi_hat
    for w, (p, gait) in plans.items():
        assert p['yaw_rate_predicted'] == pytest.approx(w, rel=YAW_RTOL, abs=1e-12)
        # Continuous: frequency and joint phasors move by O(w^2) and O(w) (the curvature is
        # odd in w, the gait even); a switch of bilinearization at 0 (world: 22.02 rad/s,
        # body: 20.51 rad/s, docs/steering.md) would move them by 7 %.
        assert abs(gait.omega / omega0 - 1) < 1e-3, w
        assert np.linalg.norm(gait.phi_hat - phi0) < 1e-2 * np.linalg.norm(phi0), w
    kappa = {w: plans[w][0]['curvature'] for w in plans}
    assert kappa[0.0] == 0.0
    assert kappa[0.001] == pytest.approx(-kappa[-0.001], rel=1e-6)
    assert kappa[0.02] / kappa[0.001] == pytest.approx(20.0, rel=1e-2)       # ~linear in w


@pytest.mark.parametrize('path, words', [(SMR, 'cannot turn'), (BOW, 'straight posture')],
                         ids=['smr', 'leech_bow'])
def test_families_that_cannot_turn_reject_a_yaw_rate(planner, path, words):
    h = planner(params_file=path, cli=NO_START)
    result = h.node.set_parameters([Parameter('yaw_rate', value=0.1)])[0]
    assert not result.successful and words in result.reason
    assert h.value('yaw_rate') == 0.0


def test_smr_cmd_vel_yaw_is_its_speed_and_keeps_the_last_gait_on_bad_input(planner):
    h = planner(params_file=SMR, cli=FAST)
    assert h.spin_until(lambda: h.node.gait is not None, 10.0)
    pub = _connected(h)
    good = h.node.gait
    rejected = h.node.counts['cmd_vel_rejected']
    _send(h, pub, cmd(x=0.5))                         # the disk has no linear velocity
    assert h.node.counts['cmd_vel_rejected'] == rejected + 1
    assert 'cannot move along linear.x' in h.node.last_outcome.payload['message']
    assert h.node.gait is good
    _send(h, pub, cmd(z=-1.5))                        # counter-clockwise disk: speed < 0
    assert h.spin_until(lambda: h.node.gait is not good, 10.0)
    assert h.value('speed') == 1.5 and h.node.target == (1.5, 0.0)


def test_bad_cmd_vel_is_counted_and_keeps_the_last_gait(planner):
    h = planner(params_file=LEECH, cli=FAST)
    assert h.spin_until(lambda: h.node.gait is not None, 30.0)
    gaits = h.subscribe()
    assert h.spin_until(lambda: gaits, 10.0)
    pub = _connected(h)
    good, count = h.node.gait, len(gaits)
    c0 = h.node.counts
    bad = [cmd(x=math.nan), cmd(x=0.1, z=math.inf), cmd(x=-math.inf)]
    for msg in bad:
        _send(h, pub, msg)
    assert h.node.counts['cmd_vel_ignored_nonfinite'] == c0['cmd_vel_ignored_nonfinite'] + 3
    # Across the swimming axis: a leech cannot sidestep.
    _send(h, pub, cmd(x=0.1, y=0.05))
    assert 'across the axis' in h.node.last_outcome.payload['message']
    assert '-linear.x' in h.node.last_outcome.payload['message']
    # A turn tighter than min_turn_radius (2 body lengths = 0.2146 m): 0.05 / 2 = 0.025 m.
    _send(h, pub, cmd(x=0.05, z=2.0))
    assert 'min_turn_radius' in h.node.last_outcome.payload['message']
    # Beyond the speed parameter's range.
    _send(h, pub, cmd(x=500.0))
    assert h.node.counts['cmd_vel_rejected'] == c0['cmd_vel_rejected'] + 3
    assert h.node.last_outcome.status == 'invalid'
    assert h.value('speed') == -0.157 and h.value('yaw_rate') == 0.0
    h.spin_for(0.2)
    assert h.node.gait is good and len(gaits) == count
    # ... and the node still plans.
    _send(h, pub, cmd(x=0.1))
    assert h.spin_until(lambda: h.node.gait is not good, 10.0)
    assert h.node.target == (-0.1, 0.0)


def test_yaw_rate_parameter_checks(planner):
    h = planner(params_file=LEECH, cli=NO_START)
    result = h.set_params({'yaw_rate': 2.0})          # 0.157 / 2 = 0.0785 m < 0.2146 m
    assert not result.successful and 'min_turn_radius' in result.reason
    assert h.set_params({'yaw_rate': 2.0, 'min_turn_radius': 0.5}).successful
    result = h.set_params({'refine': 'nonlinear'})
    assert not result.successful and 'straight gaits only' in result.reason
    result = h.set_params({'yaw_rate': math.nan})
    assert not result.successful


@pytest.mark.parametrize('name', ['leech', 'leech_bow', 'smr', 'cownose_rect'])
def test_model_command_follows_the_base_link_axes(name):
    from rectifier_ros.models.base_link import base_link_axes
    from rectifier_ros.nodes.twist_command import DEADBAND, gait_twist, model_command, OK
    from rectifier_ros.nodes.twist_command import REJECTED
    from rectifier_ros.scenarios import load_scenario
    axes = base_link_axes(load_scenario(name).bundle)
    # The twist a gait at model speed -0.1 is planned for commands that speed again.
    twist = gait_twist(axes, -0.1, 0.0)
    command = model_command(axes, *twist, 1e-3)
    assert command.kind == OK and command.speed == pytest.approx(-0.1, abs=1e-15)
    assert command.yaw_rate == 0.0
    # Anything else in the base_link plane is across the axis or absent: rejected.
    component = axes.commanded_axis.component
    for other in {'linear.x', 'linear.y', 'angular.z'} - {component}:
        values = dict.fromkeys(('linear.x', 'linear.y', 'angular.z'), 0.0)
        values[component], values[other] = twist[('linear.x', 'linear.y',
                                                  'angular.z').index(component)], 0.05
        command = model_command(axes, *values.values(), 1e-3)
        if axes.kind == 'planar' and other == 'angular.z':
            # A yaw rate of a link chain; whether its posture turns is the parameters'
            # check (test_families_that_cannot_turn_reject_a_yaw_rate).
            assert command.kind == OK and command.yaw_rate == 0.05
        else:
            assert command.kind == REJECTED and command.reason, (name, other)
    assert model_command(axes, 0.0, 0.0, 0.0, 1e-3).kind == DEADBAND
