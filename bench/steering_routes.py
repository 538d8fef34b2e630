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

r"""
Why the turning route is the curved posture: route 2 measured (docs/steering.md).

Route 2 would impose the averaged (3.3) on axes 1 and 3 at each frequency,
:math:`\hat\vartheta^*G_i\hat\vartheta = -(Q_0\bar\xi)_i` with :math:`G_i =
\tfrac12\sum_k Q^{(2)}_{ik}\bar\xi_k - \tfrac12 j\omega S_i`.  About the straight
posture the mirror symmetry (y -> -y, joint angles -> -joint angles, yaw -> -yaw)
makes every quadratic yaw form vanish: :math:`G_3 = 0` at every frequency, so no
sinusoid about a straight body has a mean yaw torque and route 2 cannot turn
without a posture bias.  Prints :math:`\max_\omega\|G_3\|/\|G_1\|` at the
straight and at a curved posture, and at the curved posture of route 1 compares
Theorem 1 with route 2: the lossless dual :math:`\max\lambda^\top c` s.t.
:math:`X - \lambda_1G_1 - \lambda_2G_3 \succeq 0` at the best single frequency,
and the same dual with the constraint at every frequency of a grid (the bound over
any mix of harmonics: the two-harmonic gap), as JSON.
"""

import json
import sys

import numpy as np
from rectifier_ros.core import pencil
from rectifier_ros.core.objectives import make_objective
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.models.link_chain.body_bilinear import body_bilinearize
from rectifier_ros.models.link_chain.turning import curved_posture, plan_turn
from rectifier_ros.scenarios import load_scenario
from scipy.optimize import minimize_scalar


def forms(model, objective, omega, xi):
    """Cost form X (over theta_hat; fully actuated) and the constraint forms G1, G3, c."""
    Z = model.impedance(omega, xi[0])
    Tu = np.linalg.solve(model.B.T @ model.B, model.B.T) @ Z
    X = objective.quadratic(model, np.array([omega]), None, Tu[None])[0]
    G, c = [], []
    for i in (0, 2):
        lam = model.Lambda[i]
        S = 0.5 * (lam - lam.T)
        Gi = 0.5 * np.einsum('kab,k->ab', model.Q2[i], xi) - 0.5j * omega * S
        G.append(0.5 * (Gi + Gi.conj().T))
        c.append(-(model.Q0 @ xi)[i])
    return 0.5 * (X + X.conj().T), G, np.array(c)


def plain_average(model, theta_hat, omega):
    """Average velocity of the plain (3.3) on every axis (no first-harmonic velocity term)."""
    th = np.asarray(theta_hat, dtype=complex)
    Qbar = model.Q0 + 0.5 * np.real(np.einsum('i,abij,j->ab', th.conj(), model.Q2, th))
    tau = 0.5 * np.real(np.einsum('i,aij,j->a', (1j * omega * th).conj(), model.Lambda, th))
    return -np.linalg.solve(Qbar, tau)


def lam1(stack_X, stack_G1, stack_G3, l2, c1, shift):
    """
    Largest lambda_1 with X - l2 G3 - lambda_1 G1 >= 0 at each frequency (c1 > 0).

    -inf where no lambda_1 works (the primal is unbounded), +inf where every one does
    (the frequency cannot meet the constraints), as :class:`Problem` reads Lemma 2.
    """
    sol = pencil.max_lambda(stack_X - l2 * stack_G3, stack_G1 / c1, shift=shift,
                            vectors=False, polish=False)
    return np.where(sol.status == pencil.OK, sol.lam / c1,
                    np.where(sol.status == pencil.UNBOUNDED, -np.inf, np.inf))


def route2_at(model, obj, omegas, xi, shift, cost_scale):
    """Single-frequency and two-harmonic dual values of route 2 (constraints on axes 1, 3)."""
    parts = [forms(model, obj, w, xi) for w in omegas]
    X = np.stack([q[0] for q in parts])
    G1 = np.stack([q[1][0] for q in parts])
    G3 = np.stack([q[1][1] for q in parts])
    c1, c3 = parts[0][2]
    span = 20.0 * cost_scale / abs(c3)
    grid = np.linspace(-span, span, 81)
    step = grid[1] - grid[0]

    def dual_values(l2, sl=slice(None)):
        return c1 * lam1(X[sl], G1[sl], G3[sl], l2, c1, shift) + c3 * l2

    vals = np.array([dual_values(l2) for l2 in grid])       # (l2, omega)

    def refine(fun, centre):
        res = minimize_scalar(lambda x: -fun(x), bounds=(centre - step, centre + step),
                              method='bounded', options={'xatol': step * 1e-8})
        return -res.fun, res.x

    # Single frequency: max over l2 per frequency (concave), then the cheapest frequency.
    coarse = vals.max(axis=0)
    best = []
    for k in np.argsort(coarse)[:3]:
        v, x = refine(lambda l2, k=k: float(dual_values(l2, slice(k, k + 1))[0]),
                      grid[int(np.argmax(vals[:, k]))])
        best.append((v, float(omegas[k]), x))
    single, omega_single, l2_single = min(best)
    # Two harmonics (any mix of frequencies): the dual with the constraint at all of them.
    mix, l2_mix = refine(lambda l2: float(np.min(dual_values(l2))),
                         grid[int(np.argmax(vals.min(axis=1)))])
    return {'cost_single': single, 'omega_single': omega_single, 'lambda2_single': l2_single,
            'cost_two_harmonic_bound': mix, 'lambda2_two_harmonic': float(l2_mix),
            'gap_relative': float((single - mix) / single)}


def main():
    sc = load_scenario('leech', {'link_chain.frame': 'body'})
    chain = sc.bundle.extras['chain']
    obj = make_objective('power')
    speed = -0.157
    omegas = np.geomspace(5.0, 80.0, 25)
    out = {}
    for label, kappa in (('straight', 0.0), ('curved (kappa = -2.03 1/m)', -2.0345895558550833)):
        eta = curved_posture(chain, np.zeros(chain.n), kappa)
        model = body_bilinearize(chain, eta)
        xi = np.array((speed, 0.0, 0.0))
        ratio = []
        for w in omegas:
            _, (G1, G3), _ = forms(model, obj, w, xi)
            ratio.append(np.linalg.norm(G3, 2) / np.linalg.norm(G1, 2))
        out[label] = {'yaw_form_over_speed_form_max': float(np.max(ratio)),
                      'Q0_forward_yaw': float(model.Q0[0, 2]),
                      'Q0_yaw_yaw': float(model.Q0[2, 2])}
    tp = plan_turn(chain, np.zeros(chain.n), speed, 0.5, sc.solve_kwargs())
    out['route1_curvature_for_0.5'] = tp.curvature
    # Route 2 at the route-1 posture, both with the plain (3.3): the route-1 gait (Theorem 1,
    # one constraint) fixes the average velocity; route 2 imposes its axes 1 and 3.
    model = tp.model
    res = solve_optimal_gait(model, 'power', speed)
    g = res.gait
    xi = plain_average(model, g.theta_hat, g.omega)
    shift = obj.definite_shift(model, speed)
    r2 = route2_at(model, obj, np.geomspace(10.0, 40.0, 31), xi, shift, g.cost)
    out['route1_at_curved_posture'] = {'cost': g.cost, 'omega': g.omega,
                                       'yaw_rate_plain_average': float(xi[2] / tp.yaw_radius)}
    out['route2_at_curved_posture'] = r2
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == '__main__':
    main()
