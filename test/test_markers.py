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
Marker and path messages of nodes/markers.py against the link chain's geometry.

The forward kinematics is checked independently of ``LinkChain.link_positions``: link i
runs from point i to point i + 1 with length 2 l_i along its angle theta_i, and the
mass-weighted mean of the link centres is the centre of mass w (the definition of w in
(2.3)).  The markers must carry exactly those points, in the frame and with the stamp given.
"""

import math

import numpy as np
import pytest

pytest.importorskip('visualization_msgs')

from rectifier_ros.models.body_points import gait_shapes  # noqa: E402
from rectifier_ros.models.body_points import wing_points, wing_triangles  # noqa: E402
from rectifier_ros.nodes import markers  # noqa: E402
from visualization_msgs.msg import Marker  # noqa: E402

NS = 1_000_000_000


@pytest.fixture(scope='module')
def leech():
    from rectifier_ros.scenarios import load_scenario
    scenario = load_scenario('leech')
    result = scenario.plan(objective='power')
    assert result.status == 'ok'
    return scenario.bundle.nonlinear, result.gait


def marker_xyz(marker):
    return np.array([[p.x, p.y, p.z] for p in marker.points])


def check_chain_geometry(chain, theta, w, points):
    seg = np.diff(points, axis=0)
    np.testing.assert_allclose(np.linalg.norm(seg, axis=1), 2 * chain.half_lengths, rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(seg[:, 1], seg[:, 0]),
                               np.angle(np.exp(1j * np.asarray(theta))), atol=1e-12)
    centres = 0.5 * (points[:-1] + points[1:])
    np.testing.assert_allclose(chain.masses @ centres / chain.masses.sum(), w, atol=1e-15)


def test_body_markers_carry_the_forward_kinematics_of_the_plant_state(leech):
    plant, _ = leech
    rng = np.random.default_rng(4)
    x = plant.initial_state(theta=rng.normal(0.0, 0.6, plant.n), w=(0.03, -0.02))
    theta, _, w, _ = plant.split(x)
    points = plant.link_positions(theta, w)
    check_chain_geometry(plant.chain, theta, w, points)
    stamp = 12 * NS + 345
    msg = markers.body_markers(points, stamp, frame_id='odom')
    strip, head = msg.markers
    assert (strip.type, head.type) == (Marker.LINE_STRIP, Marker.SPHERE)
    assert (strip.ns, strip.id, head.id) == ('body', 0, 1)
    for m in msg.markers:
        assert m.header.frame_id == 'odom'
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (12, 345)
        assert m.action == Marker.ADD and m.pose.orientation.w == 1.0
    xyz = marker_xyz(strip)
    assert xyz.shape == (plant.n + 1, 3)
    np.testing.assert_array_equal(xyz[:, :2], points)
    assert np.all(xyz[:, 2] == 0.0)
    head_xy = [head.pose.position.x, head.pose.position.y]
    np.testing.assert_array_equal(head_xy, points[0])
    length = plant.chain.length
    assert strip.scale.x == pytest.approx(0.01 * length, rel=1e-12)
    assert head.scale.x == head.scale.y == head.scale.z == pytest.approx(0.04 * length)


def test_the_streaming_writer_equals_a_fresh_message(leech):
    plant, _ = leech
    writer = markers.BodyMarkerWriter(frame_id='odom')
    rng = np.random.default_rng(5)
    for k in range(3):
        theta = rng.normal(0.0, 0.5, plant.n)
        w = rng.normal(0.0, 0.1, 2)
        points = plant.link_positions(theta, w)
        got = writer.write(points, (k + 1) * NS + 7)
        want = markers.body_markers(points, (k + 1) * NS + 7, frame_id='odom')
        for g, m in zip(got.markers, want.markers):  # widths: from the first body's length
            assert g.scale.x == pytest.approx(m.scale.x, rel=1e-12)
            m.scale = g.scale
        assert got == want
    assert writer.write(points[:5], NS).markers[0].points.__len__() == 5  # a new body size


def test_base_link_frame_puts_the_centre_of_mass_at_the_origin(leech):
    plant, _ = leech
    theta = np.linspace(0.3, -0.4, plant.n) + 1.0
    w = np.array([0.5, -0.2])
    points = plant.link_positions(theta, w)
    yaw = 1.0
    local = markers.to_frame(points, w, yaw)
    check_chain_geometry(plant.chain, theta - yaw, np.zeros(2), local)
    np.testing.assert_allclose(markers.to_frame(w[None], w, yaw), [[0.0, 0.0]], atol=0)


def test_gait_envelope_is_the_body_at_equally_spaced_phases(leech):
    plant, gait = leech
    shapes = gait_shapes(plant.chain, gait, count=4)
    assert shapes.shape == (4, plant.n + 1, 2)
    for k, shape in enumerate(shapes):
        theta = gait.sample(k * gait.period / 4)['theta']
        check_chain_geometry(plant.chain, theta, np.zeros(2), shape)
    msg = markers.envelope_markers(shapes, 7 * NS, frame_id='base_link')
    assert [m.id for m in msg.markers] == [0, 1, 2, 3]
    alphas = [m.color.a for m in msg.markers]
    assert alphas[0] == pytest.approx(1.0) and alphas[-1] == pytest.approx(1.0 / 3.0)
    assert all(a > b for a, b in zip(alphas, alphas[1:]))
    for m, shape in zip(msg.markers, shapes):
        np.testing.assert_array_equal(marker_xyz(m)[:, :2], shape)
        assert m.header.frame_id == 'base_link' and m.header.stamp.sec == 7


def test_path_grows_to_its_bound_then_drops_the_oldest():
    trail = markers.PathTrail(100, frame_id='odom')
    assert trail.message().poses == [] and len(trail) == 0
    dt = NS // 30
    for k in range(250):
        trail.append(NS + k * dt, 0.001 * k, -0.002 * k, yaw=0.01 * k)
        assert len(trail) == min(k + 1, 100)
    msg = trail.message()
    assert len(msg.poses) == 100
    stamps = [p.header.stamp.sec * NS + p.header.stamp.nanosec for p in msg.poses]
    assert stamps[0] == NS + 150 * dt and stamps[-1] == NS + 249 * dt
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (
        msg.poses[-1].header.stamp.sec, msg.poses[-1].header.stamp.nanosec)
    last = msg.poses[-1].pose
    assert (last.position.x, last.position.y) == pytest.approx((0.249, -0.498))
    yaw = 2 * math.atan2(last.orientation.z, last.orientation.w)
    assert yaw == pytest.approx(2.49)
    assert all(p.header.frame_id == 'odom' for p in msg.poses)
    with pytest.raises(ValueError):
        markers.PathTrail(0)


def test_wing_grid_as_points_or_triangles_and_bad_input_is_refused():
    grid = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.01], [0.0, 0.1, -0.01], [0.1, 0.1, 0.02]])
    pts = markers.wing_markers(grid, NS).markers[0]
    assert pts.type == Marker.POINTS
    np.testing.assert_array_equal(marker_xyz(pts), grid)
    tri = markers.wing_markers(grid, NS, triangles=[[0, 1, 2], [1, 3, 2]]).markers[0]
    assert tri.type == Marker.TRIANGLE_LIST
    np.testing.assert_array_equal(marker_xyz(tri), grid[[0, 1, 2, 1, 3, 2]])
    for bad in (np.zeros((3, 4)), np.array([[0.0, np.nan]]), np.zeros(3)):
        with pytest.raises(ValueError):
            markers.wing_markers(bad, NS)
    with pytest.raises(ValueError):
        markers.wing_markers(grid, NS, triangles=[[0, 1, 4]])
    with pytest.raises(ValueError):
        markers.body_markers(np.zeros((1, 2)), NS)


def test_wing_markers_of_a_batoid_shape_follow_the_gait():
    from rectifier_ros.models.batoid.analyses import wing_heights
    from rectifier_ros.scenarios import load_scenario
    scenario = load_scenario('wing_high_aspect')
    bundle = scenario.bundle
    gait = scenario.plan(objective='curvature_rate').gait
    grid = bundle.extras['grid']
    zl, zr = wing_heights(bundle, gait.theta_hat)
    for k in range(3):
        t = k * gait.period / 3
        left, right = wing_points(bundle, gait.sample(t)['theta'])
        for wing, pts, z in zip(grid.wings, (left, right), (zl, zr)):
            n = len(wing.joints)
            assert pts.shape == (n + len(wing.roots), 3)
            np.testing.assert_array_equal(pts[:n, :2], wing.joints)
            np.testing.assert_array_equal(pts[n:, 2], 0.0)
            # the heights at time t of the gait's joint-height phasors
            np.testing.assert_allclose(pts[:n, 2], (z * np.exp(1j * gait.omega * t)).real,
                                       atol=1e-12 * max(1.0, np.abs(z).max()))
    tri = wing_triangles(left)
    msg = markers.wing_markers(left, NS, frame_id='base_link', triangles=tri)
    m = msg.markers[0]
    assert m.type == Marker.TRIANGLE_LIST and len(m.points) == 3 * len(tri)
    np.testing.assert_array_equal(marker_xyz(m), left[tri.reshape(-1)])
    assert m.header.frame_id == 'base_link'


def roundtrip(msg, msg_type):
    """Return the message as a subscriber receives it (colours are float32 on the wire)."""
    from rclpy.serialization import deserialize_message, serialize_message
    return deserialize_message(serialize_message(msg), msg_type)


def test_marker_stream_bytes_are_the_message_of_its_points(leech):
    from visualization_msgs.msg import MarkerArray
    plant, _ = leech
    rng = np.random.default_rng(6)
    first = plant.link_positions(plant.eta, (0.0, 0.0))
    stream = markers.MarkerStream(markers.body_markers(first, 0, frame_id='odom'))
    for k in range(3):
        points = plant.link_positions(rng.normal(0.0, 0.5, plant.n), rng.normal(0.0, 0.1, 2))
        xyz = np.column_stack((points, np.zeros(len(points))))
        positions = np.zeros((2, 3))
        positions[1] = xyz[0]
        stream.write(xyz, positions, (k + 3) * NS + 11)
        want = markers.body_markers(points, (k + 3) * NS + 11, frame_id='odom')
        for m, g in zip(want.markers, stream.message().markers):
            m.scale = g.scale                                # widths of the first body
        assert stream.message() == roundtrip(want, MarkerArray)


@pytest.mark.parametrize('frame', ['odom', 'w', 'map_odom', 'a_longer_frame'])
@pytest.mark.parametrize('size', [1, 2, 7])
def test_path_stream_bytes_are_the_path_trail(frame, size):
    # Frame names of every length mod 8 move the first pose's doubles between the two
    # alignments CDR allows; the stream must give PathTrail's message in every case.
    stream, trail = markers.PathStream(size, frame), markers.PathTrail(size, frame)
    assert stream.message() == trail.message()
    for k in range(3 * size + 2):
        args = (NS * k + 17 * k, 0.01 * k, -0.03 * k, 0.2 * k - 1.0)
        stream.append(*args)
        trail.append(*args)
        assert len(stream) == len(trail)
        assert stream.message() == trail.message()
    stream.clear()
    assert stream.message() == markers.PathTrail(size, frame).message()
    with pytest.raises(ValueError):
        markers.PathStream(0)


def test_chain_points_are_link_positions_call_after_call(leech):
    from rectifier_ros.models.body_points import ChainPoints
    plant, _ = leech
    points = ChainPoints(plant.chain)
    rng = np.random.default_rng(8)
    for _ in range(4):      # the array is reused: no call may depend on the one before
        theta, w = rng.normal(0.0, 1.0, plant.n), rng.normal(0.0, 2.0, 2)
        got = points(theta, w)
        # sums of ~20 terms of order |w| + length: round-off ~1e-15 m
        np.testing.assert_allclose(got[:, :2], plant.link_positions(theta, w), atol=1e-13)
        assert np.all(got[:, 2] == 0.0)


def test_templates_built_one_after_another_find_their_fields():
    # The serializer leaves padding bytes as it found them: a template built after others
    # may carry their sentinels there.  Sentinels are never drawn twice, so each template
    # still finds exactly its own fields.
    trail = markers.PathTrail(100)
    for k in range(100):
        trail.append(k * NS, 0.1 * k, 0.0, 0.0)
    want = trail.message()
    for _ in range(20):
        stream = markers.PathStream(100)
        for k in range(100):
            stream.append(k * NS, 0.1 * k, 0.0, 0.0)
        assert stream.message() == want
        markers.MarkerStream(markers.body_markers(np.random.default_rng(1).random((19, 2)), 0))


#: The message definitions whose CDR layout MarkerStream and PathStream write into: every
#: field, in order, of every type reachable from MarkerArray and Path (the Jazzy
#: definitions).  The streams locate their fields in a template serialized at run time,
#: but they assume the layout around them (a Time is sec then nanosec, a Point three
#: adjacent doubles, a Path's poses follow its header, a pose's stamp starts its
#: element): a changed definition must fail here and be checked against those assumptions.
STREAM_LAYOUT = {
    'visualization_msgs/MarkerArray': {'markers': 'sequence<visualization_msgs/Marker>'},
    'visualization_msgs/Marker': {
        'header': 'std_msgs/Header', 'ns': 'string', 'id': 'int32', 'type': 'int32',
        'action': 'int32', 'pose': 'geometry_msgs/Pose', 'scale': 'geometry_msgs/Vector3',
        'color': 'std_msgs/ColorRGBA', 'lifetime': 'builtin_interfaces/Duration',
        'frame_locked': 'boolean', 'points': 'sequence<geometry_msgs/Point>',
        'colors': 'sequence<std_msgs/ColorRGBA>', 'texture_resource': 'string',
        'texture': 'sensor_msgs/CompressedImage',
        'uv_coordinates': 'sequence<visualization_msgs/UVCoordinate>', 'text': 'string',
        'mesh_resource': 'string', 'mesh_file': 'visualization_msgs/MeshFile',
        'mesh_use_embedded_materials': 'boolean'},
    'std_msgs/Header': {'stamp': 'builtin_interfaces/Time', 'frame_id': 'string'},
    'builtin_interfaces/Time': {'sec': 'int32', 'nanosec': 'uint32'},
    'geometry_msgs/Pose': {'position': 'geometry_msgs/Point',
                           'orientation': 'geometry_msgs/Quaternion'},
    'geometry_msgs/Point': {'x': 'double', 'y': 'double', 'z': 'double'},
    'geometry_msgs/Quaternion': {'x': 'double', 'y': 'double', 'z': 'double', 'w': 'double'},
    'geometry_msgs/Vector3': {'x': 'double', 'y': 'double', 'z': 'double'},
    'std_msgs/ColorRGBA': {'r': 'float', 'g': 'float', 'b': 'float', 'a': 'float'},
    'builtin_interfaces/Duration': {'sec': 'int32', 'nanosec': 'uint32'},
    'sensor_msgs/CompressedImage': {'header': 'std_msgs/Header', 'format': 'string',
                                    'data': 'sequence<uint8>'},
    'visualization_msgs/UVCoordinate': {'u': 'float', 'v': 'float'},
    'visualization_msgs/MeshFile': {'filename': 'string', 'data': 'sequence<uint8>'},
    'nav_msgs/Path': {'header': 'std_msgs/Header',
                      'poses': 'sequence<geometry_msgs/PoseStamped>'},
    'geometry_msgs/PoseStamped': {'header': 'std_msgs/Header', 'pose': 'geometry_msgs/Pose'},
}


def test_the_message_layouts_the_streams_write_into_are_the_pinned_ones():
    import importlib
    from nav_msgs.msg import Path
    from visualization_msgs.msg import MarkerArray
    found = {}

    def collect(cls):
        name = f'{cls.__module__.split(".")[0]}/{cls.__name__}'
        if name in found:
            return
        found[name] = cls.get_fields_and_field_types()
        for kind in found[name].values():
            base = kind[len('sequence<'):-1] if kind.startswith('sequence<') else kind
            if '/' in base:
                package, type_name = base.split('/')
                collect(getattr(importlib.import_module(f'{package}.msg'), type_name))
    collect(MarkerArray)
    collect(Path)
    assert {k: list(v.items()) for k, v in found.items()} == \
        {k: list(v.items()) for k, v in STREAM_LAYOUT.items()}


def test_a_position_on_a_point_and_the_chain_z_are_written_exactly(leech):
    # A head sphere whose position is the strip's first point (position_points): the same
    # bytes, its row of positions unused; the chain's z is +0 (not -0) from the product.
    from rclpy.serialization import deserialize_message
    from rectifier_ros.models.body_points import ChainPoints
    from visualization_msgs.msg import MarkerArray
    plant, _ = leech
    first = plant.link_positions(plant.eta, (0.0, 0.0))
    stream = markers.MarkerStream(markers.body_markers(first, 0, frame_id='odom'), {1: 0})
    chain = ChainPoints(plant.chain, out=stream.points)
    rng = np.random.default_rng(9)
    for k in range(3):
        theta, w = rng.normal(0.0, 0.7, plant.n), rng.normal(0.0, 0.3, 2)
        stream.positions[1] = 99.0                             # not used
        points = chain(theta, w)
        assert not np.any(np.signbit(points[:, 2]))
        got = deserialize_message(stream.payload(k * NS + 5), MarkerArray)
        want = markers.body_markers(plant.link_positions(theta, w), k * NS + 5)
        for m, g in zip(want.markers, got.markers):
            m.scale = g.scale
        strip, head = got.markers
        np.testing.assert_allclose(marker_xyz(strip)[:, :2], marker_xyz(want.markers[0])[:, :2],
                                   atol=1e-13)
        assert [head.pose.position.x, head.pose.position.y, head.pose.position.z] == \
            list(marker_xyz(strip)[0])
        assert stream.message() == got
