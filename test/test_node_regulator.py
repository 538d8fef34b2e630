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

"""The oscillator's regulator link with hand-published odom, gait and gait_target."""

import math

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.parameter import Parameter
from rectifier_ros.nodes.cpg_oscillator import CpgOscillator
from rectifier_ros.nodes.messages import gait_to_trajectory, time_msg
from rectifier_ros.nodes.ros_util import CLOCK_QOS, LATCHED_QOS
from rectifier_ros.scenarios import load_scenario
from rectifier_ros.testing.harness import NodeHarness
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

NS = 1_000_000_000
TICK = 10_000_000
GAIT_STAMP = (3, 250)
SPEED = 0.12                      # what the hand-made odometry says the body does


@pytest.fixture(scope='module')
def gait():
    return load_scenario('leech').plan().gait


class Rig(NodeHarness):
    """The oscillator on simulated time; the probe publishes /clock, gait, gait_target, odom."""

    def __init__(self, ctx, params=()):
        super().__init__(ctx, probe_name='regulator_rig', period=0.005)
        pub = self.probe.create_publisher
        self.clock_pub = pub(Clock, '/clock', CLOCK_QOS)
        self.gait_pub = pub(JointTrajectory, 'gait', LATCHED_QOS)
        self.target_pub = pub(TwistStamped, 'gait_target', LATCHED_QOS)
        self.odom_pub = pub(Odometry, 'odom', 10)
        self.now = NS
        overrides = [Parameter('use_sim_time', value=True), Parameter('scenario', value='leech'),
                     Parameter('transition_time', value=0.5)] + [
            Parameter(k, value=v) for k, v in params]
        self.osc = self.add(CpgOscillator(context=ctx, parameter_overrides=overrides))
        self.clock_pub.publish(Clock(clock=time_msg(self.now)))
        assert self.spin_until(lambda: self.osc.get_clock().now().nanoseconds >= self.now, 5)

    def publish_target(self, stamp, vx, wz):
        msg = TwistStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
        msg.header.frame_id = 'base_link'
        msg.twist.linear.x, msg.twist.angular.z = vx, wz
        self.target_pub.publish(msg)

    def odom(self):
        t = self.now * 1e-9
        msg = Odometry()
        msg.header.stamp = time_msg(self.now)
        msg.header.frame_id, msg.child_frame_id = 'odom', 'base_link'
        msg.pose.pose.position.x = -SPEED * t          # heading pi: forward is -x in odom
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = 1.0, 0.0
        msg.twist.twist.linear.x = SPEED
        self.odom_pub.publish(msg)

    def advance(self, seconds, odom=True):
        for _ in range(int(round(seconds * NS / TICK))):
            self.now += TICK
            self.clock_pub.publish(Clock(clock=time_msg(self.now)))
            if odom:
                self.odom()
            count = self.osc.regulator.values()['odom_received']
            assert self.spin_until(lambda: self.osc.get_clock().now().nanoseconds >= self.now
                                   and (not odom or self.osc.regulator.values()[
                                       'odom_received'] > count), 5)


@pytest.fixture
def rig(ros_context):
    made = []

    def make(params=()):
        made.append(Rig(ros_context, params))
        return made[-1]
    yield make
    for r in made:
        r.close()


def test_target_matched_by_stamp_regulates_and_dropout_holds(rig, gait):
    r = rig([('regulator.transition_hold', 1.0)])
    stamp = time_msg(GAIT_STAMP[0] * NS + GAIT_STAMP[1])
    r.publish_target((9, 0), 0.5, 0.0)                 # another gait's target: not used
    r.gait_pub.publish(gait_to_trajectory(gait, 64, stamp))
    assert r.spin_until(lambda: r.osc.cpg is not None, 5)
    r.advance(0.2)
    assert r.osc.regulator.values()['regulator_state'] == 'no_target'
    r.publish_target(GAIT_STAMP, 0.157, 0.0)
    assert r.spin_until(lambda: r.osc.regulator.values()['speed_target'] == 0.157, 5)
    r.advance(0.5 + 0.35)                               # the fade-in, then one period
    values = r.osc.diagnostics()[2]
    assert values['regulator_state'] == 'regulating', values
    assert values['regulator_updates'] == 1, values
    assert values['speed_measured'] == pytest.approx(SPEED, rel=1e-3)
    first = (0.157 / SPEED) ** 0.8
    assert values['frequency_scale'] == pytest.approx(first, rel=1e-6)
    assert r.osc.cpg.regulation[0] == pytest.approx(first, rel=1e-6)
    # Odometry stops: after regulator.odom_timeout (0.5 s) the trims hold and it says so.
    held = r.osc.cpg.regulation[0]
    r.advance(0.7, odom=False)
    values = r.osc.diagnostics()[2]
    assert values['regulator_state'] == 'odom_dropout' and values['odom_dropouts'] == 1
    assert r.osc.cpg.regulation[0] == held
    assert math.isfinite(values['yaw_rate_measured'])


def test_disabled_by_parameter(rig, gait):
    r = rig([('regulator.enabled', False)])
    stamp = time_msg(GAIT_STAMP[0] * NS + GAIT_STAMP[1])
    r.publish_target(GAIT_STAMP, 0.157, 0.0)
    r.gait_pub.publish(gait_to_trajectory(gait, 64, stamp))
    assert r.spin_until(lambda: r.osc.cpg is not None, 5)
    r.advance(1.0)
    values = r.osc.diagnostics()[2]
    assert values['regulator_state'] == 'off' and values['frequency_scale'] == 1.0
    assert r.osc.cpg.regulation[0] == 1.0
    result = r.set_params({'regulator.speed_gain': 2.0})
    assert not result.successful


def test_frequency_max_caps_the_streamed_frequency(rig, gait):
    # The hand-made odometry is 24 % slow: the first correction, (0.157 / 0.12) ** 0.8 =
    # 1.24, would stream 27.3 rad/s; regulator.frequency_max 24 rad/s holds it there.
    r = rig([('regulator.transition_hold', 1.0), ('regulator.frequency_max', 24.0)])
    stamp = time_msg(GAIT_STAMP[0] * NS + GAIT_STAMP[1])
    r.publish_target(GAIT_STAMP, 0.157, 0.0)
    r.gait_pub.publish(gait_to_trajectory(gait, 64, stamp))
    assert r.spin_until(lambda: r.osc.cpg is not None, 5)
    r.advance(0.5 + 0.35)
    values = r.osc.diagnostics()[2]
    assert values['regulator_updates'] == 1, values
    assert (0.157 / SPEED) ** 0.8 * gait.omega > 27.0
    assert r.osc.cpg.regulation[0] * gait.omega == pytest.approx(24.0, rel=1e-9)
    assert r.set_params({'regulator.frequency_max': -1.0}).successful is False
    assert r.osc.get_parameter('regulator.frequency_max').value == 24.0
