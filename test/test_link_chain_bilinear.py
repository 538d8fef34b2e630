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
The bilinear rectifier (2.6) of the link chain against the nonlinear model.

(a) analytic Taylor coefficients vs complex-step derivatives of the nonlinear
matrices R(theta)^T Gamma N(theta), N^T Gamma N; (b) the straight-posture
shortcut and the literal appendix formulas vs the derived ones; (c) isotropic
drag gives no rectification; (d) the bilinear and nonlinear plants agree to
first order (and the thrust to second order) about the nominal posture.
"""

import numpy as np
import pytest

from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.core.simulate import simulate
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.models.link_chain import (appendix_matrices, bilinear_matrices,
                                             bilinearize, bow_posture, LinkChain,
                                             LinkChainPlant, nominal_stiffness,
                                             straight_matrices)
from rectifier_ros.scenarios import load_scenario

KEYS = ('J', 'D', 'K', 'A0', 'Lambda', 'Q0', 'Q1', 'Q2')


def random_chain(n=6, seed=0, isotropic=False):
    rng = np.random.default_rng(seed)
    cn = rng.uniform(1.0, 3.0, n)
    return LinkChain(masses=rng.uniform(0.5, 2.0, n), half_lengths=rng.uniform(0.3, 1.0, n),
                     inertias=rng.uniform(0.05, 0.3, n), cn=cn,
                     ct=cn if isotropic else rng.uniform(0.05, 0.5, n),
                     stiffness=rng.uniform(0.1, 2.0, n - 1),
                     damping=rng.uniform(0.0, 0.5, n - 1))


def drag_blocks(chain, theta):
    """R^T G R, R^T G N = A(theta), N^T G N = Q(theta) from the nonlinear matrices."""
    return chain.drag_blocks(theta)


def taylor_by_complex_step(chain, eta):
    """
    Lambda (2, n, n), Q1 (2, 2, n) by complex step; Q2 by complex step + central difference.

    Complex step h = 1e-30 is exact to rounding for first derivatives; the Hessian uses a
    real central difference (delta = 1e-5, truncation ~1e-10) of the complex-step gradient.
    """
    n = chain.n
    h, delta = 1e-30, 1e-5
    eye = np.eye(n)
    Lam = np.empty((2, n, n))
    Q1 = np.empty((2, 2, n))
    Q2 = np.empty((2, 2, n, n))
    for k in range(n):
        _, A, Q = drag_blocks(chain, eta + 1j * h * eye[k])
        Lam[:, :, k] = A.imag.T / h
        Q1[:, :, k] = Q.imag / h
        for m in range(n):
            qp = drag_blocks(chain, eta + 1j * h * eye[k] + delta * eye[m])[2].imag / h
            qm = drag_blocks(chain, eta + 1j * h * eye[k] - delta * eye[m])[2].imag / h
            Q2[:, :, k, m] = 0.25 * (qp - qm) / delta    # 1/2 of the Hessian
    return Lam, Q1, Q2


def rel(a, b):
    return np.max(np.abs(np.asarray(a) - b)) / max(np.max(np.abs(b)), 1e-300)


@pytest.mark.parametrize('seed, posture', [(0, 'random'), (1, 'random'), (2, 'bow')])
def test_bilinear_matrices_are_the_taylor_coefficients(seed, posture):
    # (a) agreement to 1e-12 for the exact (complex-step) first derivatives and the
    # zeroth-order blocks, 1e-8 for the second derivatives (finite-difference truncation).
    chain = random_chain(6, seed)
    eta = (np.random.default_rng(seed).uniform(-np.pi, np.pi, chain.n) if posture == 'random'
           else bow_posture(chain.n))
    mats = bilinear_matrices(chain, eta)
    D1, A0, Q0 = drag_blocks(chain, eta)
    assert rel(mats['D'], D1 + chain.D_joint) < 1e-12
    assert rel(mats['A0'], A0) < 1e-12
    assert rel(mats['Q0'], Q0) < 1e-12
    assert rel(mats['J'], chain.inertia_matrix(eta)) < 1e-15
    Lam, Q1, Q2 = taylor_by_complex_step(chain, eta)
    assert rel(mats['Lambda'], Lam) < 1e-12
    assert rel(mats['Q1'], Q1) < 1e-12
    assert rel(mats['Q2'], Q2) < 1e-8
    # The expansion predicts Q and A at a nearby posture to third order.
    dv = 1e-3 * np.random.default_rng(9).normal(size=chain.n)
    _, A_pert, Q_pert = drag_blocks(chain, eta + dv)
    Q_pred = mats['Q0'] + mats['Q1'] @ dv + np.einsum('i,abij,j->ab', dv, mats['Q2'], dv)
    A_pred = mats['A0'] + np.einsum('aij,j->ia', mats['Lambda'], dv)
    assert rel(Q_pred, Q_pert) < 1e-8      # O(|dv|^3) = 1e-9 relative to O(1)
    assert rel(A_pred, A_pert) < 1e-5      # O(|dv|^2)


@pytest.mark.parametrize('seed', [0, 3])
def test_appendix_formulas_as_printed_agree_with_the_derivation(seed):
    # (b) The literal block formulas of appendix 6.2 (Theta read as [v 0; 0 v]) and the
    # derived per-link formulas are the same numbers up to rounding: 1e-13.
    chain = random_chain(7, seed)
    eta = np.random.default_rng(seed + 10).uniform(-np.pi, np.pi, chain.n)
    a, b = bilinear_matrices(chain, eta), appendix_matrices(chain, eta)
    for key in KEYS:
        assert rel(a[key], b[key]) < 1e-13, key


def test_straight_posture_shortcut():
    # (b) eta = 0 formulas of appendix 6.2 equal the general ones: 1e-13.
    chain = random_chain(8, 4)
    a, s = bilinear_matrices(chain, np.zeros(chain.n)), straight_matrices(chain)
    for key in KEYS:
        assert rel(a[key], s[key]) < 1e-13, key
    # For identical links F^T e = 0: Lambda_1 = F^T C_o, A(0) = 0 and Lambda_2 = 0.
    leech = LinkChain.uniform(18, 0.0011, 0.1073, 0.8, 0.1)
    m = straight_matrices(leech)
    assert np.max(np.abs(m['A0'])) < 1e-15 and not np.any(m['Lambda'][1])
    np.testing.assert_allclose(m['Lambda'][0], leech.F.T * (leech.cn - leech.ct)[None, :],
                               atol=1e-15)


@pytest.mark.parametrize('seed', [0, 1])
def test_isotropic_drag_does_not_rectify(seed):
    # (c) c_t = c_n: Lambda_k is diagonal (so its skew part is zero) at any posture, and the
    # solver reports that no gait reaches any speed (Y(omega) = 0).
    chain = random_chain(6, seed, isotropic=True)
    eta = np.random.default_rng(seed).uniform(-np.pi, np.pi, chain.n)
    lam = bilinear_matrices(chain, eta)['Lambda']
    assert np.max(np.abs(lam - np.einsum('kii->ki', lam)[:, :, None] * np.eye(chain.n))) \
        <= 1e-15 * np.max(np.abs(lam))
    iso = LinkChain.uniform(10, 0.0011, 0.1073, 0.8, 0.8)
    model = bilinearize(iso)
    assert np.max(np.abs(model.skew)) < 1e-18
    res = solve_optimal_gait(model, 'power', -0.1, frequency_range=(1.0, 100.0))
    assert res.status == 'infeasible'
    # ... while the anisotropic chain does rectify (a control for the assertion above).
    assert solve_optimal_gait(bilinearize(LinkChain.uniform(10, 0.0011, 0.1073, 0.8, 0.1)),
                              'power', -0.1, frequency_range=(1.0, 100.0)).status == 'ok'


def numerical_jacobian(f, x, h):
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h[i]
        cols.append((f(x + e) - f(x - e)) / (2 * h[i]))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize('posture', ['straight', 'bow'])
def test_plants_agree_to_first_order(posture):
    # (d) At the nominal posture (stiffness from (2.5) for the bow) and v = v_o, the two
    # plants have the same Jacobian in theta, theta_dot and u (central differences with
    # steps 1e-6 of the state scale: agreement 1e-6 relative).  The only first-order
    # difference is by design of (2.6): the bilinear first equation has L(vartheta) v and
    # drops A(0) (v - v_o), so d theta_ddot / d v differs by -J^-1 A(0) -- zero for the
    # straight chain of identical links.
    # n = 18: with these parameters the bow of section 3.2.2 needs negative stiffness at
    # the middle joints for n < 18 (see test_link_chain_posture).
    n, nu = 18, -0.1
    chain = LinkChain.uniform(n, 0.0011, 0.1073, 0.8, 0.1)
    eta = np.zeros(n) if posture == 'straight' else bow_posture(n)
    if posture == 'bow':
        chain = chain.with_stiffness(nominal_stiffness(chain, eta, nu, strict=True).stiffness)
    nonlinear = LinkChainPlant(chain, eta)
    model = bilinearize(chain, eta)
    bilinear = BilinearPlant(model)
    x0 = nonlinear.initial_state(v=[nu, 0.0])
    u0 = np.zeros(n - 1)
    xu = np.concatenate((x0, u0))
    scale = np.concatenate((np.ones(2 * n), [1.0, 1.0, 0.1, 0.1], 1e-6 * np.ones(n - 1)))

    def f(plant):
        return lambda z: plant.rhs_torque(0.0, z[:2 * n + 4], z[2 * n + 4:])
    jn = numerical_jacobian(f(nonlinear), xu, 1e-6 * scale)
    jb = numerical_jacobian(f(bilinear), xu, 1e-6 * scale)
    # Rows of theta_ddot: columns theta, theta_dot, u.
    rows, cols = slice(n, 2 * n), np.r_[0:2 * n, 2 * n + 4:3 * n + 3]
    a, b = jn[rows][:, cols], jb[rows][:, cols]
    assert rel(a, b) < 1e-6
    # Rows of v_dot: columns theta, theta_dot, v.
    vrows, vcols = slice(2 * n + 2, 2 * n + 4), np.r_[0:2 * n, 2 * n + 2:2 * n + 4]
    assert rel(jn[vrows][:, vcols], jb[vrows][:, vcols]) < 1e-6
    # The documented difference in d theta_ddot / d v.
    J_inv = np.linalg.inv(model.J)
    diff = jn[rows, 2 * n + 2:2 * n + 4] - jb[rows, 2 * n + 2:2 * n + 4]
    np.testing.assert_allclose(diff, -J_inv @ model.A0, rtol=1e-5,
                               atol=1e-6 * np.abs(J_inv @ model.D).max())
    if posture == 'straight':
        assert np.max(np.abs(model.A0)) < 1e-15


def test_thrust_agrees_to_second_order_as_amplitude_vanishes():
    # (d) Imposing the same small shape oscillation on both plants (shape mode), the average
    # speed is O(eps^2) in both and their ratio tends to 1 with an O(eps^2) error: the
    # mismatch must shrink by ~100x when eps shrinks 10x (we require > 30x).
    n = 8
    chain = LinkChain.uniform(n, 0.0011, 0.1073, 0.8, 0.1)
    model = bilinearize(chain)
    gait = solve_optimal_gait(model, 'power', -0.05, frequency=20.0).gait
    errors = []
    for eps in (0.1, 0.01):
        g = gait.scaled(eps / np.linalg.norm(gait.theta_hat))
        vb = simulate(BilinearPlant(model), g, periods=6, mode='shape').average_speed()
        vn = simulate(LinkChainPlant(chain), g, periods=6, mode='shape').average_speed()
        assert vb < 0 and vn < 0
        errors.append(abs(vn / vb - 1))
    assert errors[1] < errors[0] / 30
    assert errors[1] < 1e-3


def test_torque_driven_plants_agree_at_small_amplitude():
    # (d) Open-loop torque input from rest: at a small amplitude the nonlinear and bilinear
    # chains swim at the same average speed (2e-6 relative at 3% of the optimal input;
    # required 1e-3), and the mismatch shrinks with the amplitude.
    sc = load_scenario('leech')
    gait = sc.plan(objective='power').gait
    mismatch = []
    for eps in (0.1, 0.03):
        g = gait.scaled(eps)
        vb = simulate(BilinearPlant(sc.model), g, periods=8, mode='torque').average_speed()
        vn = simulate(sc.bundle.nonlinear, g, periods=8, mode='torque').average_speed()
        assert vb < 0 and vn < 0
        mismatch.append(abs(vn / vb - 1))
    assert mismatch[1] < 1e-3 and mismatch[1] < mismatch[0]
