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
The twist regulator closing the loop on the nonlinear leech, simulated time, no ROS.

The plant's model is deliberately wrong against the planner's: normal drag x 1.3 (a
uniform x 1.3 of both drag coefficients leaves a drag-dominated swimmer's kinematics,
hence its speed, nearly unchanged: measured -0.1204 against -0.1201 m/s), on top of the
bilinear model's own miss (the planned gait swims at 0.84 of the target on this plant).
"""

import math

import numpy as np
import pytest
from rectifier_ros.core.cpg import CPG, GaitTarget
from rectifier_ros.core.cpg_regulation import CPGRegulation, curvature_direction
from rectifier_ros.core.regulated_swim import RegulatedSwim
from rectifier_ros.core.twist_regulator import RegulatorConfig, TwistRegulator
from rectifier_ros.models.link_chain import BodyFramePlant, LinkChain
from rectifier_ros.scenarios import load_scenario

TRANSITION = 1.0
SPEED = 0.157                      # base_link forward (the leech's speed -0.157, head first)


@pytest.fixture(scope='module')
def leech():
    scenario = load_scenario('leech')
    chain = scenario.bundle.extras['chain']
    wrong = LinkChain.uniform(chain.n, chain.m, chain.length, 0.8 * 1.3, 0.1)
    return scenario.plan().gait, chain, BodyFramePlant(wrong)


def loop(leech, config=None, target=(SPEED, 0.0)):
    gait, chain, plant = leech
    cpg = CPG(gait.phi_hat.size, transition_time=TRANSITION)
    cpg.set_gait(GaitTarget.from_gait(gait))
    cpg.start()
    reg = CPGRegulation(TwistRegulator(config or RegulatorConfig()),
                        curvature_direction(chain.half_lengths))
    reg.on_gait(cpg, 0.0, target)
    return RegulatedSwim(plant, cpg, reg), reg


def updates(swim, reg, duration, odom=None, every=False):
    """Run the loop; return the regulator's status at each update (``every``: each tick)."""
    seen = []

    def on_tick(s):
        status = reg.status()
        if every or not seen or status.updates != seen[-1][1].updates or \
                status.state != seen[-1][1].state:
            seen.append((s.time, status))
    swim.run(duration, odom=odom, on_tick=on_tick)
    return seen


def test_speed_converges_within_2_percent_in_10_periods_and_heading_holds(leech):
    gait = leech[0]
    swim, reg = loop(leech)
    period = gait.period
    seen = updates(swim, reg, TRANSITION + 16 * period)
    first = next(s for _, s in seen if s.updates == 1)
    assert first.speed_measured / SPEED - 1 < -0.1    # the open loop's miss on this plant
    # Whole periods of the rhythm actually played: the log's factor gives their length.
    arr = np.asarray(swim.log)
    t, k = TRANSITION, 0
    errors = []
    while t + period / arr[-1, 6] < swim.time:
        factor = np.interp(t, arr[:, 0], arr[:, 6])
        p = period / factor
        speed, _ = swim.period_averages(t, t + p, p)
        errors.append(speed[0] / SPEED - 1)
        t, k = t + p, k + 1
    errors = np.array(errors)
    within = np.abs(errors) < 0.02
    settle = next(i for i in range(len(within)) if within[i:].all())
    assert settle <= 10, errors
    assert np.max(np.abs(errors[-4:])) < 0.005, errors
    f = reg.status().frequency_scale
    assert f == pytest.approx(1.19, abs=0.01)
    # Straight heading hold: the period-mean heading moves less than 0.05 rad in 10 periods.
    yaw = arr[:, 3]
    t_end = swim.time
    p = period / f
    mean = [np.mean(yaw[(arr[:, 0] > s - p) & (arr[:, 0] <= s)]) for s in (t_end - 10 * p, t_end)]
    assert abs(mean[1] - mean[0]) < 0.05


def test_unreachable_speed_saturates_without_windup_and_recovers(leech):
    gait = leech[0]
    swim, reg = loop(leech, RegulatorConfig(frequency_scale_max=1.4), target=(0.25, 0.0))
    seen = updates(swim, reg, TRANSITION + 8 * gait.period)
    last = seen[-1][1]
    assert last.frequency_scale == 1.4
    assert last.saturated.startswith('frequency_scale at max')
    assert last.speed_measured == pytest.approx(0.1319 * 1.4, rel=0.01)
    t0 = swim.time
    reg.on_gait(None, t0, (SPEED, 0.0))        # the same gait, a reachable target
    n = last.updates
    seen = updates(swim, reg, TRANSITION + 3 * gait.period)
    after = [(t, s) for t, s in seen if s.updates > n]
    # No windup: off the bound at the first update, the command within 1 % of its final
    # value by the third; the speed follows within the CPG's transition (critically damped,
    # transition_time to 0.1 %) and one averaging period.
    assert after[0][1].frequency_scale < 1.4 and after[0][1].saturated == ''
    final = after[-1][1].frequency_scale
    assert after[2][1].frequency_scale == pytest.approx(final, rel=0.01)
    late = [s for t, s in after if t > t0 + TRANSITION + gait.period / final]
    assert late and all(s.speed_measured == pytest.approx(SPEED, rel=0.02) for s in late)


def test_odometry_dropout_holds_the_scale_and_says_so(leech):
    gait = leech[0]
    swim, reg = loop(leech)
    updates(swim, reg, TRANSITION + 5 * gait.period)
    held = reg.status().frequency_scale
    t0 = swim.time
    seen = updates(swim, reg, 1.5, odom=lambda t: t > t0 + 1.0, every=True)
    states = [s.state for _, s in seen]
    assert 'odom_dropout' in states
    during = [s for t, s in seen if t0 + 0.6 < t < t0 + 1.0]
    assert during and all(s.state == 'odom_dropout' and s.frequency_scale == held
                          for s in during)
    assert seen[-1][1].odom_dropouts == 1 and seen[-1][1].state == 'regulating'


def test_yaw_rate_regulated_within_5_percent_on_the_straight_gait(leech):
    """A turn commanded to a straight gait: the curvature bias alone steers (sigma measured)."""
    gait = leech[0]
    swim, reg = loop(leech, target=(SPEED, 0.3))
    updates(swim, reg, TRANSITION + 12 * gait.period)
    status = reg.status()
    assert status.yaw_rate_measured == pytest.approx(0.3, rel=0.05)
    assert status.speed_measured == pytest.approx(SPEED, rel=0.03)
    assert math.copysign(1, status.curvature_bias) == -1   # counter-clockwise: kappa < 0
