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

"""Random bilinear rectifiers and independent cost evaluation for core tests."""

import numpy as np

from rectifier_ros.core.model import BilinearRectifier


def random_model(n=4, ell=None, seed=0, p=1, skew=0.7, stiffness=True, sym=0.3):
    """Return a random, physically plausible rectifier (PD inertia, damping, drag Gram)."""
    rng = np.random.default_rng(seed)
    ell = n if ell is None else ell
    a = rng.normal(size=(n, n))
    J = 0.1 * (a @ a.T / n + np.eye(n))
    b = rng.normal(size=(n, n))
    D = b @ b.T / n + 2.0 * np.eye(n)
    if stiffness:
        k = rng.normal(size=(n, n))
        K = 0.5 * k @ k.T / n
    else:
        K = np.zeros((n, n))
    B = rng.normal(size=(n, ell))
    sym_scale = sym
    sym_part = rng.normal(size=(p, n, n))
    sym_part = 0.5 * (sym_part + np.swapaxes(sym_part, 1, 2))
    sk = rng.normal(size=(p, n, n))
    sk = 0.5 * (sk - np.swapaxes(sk, 1, 2))
    Lam = sym_part * sym_scale + skew * sk
    q = rng.normal(size=(n, n))
    Q2 = np.zeros((p, p, n, n))
    # Q_1 >= Lambda^T D^-1 Lambda keeps the drag Gram matrix [[D, L(th)], [L(th)^T, Q(th)]]
    # positive semidefinite, as a real environment force (2.4) is: the input power
    # is then bounded below on the speed constraint.
    Q2[0, 0] = Lam[0].T @ np.linalg.solve(D, Lam[0]) + 0.05 * q @ q.T / n
    Q0 = np.eye(p) * (0.5 + rng.random())
    return BilinearRectifier(J=J, D=D, K=K, B=B, Lambda=Lam, Q0=Q0, Q2=Q2, m=1.0 + rng.random(),
                             name=f'random(n={n}, l={ell}, seed={seed})')


def direct_cost(model, objective_pi, omega, u_hat, speed):
    """
    Cost and predicted speed of an input phasor, from first principles.

    theta_hat = Z(omega)^-1 B u_hat, cost = 1/2 [theta; u]^* Pi [theta; u] (Lemma 6),
    speed = Re(theta^* S theta) / (theta^* Q_1 theta + 2 a_1) (4.10).
    """
    Z = (speed * model.Lambda[0] + model.K + 1j * omega * model.D - omega ** 2 * model.J)
    th = np.linalg.solve(Z, model.B @ u_hat)
    xi = np.concatenate((th, u_hat))
    cost = 0.5 * np.real(np.vdot(xi, objective_pi(omega) @ xi))
    lam = model.Lambda[0]
    S = 1j * omega * 0.5 * (lam - lam.T)
    v = np.real(np.vdot(th, S @ th)) / (np.real(np.vdot(th, model.Qd @ th)) + 2 * model.a1)
    return cost, v, th
