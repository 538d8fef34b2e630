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
plant_sim's body_markers / path / head_path and gait_planner's gait_markers, in-process.

Each published body is compared with the forward kinematics of the state published at the
same stamp: joint_states carries phi = B^T theta, which for the leech (B the joint
differences) fixes theta up to its mean; odom carries the centre of mass w.  The strip's
segments must have the link lengths 2 l_i, their directions must give back phi, and the
mass-weighted mean of the link centres must be w (definition (2.3)); tolerances are
round-off of ~20 additions of numbers of order 1 (1e-9 m, 1e-9 rad).
"""

from pathlib import Path

from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
import numpy as np
import pytest

pytest.importorskip('visualization_msgs')

from rclpy.parameter import Parameter  # noqa: E402
from rectifier_ros.nodes.plant_sim import PlantSim  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402
from rectifier_ros.testing.harness import NodeHarness  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

NS = 1_000_000_000


def stamp_ns(msg):
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


@pytest.fixture(scope='module')
def leech_bundle():
    return load_scenario('leech').bundle


@pytest.fixture(scope='module')
def leech_gait():
    return load_scenario('leech').plan(frequency=22.0).gait.scaled(amplitude_scale=0.25)


@pytest.fixture
def plant(ros_context, leech_bundle):
    made = []

    def make(gait, **params):
        params.setdefault('real_time_factor', 0.0)
        params.setdefault('publish_clock', True)
        node = PlantSim(bundle_loader=lambda name: leech_bundle, context=ros_context,
                        parameter_overrides=[Parameter('scenario', value='leech')]
                        + [Parameter(k, value=v) for k, v in params.items()])
        h = NodeHarness(ros_context, [node], probe_namespace='/')
        h.markers = h.subscribe('body_markers', MarkerArray, 1000)
        h.paths = h.subscribe('path', PathMsg, 1000)
        h.heads = h.subscribe('head_path', PathMsg, 1000)
        h.states = h.subscribe('joint_states', JointState, 1000)
        h.odoms = h.subscribe('odom', Odometry, 1000)
        h.commands = h.probe.create_publisher(JointState, 'joint_commands', 10)
        h.gait = gait
        made.append(h)
        return h
    yield make
    for h in made:
        h.close()


def drive(h, until):
    """Answer each state with the planned gait's torques (a quarter of them) at its time."""
    names = list(h.node._cfg.names)

    def answer(msg):
        cmd = JointState(name=names)
        cmd.header.stamp = msg.header.stamp
        cmd.effort = np.asarray(h.gait.sample(stamp_ns(msg) / NS)['u']).reshape(-1).tolist()
        h.commands.publish(cmd)
    h.probe.create_subscription(JointState, 'joint_states', answer, 100)
    assert h.spin_until(lambda: h.odoms and stamp_ns(h.odoms[-1]) >= until * NS, 60.0)


def check_body(chain, B, strip, state, odom, frame_offset=(0.0, 0.0)):
    pts = np.array([[p.x, p.y, p.z] for p in strip.points])
    assert np.all(pts[:, 2] == 0.0)
    xy = pts[:, :2] + np.asarray(frame_offset)
    seg = np.diff(xy, axis=0)
    np.testing.assert_allclose(np.linalg.norm(seg, axis=1), 2 * chain.half_lengths,
                               rtol=1e-9)
    angles = np.arctan2(seg[:, 1], seg[:, 0])
    phi = np.angle(np.exp(1j * (B.T @ angles)))
    np.testing.assert_allclose(np.angle(np.exp(1j * (phi - np.asarray(state.position)))),
                               0.0, atol=1e-9)
    centres = 0.5 * (xy[:-1] + xy[1:])
    com = [odom.pose.pose.position.x, odom.pose.pose.position.y]
    np.testing.assert_allclose(chain.masses @ centres / chain.masses.sum(), com, atol=1e-9)
    return xy


