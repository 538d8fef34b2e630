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
plant_sim's odom and /tf against REP 103 / 105, in-process, end to end through the topics.

* A forward command (base_link ``linear.x > 0``, converted to the model's speed by
  models/base_link.py: the leech's head-first ``speed < 0``) moves base_link along +x in
  odom, with ``twist.linear.x > 0``.
* A positive yaw rate (the turning gait of models/link_chain/turning.py for
  ``angular.z > 0``) turns base_link counter-clockwise: the odom yaw increases.
* The transform odom -> base_link equals the odom pose at the same stamp.
* The twist in base_link axes is the derivative of the odom pose turned into base_link
  axes: central differences over the published poses, within the bound their truncation
  error allows (stated at the check).
"""

import math

from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rectifier_ros.models.base_link import base_link_axes
from rectifier_ros.models.link_chain.body_frame import BodyFramePlant
from rectifier_ros.models.link_chain.turning import plan_turn
from rectifier_ros.nodes import odom_tf
from rectifier_ros.nodes.plant_sim import PlantSim
from rectifier_ros.scenarios import load_scenario
from rectifier_ros.testing.harness import NodeHarness
from sensor_msgs.msg import JointState

NS = 1_000_000_000
#: Forward speed commanded in base_link (m/s): the leech scenario's speed.
FORWARD = 0.157


def stamp_ns(msg):
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


class Recorder:
    """Stands in for the /tf publisher where tf2_msgs is not installed: keeps the messages."""

    def __init__(self):
        self.messages = []

    def publish(self, msg):
        self.messages.append(msg)


@pytest.fixture(scope='module')
def leech():
    return load_scenario('leech')


@pytest.fixture
def plant(ros_context):
    made = []

    def make(bundle, **params):
        params.setdefault('real_time_factor', 0.0)
        params.setdefault('publish_clock', True)
        node = PlantSim(bundle_loader=lambda name: bundle, context=ros_context,
                        parameter_overrides=[Parameter('scenario', value='leech')]
                        + [Parameter(k, value=v) for k, v in params.items()])
        h = NodeHarness(ros_context, [node], probe_namespace='/')
        h.odoms = h.subscribe('odom', Odometry, 1000)
        h.commands = h.probe.create_publisher(JointState, 'joint_commands', 10)
        if odom_tf.TF_AVAILABLE:
            h.tfs = h.subscribe('/tf', odom_tf.TFMessage, 1000)
        elif not params.get('publish_tf', True):
            h.tfs = []
        else:
            recorder = Recorder()
            node._odom_tf.tf_publisher = recorder
            node._odom_tf.tf_message = list
            h.tfs = recorder.messages
        made.append(h)
        return h
    yield make
    for h in made:
        h.close()


def drive(h, gait, field, until):
    """Answer each joint state with the gait at its stamp (efforts or positions)."""
    names = list(h.node._cfg.names)

    def answer(msg):
        sample = gait.sample(stamp_ns(msg) / NS)
        cmd = JointState(name=names)
        cmd.header.stamp = msg.header.stamp
        if field == 'effort':
            cmd.effort = np.asarray(sample['u']).reshape(-1).tolist()
        else:
            cmd.position = np.asarray(sample['phi']).reshape(-1).tolist()
            cmd.velocity = np.asarray(sample['phi_dot']).reshape(-1).tolist()
        h.commands.publish(cmd)
    h.probe.create_subscription(JointState, 'joint_states', answer, 100)
    assert h.spin_until(lambda: h.odoms and stamp_ns(h.odoms[-1]) >= until * NS, 120.0)


def poses(odoms):
    """Arrays t, x, y, yaw (unwrapped), vx, vy, wz of a list of odom messages."""
    t = np.array([stamp_ns(m) for m in odoms]) / NS
    x = np.array([m.pose.pose.position.x for m in odoms])
    y = np.array([m.pose.pose.position.y for m in odoms])
    yaw = np.unwrap([yaw_of(m.pose.pose.orientation) for m in odoms])
    tw = [m.twist.twist for m in odoms]
    return (t, x, y, yaw, np.array([v.linear.x for v in tw]), np.array([v.linear.y for v in tw]),
            np.array([v.angular.z for v in tw]))


def check_tf_is_odom(h):
    """Every transform equals the odom message of its stamp (same numbers, same frames)."""
    odoms = {stamp_ns(m): m for m in h.odoms}
    transforms = [tf for msg in h.tfs for tf in (msg if isinstance(msg, list)
                                                 else msg.transforms)]
    assert len(transforms) >= 0.9 * len(h.odoms) > 0
    matched = 0
    for tf in transforms:
        odom = odoms.get(stamp_ns(tf))
        if odom is None:              # published before the probe's first odom arrived
            continue
        matched += 1
        assert tf.header.frame_id == odom.header.frame_id == 'odom'
        assert tf.child_frame_id == odom.child_frame_id == 'base_link'
        p, r = odom.pose.pose.position, odom.pose.pose.orientation
        t, q = tf.transform.translation, tf.transform.rotation
        assert (t.x, t.y, t.z) == (p.x, p.y, p.z)
        assert (q.x, q.y, q.z, q.w) == (r.x, r.y, r.z, r.w)
    assert matched >= 0.9 * len(h.odoms)


def check_twist_is_the_pose_derivative(odoms):
    """
    Central differences of the odom pose, turned by -yaw, against the published twist.

    The central difference of a smooth signal f over step dt is f' + dt^2 f'''/6 + ...;
    with f''' estimated from the published twist itself (second differences of the
    velocity) the bound is dt^2/6 max|f'''|, doubled for the estimate's own error, plus
    1e-9 for rounding.  A twist in the wrong axes or sign is off by the speed itself.
    """
    t, x, y, yaw, vx, vy, wz = poses(odoms)
    dt = np.diff(t)
    assert np.allclose(dt, dt[0], rtol=1e-6)
    dt = dt[0]
    dx, dy, dyaw = ((f[2:] - f[:-2]) / (2 * dt) for f in (x, y, yaw))
    c, s = np.cos(yaw[1:-1]), np.sin(yaw[1:-1])
    fd = {'vx': c * dx + s * dy, 'vy': -s * dx + c * dy, 'wz': dyaw}
    # world-frame velocity and yaw rate, whose third derivatives bound the truncation
    wx, wy = np.cos(yaw) * vx - np.sin(yaw) * vy, np.sin(yaw) * vx + np.cos(yaw) * vy
    for name, published, world in (('vx', vx, (wx, wy)), ('vy', vy, (wx, wy)),
                                   ('wz', wz, (wz,))):
        third = max(np.max(np.abs(np.diff(f, 2))) / dt ** 2 for f in world)
        bound = 2 * dt ** 2 / 6 * third + 1e-9
        err = np.max(np.abs(fd[name] - published[1:-1]))
        print(f'twist {name}: central difference off by {err:.3g} (bound {bound:.3g})')
        assert err <= bound, (name, err, bound)
    return float(np.max(np.abs(vx)))


def test_forward_moves_base_link_along_plus_x_in_odom(plant, leech):
    # linear.x = +0.157 in base_link is the leech's head-first speed -0.157 (alpha = pi);
    # the gait planned for it, streamed as joint angles into the nonlinear world-frame
    # plant (2.3) behind its joint servo (the heading is free).  The nonlinear chain swims
    # at ~77 % of the bilinear plan (docs/steering.md: -0.1213 of -0.157 m/s).
    axes = base_link_axes(leech.bundle)
    speed = axes.model_from_twist(FORWARD, 0.0, 0.0)[0]
    assert speed == -FORWARD
    gait = leech.plan(speed=speed).gait
    h = plant(leech.bundle, dynamics='nonlinear', input_mode='shape')
    drive(h, gait, 'position', until=2.0)
    t, x, y, yaw, vx, vy, wz = poses(h.odoms)
    late = t >= 1.0
    assert t[0] < 0.05 and abs(x[0]) < 1e-3          # base_link starts at the odom origin
    dx = (x[late][-1] - x[late][0]) / (t[late][-1] - t[late][0])
    print(f'forward: odom x speed {dx:.4f} m/s, mean twist.linear.x {np.mean(vx[late]):.4f}, '
          f'max |yaw| {np.max(np.abs(yaw)):.4f} rad')
    assert 0.5 * FORWARD < dx < 1.1 * FORWARD, dx
    # the mean forward twist is the mean speed along +x: the heading stays near 0
    assert np.max(np.abs(yaw)) < 0.1
    assert np.mean(vx[late]) == pytest.approx(dx, rel=0.1)
    assert abs(np.mean(vy[late])) < 0.1 * FORWARD
    check_tf_is_odom(h)
    assert check_twist_is_the_pose_derivative(h.odoms) > 0.5 * FORWARD


@pytest.mark.parametrize('yaw_rate', [0.5, -0.5])
def test_a_positive_yaw_rate_turns_counter_clockwise(plant, leech, yaw_rate):
    # The turning gait for (linear.x, angular.z) = (0.157, yaw_rate), converted to the
    # model's (speed, yaw rate) = (-0.157, yaw_rate), streamed as joint angles (they carry
    # the curved posture) into the nonlinear body-frame plant (shape prescribed, l = n).
    # The bilinear prediction is optimistic on the nonlinear chain (docs/steering.md: 58 %
    # of the target at -0.5 rad/s); the sign is what is tested, with a third of the rate.
    bundle = load_scenario('leech', {'frame': 'body'}).bundle     # l = n: exact shape
    axes = base_link_axes(bundle)
    speed, _, model_yaw = axes.model_from_twist(FORWARD, 0.0, yaw_rate)
    assert (speed, model_yaw) == (-FORWARD, yaw_rate)
    chain = bundle.extras['chain']
    turn = plan_turn(chain, np.array(bundle.info['eta']), speed, model_yaw,
                     leech.solve_kwargs(), actuated_joints=bundle.info['actuated_joints'],
                     actuator_names=bundle.bilinear.actuator_names)
    assert turn.yaw_rate_predicted == pytest.approx(yaw_rate, rel=1e-3)
    h = plant(bundle, dynamics='nonlinear', input_mode='shape')
    assert h.node._cfg.exact and isinstance(h.node._cfg.plant, BodyFramePlant)
    drive(h, turn.result.gait, 'position', until=3.0)
    t, x, y, yaw, vx, vy, wz = poses(h.odoms)
    late = t >= 1.0
    rate = (yaw[late][-1] - yaw[late][0]) / (t[late][-1] - t[late][0])
    print(f'turn {yaw_rate:+}: odom yaw rate {rate:+.4f} rad/s, mean angular.z '
          f'{np.mean(wz[late]):+.4f}, mean linear.x {np.mean(vx[late]):.4f} m/s')
    assert math.copysign(1.0, rate) == math.copysign(1.0, yaw_rate)
    assert abs(rate) > abs(yaw_rate) / 3, rate
    assert np.mean(wz[late]) == pytest.approx(rate, rel=0.05)
    # forward: along base_link +x, whatever the heading
    heading_speed = np.mean(np.cos(yaw[late]) * np.gradient(x, t)[late]
                            + np.sin(yaw[late]) * np.gradient(y, t)[late])
    assert heading_speed > 0.3 * FORWARD and np.mean(vx[late]) > 0.3 * FORWARD
    check_tf_is_odom(h)
    check_twist_is_the_pose_derivative(h.odoms)


def test_base_link_body_markers_sit_where_the_transform_puts_base_link(plant, leech):
    # marker_frame base_link: the body drawn relative to the pose odom and /tf carry.  Its
    # mass-weighted link centres are at the origin, and its heading (the heading weights
    # w_h of docs/steering.md over the link directions, which point from head to tail)
    # is pi: base_link x from tail to head.  A marker frame turned by any other angle
    # than the TF's yaw fails the second check by that angle.  Tolerance 1e-9 (rounding
    # of ~20 additions of order-1 numbers).
    from rectifier_ros.models.link_chain.body_frame import BodyFrame
    from visualization_msgs.msg import MarkerArray
    bundle = leech.bundle
    chain = bundle.extras['chain']
    weights = BodyFrame(chain, bundle.info['eta']).heading_weights
    gait = leech.plan(speed=-FORWARD).gait
    h = plant(bundle, dynamics='nonlinear', input_mode='shape', marker_rate=20.0,
              marker_frame='base_link')
    markers = h.subscribe('body_markers', MarkerArray, 1000)
    drive(h, gait, 'position', until=1.5)
    odoms = {stamp_ns(m): m for m in h.odoms}
    turned = 0.0
    checked = 0
    for msg in markers:
        strip = msg.markers[0]
        assert strip.header.frame_id == 'base_link'
        odom = odoms.get(stamp_ns(strip))
        if odom is None:
            continue
        checked += 1
        pts = np.array([[p.x, p.y] for p in strip.points])
        seg = np.diff(pts, axis=0)
        centres = 0.5 * (pts[:-1] + pts[1:])
        np.testing.assert_allclose(chain.masses @ centres / chain.masses.sum(), 0.0,
                                   atol=1e-9)
        angles = np.angle(-(seg[:, 0] + 1j * seg[:, 1]))    # tail -> head, near 0
        assert weights @ angles == pytest.approx(0.0, abs=1e-9)
        turned = max(turned, abs(yaw_of(odom.pose.pose.orientation)))
    assert checked >= 20 and turned > 1e-3      # the body did turn in odom meanwhile


def test_publish_tf_false_publishes_no_transform(plant, leech):
    h = plant(leech.bundle, publish_tf=False)
    assert h.node._odom_tf.tf_publisher is None
    assert h.spin_until(lambda: len(h.odoms) >= 5, 30.0)
    assert h.node.statistics()['tf'] == 'off'
    assert h.set_params({'publish_tf': True}).successful
    assert h.node.statistics()['tf'] == ('published' if odom_tf.TF_AVAILABLE else
                                         'unavailable (tf2_msgs not installed)')


def test_reset_puts_base_link_back_at_the_odom_origin(plant, leech):
    from std_srvs.srv import Trigger
    gait = leech.plan(speed=-FORWARD).gait
    h = plant(leech.bundle)
    drive(h, gait, 'effort', until=0.5)
    assert h.odoms[-1].pose.pose.position.x > 0.01
    count = len(h.odoms)
    assert h.call(Trigger, 'plant_sim/reset').success
    assert h.spin_until(lambda: any(stamp_ns(m) == 0 for m in h.odoms[count:]), 10.0)
    first = next(m for m in h.odoms[count:] if stamp_ns(m) == 0)
    p, q = first.pose.pose.position, first.pose.pose.orientation
    assert (p.x, p.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)


def test_the_disk_turns_clockwise_at_a_positive_speed(plant):
    # smr (3.9): base_link is the disk, its yaw rate -varpi (models/base_link.py).  The
    # optimal orbit for speed +1 (a circle of radius r) streamed as the mass position
    # (B = I: shape exact, engaged over engage_time 0.5 s); the disk spins up towards the
    # speed with time constant tau = J / (a + c r^2), so from 3.5 s on it turns clockwise at
    # no less than 1 - exp(-(3.5 - 0.5) / tau) of it (2 % below for the engage's blend).
    smr = load_scenario('smr')
    gait = smr.plan(speed=1.0).gait
    params = smr.model_parameters
    r = float(np.abs(gait.phi_hat[0]))
    assert np.abs(gait.phi_hat[1]) == pytest.approx(r)              # a circle (Lemma 4)
    tau = params['disk_inertia'] / (params['bearing_friction'] + params['friction'] * r ** 2)
    floor = 1.0 - math.exp(-(3.5 - 0.5) / tau) - 0.02
    h = plant(smr.bundle, input_mode='shape')
    assert h.node._cfg.exact
    drive(h, gait, 'position', until=4.0)
    t, x, y, yaw, vx, vy, wz = poses(h.odoms)
    late = t >= 3.5
    print(f'disk: odom yaw rate {np.mean(wz[late]):+.4f} rad/s at speed +1 '
          f'(floor {floor:.3f}, tau {tau:.3f} s)')
    assert np.all(x == 0.0) and np.all(y == 0.0) and np.all(vx == 0.0)
    assert -1.0 < np.mean(wz[late]) < -floor
    assert yaw[-1] < -1.0
    check_tf_is_odom(h)
    check_twist_is_the_pose_derivative(h.odoms)
