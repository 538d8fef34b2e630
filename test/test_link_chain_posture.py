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

"""Nominal postures (2.5), the link_chain family API, scenarios and under-actuation."""

from pathlib import Path

import numpy as np
import pytest
from rectifier_ros.core.errors import InvalidModelError
from rectifier_ros.core.objectives import shape_rate
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.models import link_chain
from rectifier_ros.models.link_chain import (bow_posture, check_posture, LinkChain,
                                             LinkChainPlant, nominal_stiffness)
from rectifier_ros.models.registry import build_model, resolve_parameters
from rectifier_ros.scenarios import load_scenario
import yaml

CONFIG = Path(__file__).resolve().parent.parent / 'config'


def leech(n=18):
    return LinkChain.uniform(n, 0.0011, 0.1073, 0.8, 0.1)


def joint_moments(chain, eta, nu):
    """
    Independent statics: moment about joint j of the loads on links 1..j.

    Load on link i = its drag (3.11) at velocity v_o minus its share m_i/m of the net
    drag (the fictitious force of (2.5) acts on the centre of mass, w).
    """
    t = np.stack((np.cos(eta), np.sin(eta)), -1)
    nr = np.stack((-np.sin(eta), np.cos(eta)), -1)
    v = np.array([nu, 0.0])
    f = -(chain.ct * (t @ v))[:, None] * t - (chain.cn * (nr @ v))[:, None] * nr
    f -= chain.masses[:, None] / chain.m * f.sum(0)
    c, p = chain.link_centres(eta), chain.link_positions(eta)
    out = []
    for j in range(chain.n - 1):
        arm = c[:j + 1] - p[j + 1]
        out.append(np.sum(arm[:, 0] * f[:j + 1, 1] - arm[:, 1] * f[:j + 1, 0]))
    return np.array(out)


def test_bow_posture_stiffness():
    # Section 3.2.2: eta linear from pi - 0.068 to 0.068, v = -0.1 m/s, n = 18.
    chain, nu = leech(), -0.1
    eta = bow_posture(18)
    assert eta[0] == pytest.approx(np.pi - 0.068) and eta[-1] == pytest.approx(0.068)
    res = nominal_stiffness(chain, eta, nu, strict=True)
    k = res.stiffness
    assert np.all(k > 0)
    np.testing.assert_allclose(k, k[::-1], rtol=1e-10)          # symmetric body
    # Both conditions of (2.5) hold to rounding (1e-12 relative).
    assert res.relative_residual < 1e-12 and res.relative_normal_drag < 1e-12
    assert res.drag[0] * nu > 0                                   # drag opposes the motion
    # The spring torques k_i phi_i balance the moment of the loads about every joint
    # (statics computed without R, N or F): 1e-10 relative.
    np.testing.assert_allclose(k * (chain.B.T @ eta), joint_moments(chain, eta, nu),
                               rtol=1e-10)
    # The stiffened chain is at rest at eta: zero accelerations of the nonlinear plant.
    plant = LinkChainPlant(chain.with_stiffness(k), eta)
    tdd, vd = plant.accelerations(eta, np.zeros(18), np.array([nu, 0.0]), np.zeros(17))
    assert np.max(np.abs(tdd)) < 1e-9 * np.max(np.abs(plant.accelerations(
        eta, np.zeros(18), np.array([nu, 0.0]), np.full(17, 1e-7))[0]))
    np.testing.assert_allclose(vd, -res.drag / chain.m, rtol=1e-12,
                               atol=1e-12 * abs(res.drag[0]) / chain.m)
    assert check_posture(chain.with_stiffness(k), eta, nu).problems() == []


def test_impossible_postures_are_rejected_with_reasons():
    chain = leech()
    eta = bow_posture(18)
    # Moving the other way the drag would open the bow: negative stiffness everywhere.
    with pytest.raises(InvalidModelError, match='negative stiffness'):
        nominal_stiffness(chain, eta, +0.1, strict=True)
    # A coarse chain: the same bow needs negative stiffness at the middle joints.
    res = nominal_stiffness(leech(12), bow_posture(12), -0.1)
    assert 6 in res.negative_joints and 1 not in res.negative_joints
    # A lopsided posture: net drag torque (residual) and drag not along the motion.
    lop = np.linspace(0.0, 1.0, 18)
    problems = nominal_stiffness(chain, lop, -0.1).problems()
    assert any('residual' in p for p in problems)
    assert any('not along the motion' in p for p in problems)
    with pytest.raises(InvalidModelError, match='nominal speed'):
        nominal_stiffness(chain, eta, 0.0)
    # The straight leech without stiffness is nominal at any speed.
    assert check_posture(chain, np.zeros(18), -0.157).problems() == []


def test_family_parameters_and_defaults():
    names = {spec.name for spec in link_chain.PARAMETERS}
    assert {'n_links', 'mass', 'length', 'cn_per_half_length', 'ct_per_half_length',
            'joint_stiffness', 'joint_damping', 'posture', 'eta', 'bow_end_angle',
            'stiffness_from_posture', 'nominal_speed', 'actuated_joints',
            'joint_prefix'} <= names
    bundle = build_model('link_chain', {})
    m = bundle.bilinear
    assert m.n == 18 and m.n_actuators == 17 and m.p == 2
    assert m.Lambda.shape == (2, 18, 18) and m.Q1.shape == (2, 2, 18)
    assert m.Q2.shape == (2, 2, 18, 18) and m.A0.shape == (18, 2)
    assert m.actuator_names[0] == 'joint_1' and m.shape_names[-1] == 'link_18'
    assert m.m == pytest.approx(0.0011)
    assert bundle.nonlinear.dynamics == 'nonlinear'
    assert 'posture_check' not in bundle.info        # nominal_speed 0: not checked
    # Total mass and length stay fixed when n changes.
    b36 = build_model('link_chain', {'n_links': 36, 'joint_prefix': 'j'})
    assert b36.bilinear.m == pytest.approx(0.0011)
    assert b36.extras['chain'].length == pytest.approx(0.1073)
    assert b36.bilinear.actuator_names[-1] == 'j35'