def test_body_markers_are_the_forward_kinematics_of_the_published_state(
        plant, leech_bundle, leech_gait):
    h = plant(leech_gait, marker_rate=25.0, path_rate=0.0)
    drive(h, until=0.6)
    chain, B = leech_bundle.extras['chain'], h.node._cfg.plant.B
    states = {stamp_ns(m): m for m in h.states}
    odoms = {stamp_ns(m): m for m in h.odoms}
    assert h.markers and not h.paths and not h.heads      # path_rate 0: no path at all
    stamps = [stamp_ns(m.markers[0]) for m in h.markers]
    # 25 Hz of simulated time on a 100 Hz state stream: every fourth state.
    assert np.all(np.diff(stamps) == NS // 25)
    moved = 0.0
    for msg in h.markers:
        strip, head = msg.markers
        assert (strip.type, head.type) == (Marker.LINE_STRIP, Marker.SPHERE)
        t = stamp_ns(strip)
        assert stamp_ns(head) == t and strip.header.frame_id == 'odom'
        xy = check_body(chain, B, strip, states[t], odoms[t])
        assert [head.pose.position.x, head.pose.position.y] == list(xy[0])
        moved = max(moved, np.ptp(np.diff(xy, axis=0)[:, 1]))
    assert moved > 1e-3                                   # the body did bend


def test_base_link_markers_put_the_centre_of_mass_at_the_origin(plant, leech_bundle, leech_gait):
    h = plant(leech_gait, marker_rate=50.0, path_rate=0.0, marker_frame='base_link')
    drive(h, until=0.3)
    chain, B = leech_bundle.extras['chain'], h.node._cfg.plant.B
    states = {stamp_ns(m): m for m in h.states}
    odoms = {stamp_ns(m): m for m in h.odoms}
    for msg in h.markers:
        strip = msg.markers[0]
        assert strip.header.frame_id == 'base_link'
        odom = odoms[stamp_ns(strip)]
        check_body(chain, B, strip, states[stamp_ns(strip)], odom,
                   (odom.pose.pose.position.x, odom.pose.pose.position.y))


def test_paths_grow_to_their_bound_with_the_state_stamps(plant, leech_bundle, leech_gait):
    h = plant(leech_gait, marker_rate=0.0, path_rate=20.0, path_length=7)
    drive(h, until=0.8)
    assert not h.markers                                  # marker_rate 0: none
    odoms = {stamp_ns(m): m for m in h.odoms}
    chain = leech_bundle.extras['chain']
    assert len(h.paths) == len(h.heads) >= 15
    for k, (path, head) in enumerate(zip(h.paths, h.heads)):
        assert len(path.poses) == len(head.poses) == min(k + 1, 7)
        stamps = [stamp_ns(p) for p in path.poses]
        assert stamps == [stamp_ns(p) for p in head.poses]
        assert stamp_ns(path) == stamps[-1] and np.all(np.diff(stamps) == NS // 20)
        assert path.header.frame_id == 'odom' and path.poses[0].header.frame_id == 'odom'
        for pose, hp in zip(path.poses, head.poses):
            odom = odoms[stamp_ns(pose)]
            com = np.array([odom.pose.pose.position.x, odom.pose.pose.position.y])
            assert [pose.pose.position.x, pose.pose.position.y] == list(com)
            # the head lies on the body, at most its length from the centre of mass
            hxy = np.array([hp.pose.position.x, hp.pose.position.y])
            assert 0.0 < np.linalg.norm(hxy - com) <= chain.length
    prev = [stamp_ns(p) for p in h.paths[-2].poses]
    last = [stamp_ns(p) for p in h.paths[-1].poses]
    assert last[:-1] == prev[1:]                          # the oldest dropped first


def test_gait_markers_latch_the_body_envelope_of_each_gait(planner):
    from rectifier_ros.models.body_points import gait_shapes
    from rectifier_ros.nodes.gait_planner import ENVELOPE_PHASES
    config = Path(__file__).resolve().parent.parent / 'config'
    h = planner(params_file=config / 'leech.yaml', cli=['-p', 'plan_on_start:=false'])
    gaits = h.subscribe()
    ok, _ = h.call_plan()
    assert ok and h.spin_until(lambda: gaits, 10.0)
    envelopes = h.subscribe('/gait_markers', MarkerArray)    # after the publication: latched
    assert h.spin_until(lambda: envelopes, 10.0)
    msg = envelopes[-1]
    chain = h.node._config.scenario.bundle.extras['chain']
    shapes = gait_shapes(chain, h.node.gait, count=ENVELOPE_PHASES)
    assert [m.id for m in msg.markers] == list(range(ENVELOPE_PHASES))
    for m, shape in zip(msg.markers, shapes):
        assert m.type == Marker.LINE_STRIP and m.header.frame_id == 'base_link'
        assert stamp_ns(m) == stamp_ns(gaits[-1])
        np.testing.assert_array_equal([[p.x, p.y] for p in m.points], shape)
    # a family without body points (the SMR) publishes no envelope
    smr = planner(params_file=config / 'smr.yaml', cli=['-p', 'plan_on_start:=false'],
                  namespace='/smr')
    none = smr.subscribe('/smr/gait_markers', MarkerArray)
    assert smr.call_plan()[0]
    smr.spin_for(0.5)
    assert none == []


def test_the_rviz_configuration_shows_the_published_topics():
    import yaml
    root = Path(__file__).resolve().parent.parent
    config = yaml.safe_load((root / 'rviz' / 'rectifier.rviz').read_text())

    def topics(node):
        if isinstance(node, dict):
            if isinstance(node.get('Topic'), dict):
                yield node['Class'], node['Topic']['Value']
            for value in node.values():
                yield from topics(value)
        elif isinstance(node, list):
            for value in node:
                yield from topics(value)
    shown = set(topics(config))
    assert {('rviz_default_plugins/MarkerArray', 'body_markers'),
            ('rviz_default_plugins/MarkerArray', 'gait_markers'),
            ('rviz_default_plugins/Path', 'path'),
            ('rviz_default_plugins/Path', 'head_path')} <= shown


def test_batoid_wings_are_the_grids_of_the_bilinear_shape(ros_context):
    # The batoid has no nonlinear plant: its bilinear state theta gives the joint heights
    # (body_points.wing_points, body axes x right, y forward, z up); base_link is the body
    # with x forward, y left, so a body point (x, y, z) is (y, -x, z) in base_link, and in
    # odom the grid sits at the odometry position.
    import rclpy
    from rectifier_ros.core.plant import BilinearPlant
    from rectifier_ros.models.body_points import wing_points
    from rectifier_ros.models.odometry import BaseLinkOdometry
    from rectifier_ros.nodes.plant_display import PlantDisplay
    scenario = load_scenario('wing_high_aspect')
    bundle, plant = scenario.bundle, BilinearPlant(scenario.bundle.bilinear)
    theta = scenario.plan(objective='curvature_rate').gait.sample(0.01)['theta']
    w = np.array([0.01, 0.2, -0.03])[:plant.p]
    odometry = BaseLinkOdometry(bundle, plant)
    state = odometry.update(0.0, theta, np.zeros_like(theta), w, np.zeros(plant.p))
    body_w = dict(zip(bundle.info['axes'], w))
    np.testing.assert_array_equal(state.position, [body_w.get('y', 0.0), -body_w.get('x', 0.0),
                                                   body_w.get('z', 0.0)])
    node = rclpy.create_node('display_probe', context=ros_context)
    try:
        for frame, offset in (('odom', state.position), ('base_link', np.zeros(3))):
            display = PlantDisplay(node)
            display.configure(bundle, plant, {'marker_rate': 30.0, 'marker_frame': frame,
                                              'path_rate': 5.0, 'path_length': 10},
                              ('odom', 'base_link'), odometry)
            points, positions = display.body_points(theta, w, state)
            display._markers.write(points, positions, 3 * NS)
            msg = display._markers.message()
            assert [(m.ns, m.id, m.type) for m in msg.markers] == [
                ('wing', 0, Marker.POINTS), ('wing', 1, Marker.POINTS)]
            for m, want in zip(msg.markers, wing_points(bundle, theta)):
                assert m.header.frame_id == frame and stamp_ns(m) == 3 * NS
                base = np.column_stack((want[:, 1], -want[:, 0], want[:, 2]))
                np.testing.assert_array_equal([[p.x, p.y, p.z] for p in m.points],
                                              base + offset)
    finally:
        node.destroy_node()


def test_display_parameters_change_at_run_time(plant, leech_gait):
    h = plant(leech_gait, marker_rate=0.0, path_rate=0.0, path_length=3)
    drive(h, until=0.2)
    assert not h.markers and not h.paths
    result = h.node.set_parameters([Parameter('marker_frame', value='map')])[0]
    assert not result.successful and 'marker_frame must be one of' in result.reason
    assert h.set_params({'marker_rate': 20.0, 'path_rate': 10.0}).successful
    assert h.spin_until(lambda: len(h.paths) >= 5 and len(h.markers) >= 5, 30.0)
    assert [len(p.poses) for p in h.paths[:5]] == [1, 2, 3, 3, 3]
    assert h.markers[-1].markers[0].header.frame_id == 'odom'
