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

"""The link chain in the body frame (SE(2)): nonlinear equivalence, bilinearization, optima."""

import numpy as np
import pytest
from rectifier_ros.core import simulate as sim
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.solver import solve_optimal_gait, steady_speed
from rectifier_ros.models.link_chain import bilinearize, bow_posture, LinkChain, LinkChainPlant
from rectifier_ros.models.link_chain.body_bilinear import body_matrices, yaw_terms
from rectifier_ros.models.link_chain.body_frame import BodyFrame, BodyFramePlant, world_path
from rectifier_ros.scenarios import load_scenario

POSTURES = {'straight': np.zeros(7), 'bow': bow_posture(7),
            'random': np.random.default_rng(3).normal(size=7) * 0.3}


@pytest.fixture(scope='module')
def bow():
    sw = load_scenario('leech_bow')
    sb = load_scenario('leech_bow', {'link_chain.frame': 'body'})
    return sw, sb, sw.plan().gait


def _chain(n=7):
    return LinkChain.uniform(n, 0.0011, 0.1073, 0.8, 0.1)


def test_nonlinear_plant_same_motion_in_both_frames():
    # Same torques from the same (nominal, resting) state: the joint angles, the heading,
    # the body velocity and the world path agree to integration accuracy (same RK4 step;
    # the body form only changes coordinates, so rounding is all that separates them).
    chain = _chain(8)
    world = LinkChainPlant(chain)
    body = BodyFramePlant(chain)
    res = solve_optimal_gait(bilinearize(chain), 'power', -0.05)
    g = res.gait.scaled(0.3)
    gb = Gait(g.omega, g.u_hat, chain.B.T @ g.theta_hat, body.eta, body.B, speed=g.speed)
    rw = sim.simulate(world, g, periods=2, mode='torque', samples_per_period=32)
    rb = sim.simulate(body, gb, periods=2, mode='torque', samples_per_period=32, dt=rw.dt)
    fr = body.frame
    assert np.max(np.abs(rw.theta @ chain.B - rb.theta)) < 1e-9 * np.max(np.abs(rb.theta))
    psi = fr.heading(rw.theta)
    assert np.max(np.abs(psi)) > 1e-4     # the heading does move
    assert np.max(np.abs(rb.w[:, 2] / fr.yaw_radius - psi)) < 1e-9
    xi = np.array([fr.from_world(th, thd, v)[3]
                   for th, thd, v in zip(rw.theta, rw.theta_dot, rw.v)])
    assert np.max(np.abs(xi - rb.v)) < 1e-9 * np.max(np.abs(xi))
    # The path from the body velocity (trapezoidal rule on 32 samples a period: O(h^2)).
    x, y, _ = world_path(rb.w, rb.v[:, :2], rb.t, fr.yaw_radius)
    scale = np.max(np.abs(rw.w))
    assert np.max(np.abs(x - rw.w[:, 0])) < 1e-3 * scale
    assert np.max(np.abs(y - rw.w[:, 1])) < 1e-3 * scale


@pytest.mark.parametrize('posture', sorted(POSTURES))
def test_body_bilinear_is_the_taylor_expansion_of_the_drag(posture):
    # The body-frame drag matrix P^T G(eta + T vt) P of the literal appendix matrices
    # against A0 + L(vt) (first order) and Q(vt) (second order): halving vt divides the
    # remainder by at least ~4 (A, O(|vt|^2)) and ~8 (Q, O(|vt|^3)).
    chain, eta = _chain(), POSTURES[posture]
    n = chain.n
    fr = BodyFrame(chain, eta)
    M = body_matrices(chain, eta)
    P = np.zeros((n + 2, n + 2))
    P[:n, :n - 1] = fr.T
    P[:n, n + 1] = 1.0 / fr.yaw_radius
    P[n, n - 1] = P[n + 1, n] = 1.0
    direction = np.linspace(-1.0, 1.3, n - 1)
    errors = []
    for h in (1e-2, 5e-3):
        vt = h * direction
        th = eta + fr.T @ vt
        RN = np.hstack((chain.R(th), chain.N(th)))
        G = P.T @ (RN.T @ (chain.gamma[:, None] * RN)) @ P
        A = M['A0'] + np.einsum('aij,j->ia', M['Lambda'], vt)
        Q = M['Q0'] + M['Q1'] @ vt + np.einsum('i,abij,j->ab', vt, M['Q2'], vt)
        errors.append((np.abs(G[:n - 1, n - 1:] - A), np.abs(G[n - 1:, n - 1:] - Q)))
    (a1, q1), (a2, q2) = errors
    scale_a = np.max(np.abs(M['Lambda'])) * 1e-2
    ok_a = (a2 <= a1 / 3.5) | (a1 < 1e-9 * scale_a)
    assert np.all(ok_a)
    assert np.all((q2 <= q1 / 7.0) | (q1 < 1e-12 * np.max(np.abs(M['Q0']))))
    # The shape blocks at vt = 0 are the world ones seen through T.
    D1 = chain.drag_blocks(eta)[0]
    assert np.allclose(G[:n - 1, :n - 1], fr.T.T @ D1 @ fr.T, rtol=1e-2, atol=0)