@pytest.mark.parametrize('params, match', [
    ({'joint_stiffness': [1.0, 2.0]}, 'joint_stiffness has 2 values'),
    ({'joint_damping': [-1.0]}, r'joint_damping\[0\]'),
    ({'posture': 'explicit', 'eta': [0.0] * 5}, 'eta has 5 values'),
    ({'posture': 'explicit'}, 'eta has 0 values'),
    ({'eta': [0.0] * 18}, 'posture is "straight"'),
    ({'posture': 'bow', 'stiffness_from_posture': True}, 'nominal_speed'),
    ({'actuated_joints': [0.0]}, 'actuated_joints'),
    ({'actuated_joints': [18.0]}, 'joint number 1..17'),
    ({'inertia_rule': 'explicit'}, 'link_inertia'),
    ({'posture': 'bow', 'stiffness_from_posture': True, 'nominal_speed': 0.1},
     'negative stiffness'),
    ({'posture': 'bow', 'stiffness_from_posture': True, 'nominal_speed': -0.1,
      'n_links': 12}, 'negative stiffness at joint'),
    ({'posture': 'explicit', 'eta': list(np.linspace(0, 1, 18)), 'nominal_speed': -0.1},
     'residual'),
])
def test_invalid_family_parameters(params, match):
    with pytest.raises(InvalidModelError, match=match):
        build_model('link_chain', params)


def test_nonstrict_posture_is_built_and_reported():
    bundle = build_model('link_chain', {'posture': 'bow', 'stiffness_from_posture': True,
                                        'nominal_speed': -0.1, 'n_links': 12,
                                        'posture_strict': False})
    assert bundle.info['posture_problems']
    assert bundle.info['posture_check']['negative_stiffness_joints']


def test_unknown_and_mistyped_parameters():
    with pytest.raises(InvalidModelError, match='unknown link_chain parameter'):
        resolve_parameters('link_chain', {'n_link': 3})
    with pytest.raises(InvalidModelError, match='posture'):
        resolve_parameters('link_chain', {'posture': 'curly'})
    with pytest.raises(InvalidModelError, match='n_links'):
        resolve_parameters('link_chain', {'n_links': 1})


def test_scenario_files():
    for name in ('leech', 'leech_bow'):
        doc = yaml.safe_load((CONFIG / f'{name}.yaml').read_text())
        params = doc['/**']['ros__parameters']
        lc = params['link_chain']
        assert isinstance(params['speed'], float) and isinstance(lc['mass'], float)
        assert isinstance(lc['n_links'], int) and lc['n_links'] == 18
        assert lc['cn_per_half_length'] == 0.8 and lc['ct_per_half_length'] == 0.1
    sc = load_scenario('leech')
    assert sc.planning['speed'] == -0.157 and sc.planning['objective'] == 'power'
    assert sc.bundle.info['posture_check']['residual_relative'] == 0.0
    bow = load_scenario('leech_bow')
    assert bow.planning['max_amplitude'] ** 2 == pytest.approx(10.0, rel=1e-15)
    assert bow.model_parameters['nominal_speed'] == -0.1     # passed by the loader
    k = bow.bundle.info['posture_check']['stiffness']
    assert len(k) == 17 and min(k) > 0
    assert bow.model.a1 > 0 and np.max(np.abs(bow.model.Q0[0, 1])) < 1e-15
    # Planning the bow the other way round is an impossible posture, with a reason.
    with pytest.raises(InvalidModelError, match='negative stiffness'):
        _ = load_scenario('leech_bow', {'speed': 0.1}).bundle


def test_underactuated_chain():
    # Every other joint actuated: B keeps full column rank, the solver works, and no gait
    # of the under-actuated chain beats the fully actuated one at the same frequency
    # (its gaits are a subset): cost ratio >= 1 - 1e-9.
    joints = [1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0, 17.0]
    bundle = build_model('link_chain', {'actuated_joints': joints})
    m = bundle.bilinear
    assert m.B.shape == (18, 9)
    assert m.actuator_names == tuple(f'joint_{int(j)}' for j in joints)
    np.testing.assert_array_equal(bundle.nonlinear.B, m.B)
    full = build_model('link_chain', {}).bilinear
    under = solve_optimal_gait(m, 'power', -0.157)
    assert under.status == 'ok'
    g = under.gait
    # The shape phasor is produced by the 9 torques through (2.6): Z theta_hat = B u_hat.
    Z = m.impedance(g.omega, -0.157)
    np.testing.assert_allclose(Z @ g.theta_hat, m.B @ g.u_hat,
                               atol=1e-9 * np.abs(m.B @ g.u_hat).max())
    ref = solve_optimal_gait(full, 'power', -0.157, frequency=g.omega).gait
    assert g.cost >= ref.cost * (1 - 1e-9)
    assert g.speed == pytest.approx(-0.157, rel=1e-9)
    # The joint-angle weight over all joints stays available for shape objectives.
    np.testing.assert_allclose(m.weights['joints'], full.B @ full.B.T)
    r = solve_optimal_gait(m, shape_rate('joints'), -0.157)
    assert r.status == 'ok'
