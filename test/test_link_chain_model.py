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
Link chain kinematics and the nonlinear equations of motion (2.3) with appendix 6.2.

The equations are checked against an independent Newton-Euler derivation in
maximal coordinates (link centres, angles and joint forces, no F/H/J(theta)),
against energy and angular-momentum conservation, and the fast right-hand
side against the literal matrix form.
"""

import numpy as np
import pytest

from rectifier_ros.core.errors import InvalidModelError
from rectifier_ros.core.plant import Plant
from rectifier_ros.models.link_chain import LinkChain, LinkChainPlant


def random_chain(n=6, seed=0, stiffness=True):
    """Return a non-uniform chain: every per-link parameter differs."""
    rng = np.random.default_rng(seed)
    return LinkChain(masses=rng.uniform(0.5, 2.0, n), half_lengths=rng.uniform(0.3, 1.0, n),
                     inertias=rng.uniform(0.05, 0.3, n), cn=rng.uniform(1.0, 3.0, n),
                     ct=rng.uniform(0.05, 0.5, n),
                     stiffness=rng.uniform(0.1, 2.0, n - 1) if stiffness else 0.0,
                     damping=rng.uniform(0.0, 0.5, n - 1), name='random chain')


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def newton_euler(chain, theta, theta_dot, v, u_full):
    """
    Accelerations from free-body equations of every link plus joint constraints.

    Unknowns: centre accelerations a_i (2n), angular accelerations (n) and the
    joint forces lam_j on link j from link j+1 (2(n-1)).  Drag per link is (3.11)
    on the centre velocity plus the rotational drag c_n l^2/3 of a uniformly
    loaded rod; joints carry the torques B(u - K_o phi - D_o phi_dot).
    """
    n = chain.n
    ell, m_i, J_i = chain.half_lengths, chain.masses, chain.inertias
    t = np.stack((np.cos(theta), np.sin(theta)), -1)
    nrm = np.stack((-np.sin(theta), np.cos(theta)), -1)
    # Centre velocities from the joint constraints, shifted so the CoM moves at v.
    vel = np.zeros((n, 2))
    for i in range(n - 1):
        vel[i + 1] = (vel[i] + ell[i] * theta_dot[i] * nrm[i]
                      + ell[i + 1] * theta_dot[i + 1] * nrm[i + 1])
    vel += v - (m_i[:, None] * vel).sum(0) / m_i.sum()
    vt, vn = (vel * t).sum(-1), (vel * nrm).sum(-1)
    f = -(chain.ct * vt)[:, None] * t - (chain.cn * vn)[:, None] * nrm
    phi, phi_dot = theta[:-1] - theta[1:], theta_dot[:-1] - theta_dot[1:]
    joint_torque = u_full - chain.stiffness * phi - chain.damping * phi_dot
    tau = -chain.rotational_drag * theta_dot
    tau[:-1] += joint_torque
    tau[1:] -= joint_torque
    size = 3 * n + 2 * (n - 1)
    A = np.zeros((size, size))
    b = np.zeros(size)
    ia = lambda i: slice(2 * i, 2 * i + 2)          # noqa: E731
    ith = lambda i: 2 * n + i                        # noqa: E731
    il = lambda j: slice(3 * n + 2 * j, 3 * n + 2 * j + 2)   # noqa: E731
    row = 0
    for i in range(n):                               # m_i a_i = f_i + lam_i - lam_{i-1}
        A[row:row + 2, ia(i)] = m_i[i] * np.eye(2)
        if i < n - 1:
            A[row:row + 2, il(i)] -= np.eye(2)
        if i > 0:
            A[row:row + 2, il(i - 1)] += np.eye(2)
        b[row:row + 2] = f[i]
        row += 2
    for i in range(n):                               # J_i th_i'' = tau_i + arms x forces
        A[row, ith(i)] = J_i[i]
        if i < n - 1:                                # +lam_i at +l_i t_i
            A[row, il(i)] -= ell[i] * np.array([-t[i, 1], t[i, 0]])
        if i > 0:                                    # -lam_{i-1} at -l_i t_i
            A[row, il(i - 1)] -= ell[i] * np.array([-t[i, 1], t[i, 0]])
        b[row] = tau[i]
        row += 1
    for j in range(n - 1):                           # a_{j+1} - a_j = joint kinematics
        A[row:row + 2, ia(j + 1)] = np.eye(2)
        A[row:row + 2, ia(j)] = -np.eye(2)
        A[row:row + 2, ith(j)] = -ell[j] * nrm[j]
        A[row:row + 2, ith(j + 1)] = -ell[j + 1] * nrm[j + 1]
        b[row:row + 2] = (-ell[j] * theta_dot[j] ** 2 * t[j]
                          - ell[j + 1] * theta_dot[j + 1] ** 2 * t[j + 1])
        row += 2
    x = np.linalg.solve(A, b)
    acc = x[:2 * n].reshape(n, 2)
    return x[2 * n:3 * n], (m_i[:, None] * acc).sum(0) / m_i.sum()


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_equations_of_motion_match_newton_euler(seed):
    # Two derivations of the same mechanics in float64: agreement to 1e-10 relative
    # (the systems are solved with condition numbers ~1e3).
    chain = random_chain(7, seed)
    rng = np.random.default_rng(100 + seed)
    theta = rng.uniform(-np.pi, np.pi, chain.n)
    theta_dot = rng.normal(size=chain.n)
    v = rng.normal(size=2)
    u = rng.normal(size=chain.n - 1)
    plant = LinkChainPlant(chain)
    ref_tdd, ref_vd = newton_euler(chain, theta, theta_dot, v, u)
    for tdd, vd in (plant.accelerations(theta, theta_dot, v, u),
                    plant.accelerations_explicit(theta, theta_dot, v, u)):
        np.testing.assert_allclose(tdd, ref_tdd, rtol=1e-10, atol=1e-10 * np.abs(ref_tdd).max())
        np.testing.assert_allclose(vd, ref_vd, rtol=1e-10, atol=1e-10 * np.abs(ref_vd).max())


def test_fast_rhs_equals_literal_form_with_underactuation():
    # Same formulas, different arithmetic (complex numbers, fused products): 1e-12.
    chain = random_chain(9, 3)
    plant = LinkChainPlant(chain, actuated_joints=[2, 5, 8])
    rng = np.random.default_rng(7)
    for _ in range(5):
        theta = rng.uniform(-3, 3, chain.n)
        theta_dot = rng.normal(size=chain.n) * 3
        v = rng.normal(size=2)
        u = rng.normal(size=3)
        fast = plant.accelerations(theta, theta_dot, v, u)
        slow = plant.accelerations_explicit(theta, theta_dot, v, u)
        np.testing.assert_allclose(fast[0], slow[0], rtol=1e-12,
                                   atol=1e-12 * np.abs(slow[0]).max())
        np.testing.assert_allclose(fast[1], slow[1], rtol=1e-12, atol=1e-14)
        x = plant.initial_state(theta, theta_dot, rng.normal(size=2), v)
        dx = plant.rhs_torque(0.0, x, u)
        np.testing.assert_array_equal(dx[:chain.n], theta_dot)
        np.testing.assert_allclose(dx[chain.n:2 * chain.n], fast[0], rtol=1e-14, atol=1e-14)
        np.testing.assert_array_equal(dx[2 * chain.n:2 * chain.n + 2], v)
        np.testing.assert_allclose(dx[-2:], fast[1], rtol=1e-14, atol=1e-16)
        dy = plant.rhs_shape(0.0, x[2 * chain.n:], theta, theta_dot)
        np.testing.assert_allclose(dy[2:], slow[1], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(plant.velocity_rate(theta, theta_dot, v), slow[1],
                                   rtol=1e-12, atol=1e-14)
    assert plant.B.shape == (9, 3)
    np.testing.assert_array_equal(plant.B, chain.B[:, [1, 4, 7]])
    assert plant.actuator_names == ('joint_2', 'joint_5', 'joint_8')
    assert isinstance(plant, Plant) and plant.dynamics == 'nonlinear'


def rk4(plant, x, dt, steps, u):
    for _ in range(steps):
        k1 = plant.rhs_torque(0, x, u)
        k2 = plant.rhs_torque(0, x + 0.5 * dt * k1, u)
        k3 = plant.rhs_torque(0, x + 0.5 * dt * k2, u)
        k4 = plant.rhs_torque(0, x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_conservation_without_drag():
    # With (numerically) no drag and no damping, energy, linear and angular momentum are
    # invariants; a wrong Coriolis term C(theta, theta_dot) breaks them at O(1).  RK4 with
    # dt = 1e-3 over 1 s keeps the drift below 1e-9 relative (O(dt^4)).
    rng = np.random.default_rng(5)
    n = 5
    chain = LinkChain(masses=rng.uniform(0.5, 2, n), half_lengths=rng.uniform(0.3, 1, n),
                      inertias=rng.uniform(0.05, 0.3, n), cn=1e-300, ct=0.0,
                      stiffness=rng.uniform(0.5, 2, n - 1))
    plant = LinkChainPlant(chain)

    def invariants(x):
        th, thd, w, v = plant.split(x)
        energy = 0.5 * thd @ chain.inertia_matrix(th) @ thd + 0.5 * chain.m * v @ v \
            + 0.5 * th @ chain.K @ th
        c = chain.link_centres(th, w)
        cv = np.stack((chain.F @ (np.sin(th) * thd), -chain.F @ (np.cos(th) * thd)), -1) + v
        ang = np.sum(chain.inertias * thd) + np.sum(chain.masses * cross(c - w, cv - v))
        return np.array([energy, ang, *(chain.m * v)])

    x0 = plant.initial_state(rng.normal(size=n), rng.normal(size=n) * 2, [0.3, -0.2],
                             [0.5, 0.1])
    x1 = rk4(plant, x0, 1e-3, 1000, np.zeros(n - 1))
    i0, i1 = invariants(x0), invariants(x1)
    np.testing.assert_allclose(i1, i0, rtol=1e-9, atol=1e-9 * np.abs(i0).max())
    assert np.max(np.abs(x1[n:2 * n] - x0[n:2 * n])) > 0.1     # it did move


def test_link_positions_and_centres():
    chain = random_chain(6, 4)
    rng = np.random.default_rng(2)
    theta = rng.uniform(-3, 3, (4, chain.n))
    w = rng.normal(size=(4, 2))
    pts = chain.link_positions(theta, w)
    centres = chain.link_centres(theta, w)
    assert pts.shape == (4, chain.n + 1, 2) and centres.shape == (4, chain.n, 2)
    seg = np.diff(pts, axis=-2)
    # Each link spans 2 l_i along its own direction; centres are the midpoints; CoM is w.
    np.testing.assert_allclose(seg, 2 * chain.half_lengths[:, None] * np.stack(
        (np.cos(theta), np.sin(theta)), -1), atol=1e-13)
    np.testing.assert_allclose(0.5 * (pts[..., 1:, :] + pts[..., :-1, :]), centres, atol=1e-13)
    np.testing.assert_allclose((chain.masses[:, None] * centres).sum(-2) / chain.m, w,
                               atol=1e-13)
    # Straight: the head (link 1) is the -x end.
    straight = chain.link_positions(np.zeros(chain.n))
    assert np.all(np.diff(straight[:, 0]) > 0) and np.allclose(straight[:, 1], 0)
    np.testing.assert_allclose(chain.joint_angles(theta[0]), theta[0, :-1] - theta[0, 1:])


def test_uniform_chain_parameters():
    chain = LinkChain.uniform(18, 0.0011, 0.1073, 0.8, 0.1)
    ell = 0.1073 / 36
    np.testing.assert_allclose(chain.half_lengths, ell)
    np.testing.assert_allclose(chain.masses, 0.0011 / 18)
    np.testing.assert_allclose(chain.inertias, 0.0011 / 18 * ell ** 2 / 3)
    np.testing.assert_allclose(chain.cn, 0.8 * ell)
    np.testing.assert_allclose(chain.ct, 0.1 * ell)
    assert chain.m == pytest.approx(0.0011, rel=1e-15)
    assert chain.length == pytest.approx(0.1073, rel=1e-15)
    # H = F^T M F (appendix 6.2) and F^T e = 0 for identical links.
    np.testing.assert_allclose(chain.H, chain.F.T @ np.diag(chain.masses) @ chain.F,
                               atol=1e-14 * np.abs(chain.H).max())
    np.testing.assert_allclose(chain.F.T @ np.ones(18), 0, atol=1e-15)


@pytest.mark.parametrize('kwargs, field', [
    ({'masses': [1.0, -1.0, 1.0]}, 'masses[1]'),
    ({'half_lengths': [1.0, 1.0]}, 'half_lengths'),
    ({'inertias': 0.0}, 'inertias[0]'),
    ({'cn': [1.0, 0.0, 1.0]}, 'cn[1]'),
    ({'ct': -0.1}, 'ct[0]'),
    ({'damping': [0.1, -0.1]}, 'damping[1]'),
    ({'stiffness': [1.0, 2.0, 3.0]}, 'stiffness'),
    ({'masses': [1.0, float('nan'), 1.0]}, 'masses'),
])
def test_invalid_chain_names_the_field(kwargs, field):
    base = {'masses': [1.0, 1.0, 1.0], 'half_lengths': 1.0, 'inertias': 0.1, 'cn': 1.0,
            'ct': 0.1}
    base.update(kwargs)
    with pytest.raises(InvalidModelError, match=field.replace('[', r'\[').replace(']', r'\]')):
        LinkChain(**base)


@pytest.mark.parametrize('joints, msg', [([0], 'joint number 1..5'), ([6], 'joint number'),
                                         ([1.5], 'joint number'), ([2, 2], 'duplicates')])
def test_invalid_actuated_joints(joints, msg):
    with pytest.raises(InvalidModelError, match=msg):
        LinkChainPlant(LinkChain.uniform(6, 1.0, 1.0, 0.8, 0.1), actuated_joints=joints)


def test_plant_rejects_bad_eta():
    with pytest.raises(InvalidModelError, match='eta'):
        LinkChainPlant(LinkChain.uniform(4, 1.0, 1.0, 0.8, 0.1), eta=[0.0, 1.0])
