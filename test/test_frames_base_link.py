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
base_link axes (models/base_link.py) and base_link odometry (models/odometry.py), ROS-free.

Closed forms: the straight chain has its head at -x, so alpha = pi exactly and
(vx, vy, wz) = (-v1, -v2, yaw_rate); the bow's link angles are mirror symmetric
(theta_{n+1-i} = pi - theta_i), so its tail-to-head chord is along -y (alpha = -pi/2) and
its planned axis (model x) is base_link +y; the disk turns clockwise about rho_1 x rho_2
for a positive disk speed.  Tolerances: 1e-12 (rounding of a few operations on numbers of
order 1) unless stated.
"""

import math

import numpy as np
import pytest
from rectifier_ros.core.errors import InvalidModelError
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.models.base_link import base_link_axes, chain_alpha, CommandedAxis
from rectifier_ros.models.odometry import BaseLinkOdometry
from rectifier_ros.models.registry import ModelBundle
from rectifier_ros.scenarios import load_scenario


@pytest.fixture(scope='module')
def bundles():
    out = {}
    for key, name, overrides in (('leech', 'leech', {}), ('leech36', 'leech', {'n_links': 36}),
                                 ('leech_body', 'leech', {'frame': 'body'}),
                                 ('bow', 'leech_bow', {}), ('smr', 'smr', {}),
                                 ('batoid', 'cownose_rect', {})):
        out[key] = load_scenario(name, overrides).bundle
    return out


@pytest.mark.parametrize('key', ['leech', 'leech36', 'leech_body'])
def test_the_straight_chain_points_base_link_x_from_tail_to_head_at_minus_x(bundles, key):
    axes = base_link_axes(bundles[key])
    assert axes.kind == 'planar' and axes.alpha == pytest.approx(math.pi, abs=1e-12)
    np.testing.assert_array_equal(axes.matrix, [[-1, 0, 0], [0, -1, 0], [0, 0, 1]])
    assert axes.twist_from_model(-0.157, 0.02, 0.5) == (0.157, -0.02, 0.5)
    assert axes.model_from_twist(0.157, -0.02, 0.5) == (-0.157, 0.02, 0.5)
    assert axes.commanded_axis == CommandedAxis('linear.x', -1.0)
    assert str(axes.commanded_axis) == '-linear.x'


def test_the_bow_swims_broadside_along_base_link_y(bundles):
    bundle = bundles['bow']
    eta = np.asarray(bundle.info['eta'])
    np.testing.assert_allclose(eta + eta[::-1], math.pi, atol=1e-12)      # mirror symmetric
    axes = base_link_axes(bundle)
    assert axes.alpha == pytest.approx(-math.pi / 2, abs=1e-12)
    assert axes.commanded_axis == CommandedAxis('linear.y', 1.0)
    # the scenario swims at -0.1 (towards model -x): to base_link's right (-y)
    vx, vy, wz = axes.twist_from_model(-0.1, 0.0, 0.0)
    assert (vx, vy, wz) == (0.0, -0.1, 0.0)
    # the head is at base_link +x: the head end minus the tail end, turned by -alpha
    pts = bundle.extras['chain'].link_positions(eta)
    d = pts[0] - pts[-1]
    c, s = math.cos(-axes.alpha), math.sin(-axes.alpha)
    assert c * d[1] + s * d[0] == pytest.approx(0.0, abs=1e-12)
    assert c * d[0] - s * d[1] > 0.5 * bundle.extras['chain'].length * 0.5


def test_a_random_twist_round_trips_through_the_model_axes(bundles):
    rng = np.random.default_rng(7)
    for key in ('leech', 'bow'):
        axes = base_link_axes(bundles[key])
        for _ in range(20):
            twist = rng.normal(size=3)
            back = axes.twist_from_model(*axes.model_from_twist(*twist))
            np.testing.assert_allclose(back, twist, atol=1e-12)
    # an explicit posture at an arbitrary angle: alpha is the chord's angle, the map R(-alpha)
    chain = bundles['leech'].extras['chain']
    eta = np.full(chain.n, 0.3)
    alpha = chain_alpha(chain, eta)
    assert alpha == pytest.approx(0.3 - math.pi, abs=1e-12)


def test_the_disk_is_base_link_turning_clockwise_for_a_positive_speed(bundles):
    axes = base_link_axes(bundles['smr'])
    assert axes.kind == 'disk'
    assert axes.twist_from_model(1.0) == (0.0, 0.0, -1.0)
    assert axes.model_from_twist(0.0, 0.0, 2.0) == (-2.0, 0.0, 0.0)
    assert axes.commanded_axis == CommandedAxis('angular.z', -1.0)
    with pytest.raises(ValueError, match='cannot move along linear.x'):
        axes.model_from_twist(0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match='no yaw_rate'):
        axes.twist_from_model(1.0, 0.0, 0.5)


def test_the_disk_sign_follows_from_the_ground_friction_of_3_9(bundles):
    # A disk turning counter-clockwise at Omega about rho_1 x rho_2 with the mass at rest
    # on the ground (rho_dot = Omega S rho in disk coordinates, S of (3.9)): the friction
    # force -c (rho_dot + varpi S rho) of (3.9) vanishes only for varpi = -Omega.
    model = bundles['smr'].bilinear
    S = np.array([[0.0, 1.0], [-1.0, 0.0]])
    rho, omega = np.array([0.3, -0.2]), 0.7
    rho_dot = omega * S @ rho
    c = model.Lambda[0][0, 1]                 # Lambda_1 = c S
    force = -(c * rho_dot + c * (-omega) * S @ rho)
    np.testing.assert_allclose(force, 0.0, atol=1e-15)
    assert base_link_axes(bundles['smr']).twist_from_model(-omega)[2] == omega


def test_the_batoid_base_link_is_its_swimming_direction(bundles):
    axes = base_link_axes(bundles['batoid'])
    assert axes.kind == 'batoid' and axes.alpha == pytest.approx(math.pi / 2)
    assert bundles['batoid'].info['axes'][:2] == ['y', 'x']
    assert axes.twist_from_model(0.3, 0.05) == (0.3, -0.05, 0.0)
    assert axes.commanded_axis == CommandedAxis('linear.x', 1.0)


def test_a_model_of_no_shipped_family_keeps_its_own_axes():
    eye = np.eye(2)
    model = BilinearRectifier(J=eye, D=eye, K=eye, B=eye, Lambda=np.zeros((1, 2, 2)),
                              Q0=[[1.0]], m=1.0, name='test')
    axes = base_link_axes(ModelBundle(bilinear=model))
    assert axes.kind == 'generic' and axes.twist_from_model(1.0, 2.0, 3.0) == (1.0, 2.0, 3.0)


def test_a_closed_posture_has_no_tail_to_head_axis(bundles):
    chain = bundles['leech'].extras['chain']
    eta = np.linspace(0.0, 2 * math.pi, chain.n, endpoint=False)   # a regular polygon
    with pytest.raises(InvalidModelError, match='closes on itself'):
        chain_alpha(chain, eta)


# -- odometry --------------------------------------------------------------------------
def test_a_rotated_straight_chain_has_that_yaw_and_its_com_in_odom_axes(bundles):
    bundle = bundles['leech']
    plant = bundle.nonlinear
    odo = BaseLinkOdometry(bundle, plant)
    beta = 0.4
    theta = plant.eta + beta                  # the whole chain turned by beta
    w = np.array([0.03, -0.01])
    state = odo.update(0.0, theta, np.full(plant.n, 0.2), w, np.array([-0.1, 0.0]))
    assert state.yaw == pytest.approx(beta, abs=1e-12)    # heading weights sum to 1
    assert state.yaw_rate == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(state.position, [-0.03, 0.01, 0.0], atol=1e-15)  # R(-pi) w
    # model velocity (-0.1, 0) turned into base_link at yaw pi + beta of the model axes
    np.testing.assert_allclose(state.linear, [0.1 * math.cos(beta), -0.1 * math.sin(beta),
                                              0.0], atol=1e-12)
    # links point from the head towards the tail: opposite to base_link x, at beta + pi
    assert odo.link_angles(theta, w)[0] == pytest.approx(beta - math.pi, abs=1e-12)


def test_body_frame_odometry_integrates_a_constant_twist_exactly(bundles):
    # Body velocity (vb) and yaw rate omega constant: the path is the circle
    # z(t) = vb (exp(j omega t) - 1) / (j omega) in model axes; the SE(2) exponential of
    # each interval is exact for it (tolerance: rounding over 400 steps).
    bundle = bundles['leech_body']
    plant = BilinearPlant(bundle.bilinear)
    rho = bundle.extras['body_frame'].yaw_radius
    odo = BaseLinkOdometry(bundle, plant)
    assert odo.kind == 'chain_body'
    vb, omega = complex(-0.12, 0.01), 0.6
    theta = np.array(plant.eta)
    for k in range(401):
        t = 0.01 * k
        state = odo.update(t, theta, np.zeros(plant.n), np.array((0.0, 0.0, rho * omega * t)),
                           np.array((vb.real, vb.imag, rho * omega)))
    z = vb * (np.exp(1j * omega * t) - 1) / (1j * omega)
    np.testing.assert_allclose(state.position[:2], [-z.real, -z.imag], atol=1e-12)
    assert state.yaw == pytest.approx(omega * t, abs=1e-12)
    np.testing.assert_allclose(state.linear[:2], [-vb.real, -vb.imag], atol=1e-15)
    odo.reset()
    again = odo.update(0.0, theta, np.zeros(plant.n), np.zeros(3), np.zeros(3))
    np.testing.assert_array_equal(again.position, 0.0)


def test_the_disk_odometry_is_a_rotation(bundles):
    bundle = bundles['smr']
    odo = BaseLinkOdometry(bundle, bundle.nonlinear)
    state = odo.update(0.0, np.zeros(2), np.zeros(2), np.array([1.5]), np.array([0.8]))
    assert state.yaw == -1.5 and state.yaw_rate == -0.8
    np.testing.assert_array_equal(state.position, 0.0)


def test_the_batoid_odometry_turns_body_axes_into_base_link(bundles):
    # velocity axes (y, x, z) of the body: (b_y, b_x, b_z) -> base_link (b_y, -b_x, b_z)
    bundle = bundles['batoid']
    plant = BilinearPlant(bundle.bilinear)
    odo = BaseLinkOdometry(bundle, plant)
    theta = np.array(plant.eta)
    state = odo.update(0.0, theta, np.zeros(plant.n), np.array([0.5, 0.1, -0.2]),
                       np.array([0.3, 0.02, 0.01]))
    np.testing.assert_array_equal(state.position, [0.5, -0.1, -0.2])
    np.testing.assert_array_equal(state.linear, [0.3, -0.02, 0.01])
    assert state.yaw == 0.0 and state.yaw_rate == 0.0