@pytest.mark.parametrize('posture', sorted(POSTURES))
def test_body_frame_structure(posture):
    chain, eta = _chain(), POSTURES[posture]
    fr = BodyFrame(chain, eta)
    J = chain.inertia_matrix(eta)
    e = np.ones(chain.n)
    assert np.allclose(fr.T.T @ J @ e, 0, atol=1e-14 * np.max(J))   # no yaw-joint inertia
    assert np.allclose(chain.B.T @ fr.T, np.eye(chain.n - 1))
    assert abs(fr.heading_weights @ e - 1) < 1e-14
    assert np.allclose(fr.link_angles(fr.phi_eta), eta)
    yaw = yaw_terms(chain, eta)
    # The yaw column summed over the links is the yaw-yaw drag (0th and 1st order).
    assert np.isclose(yaw['G0'].sum(), yaw['Q33'][0], rtol=1e-12)
    assert np.allclose(yaw['G1'].sum(axis=0), yaw['Q33'][1], atol=1e-12 * yaw['Q33'][0])
    assert np.allclose(yaw['G0'], chain.drag_blocks(eta)[0] @ e, rtol=1e-12, atol=0)


def test_straight_and_bow_optima_against_the_world_frame(bow):
    # Straight leech: both forms plan nearly the same gait (docs/steering.md gives the
    # figures); the heading oscillation of the world optimum is 1 % of its joint amplitude.
    out = {}
    for frame in ('world', 'body'):
        sc = load_scenario('leech', {'link_chain.frame': frame})
        out[frame] = sc.plan().gait
    assert abs(out['body'].cost / out['world'].cost - 1) < 0.01
    assert abs(out['body'].omega / out['world'].omega - 1) < 0.1
    # The world optimum's joint motion, seen by the body model, keeps its speed to 1 %.
    sw = load_scenario('leech')
    sb = load_scenario('leech', {'link_chain.frame': 'body'})
    phi = sw.bundle.extras['chain'].B.T @ out['world'].theta_hat
    assert abs(steady_speed(sb.model, phi, out['world'].omega) / -0.157 - 1) < 0.01
    # Bow: the world optimum has no heading oscillation (symmetric flapping), and the body
    # model predicts exactly its speed: the two bilinearizations differ only through the
    # heading's oscillation.
    sw, sb, g = bow
    fr = sb.bundle.extras['body_frame']
    assert abs(fr.heading_weights @ g.theta_hat) < 1e-9 * np.linalg.norm(g.theta_hat)
    phi = sw.bundle.extras['chain'].B.T @ g.theta_hat
    assert abs(steady_speed(sb.model, phi, g.omega) / g.speed - 1) < 1e-6


def test_the_forms_differ_only_through_the_heading():
    # The body model's forward forms are the world forms restricted to the joint directions
    # T: a world gait with its heading part removed (theta_hat - e psi_hat = T phi_hat) has
    # the same predicted speed in both, so the whole difference of the two predictions is
    # the heading's cross terms (docs/steering.md gives their size for the leech).
    sw = load_scenario('leech')
    sb = load_scenario('leech', {'link_chain.frame': 'body'})
    g = sw.plan().gait
    fr = sb.bundle.extras['body_frame']
    phi = sw.bundle.extras['chain'].B.T @ g.theta_hat
    psi = fr.heading_weights @ g.theta_hat
    assert np.allclose(g.theta_hat, fr.T @ phi + psi)
    world_without_heading = steady_speed(sw.model, fr.T @ phi, g.omega)
    assert abs(world_without_heading / steady_speed(sb.model, phi, g.omega) - 1) < 1e-10
    assert abs(psi) > 1e-3 * np.linalg.norm(phi)        # the straight optimum does yaw


def test_prescribed_joints_free_heading_matches_the_world_plant_when_symmetric(bow):
    # Shape input: the world plant prescribes every link angle (heading included), the body
    # plant only the joints and integrates the heading from the angular momentum.  For the
    # symmetric bow flap (no heading oscillation, no mean yaw torque by mirror symmetry) the
    # free heading stays put and the two nonlinear speeds agree to integration accuracy.
    sw, sb, g = bow
    phi = sw.bundle.extras['chain'].B.T @ g.theta_hat
    gb = Gait(g.omega, g.u_hat, phi, sb.model.eta, sb.model.B, speed=g.speed)
    rw = sim.simulate(sw.bundle.nonlinear, g, periods=2, mode='shape', samples_per_period=16)
    rb = sim.simulate(sb.bundle.nonlinear, gb, periods=2, mode='shape', samples_per_period=16,
                      dt=rw.dt)
    assert np.max(np.abs(rb.w[:, 2])) < 1e-9
    assert abs(rb.average_speed() / rw.average_speed() - 1) < 1e-6
