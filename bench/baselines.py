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
Baselines the planner is measured against (issue 5), written the obvious way.

* :func:`eig_loop` -- a straightforward per-frequency loop: form X, Y exactly as
  Lemma 1 prints them, general ``scipy.linalg.eig`` of the pair, keep the real
  finite eigenvalues, take the largest lambda with X - lambda Y >= 0 (checked by
  ``eigvalsh``), then bounded Brent on the cost around the best grid point.
* :func:`multistart_slsqp` -- SLSQP over (log omega, Fourier coefficients of a
  single-harmonic u) with the averaged speed constraint (4.10), from 8 starts.
"""

import time

import numpy as np
from scipy import linalg, optimize


def _pencils_lemma1(model, pi, speed, w):
    Z = speed * model.Lambda[0] + model.K + 1j * w * model.D - w ** 2 * model.J
    P = linalg.solve(Z, model.B.astype(complex))
    G = np.vstack((P, np.eye(model.n_actuators)))
    X = 0.5 * G.conj().T @ pi(w) @ G
    lam1 = model.Lambda[0]
    H = 1j * w * 0.5 * (lam1 - lam1.T) - speed * model.Qd
    Y = P.conj().T @ H @ P / (2 * model.a1 * speed)
    return 0.5 * (X + X.conj().T), 0.5 * (Y + Y.conj().T)


def _lambda_eig(X, Y):
    if np.linalg.eigvalsh(Y)[-1] <= 1e-12 * np.linalg.norm(Y):
        return np.inf            # infeasible: z^* Y z = 1 has no solution
    vals = linalg.eig(X, Y, right=False)
    real = np.sort(vals[np.isfinite(vals) & (np.abs(vals.imag) <= 1e-9 * np.abs(vals))].real)
    scale = np.linalg.norm(X) + 1e-300
    for lam in real[::-1]:
        if np.linalg.eigvalsh(X - lam * Y)[0] >= -1e-7 * (scale + abs(lam) * np.linalg.norm(Y)):
            return lam
    return np.inf


def eig_loop(model, objective, speed, frequency_range, points=200):
    """Straightforward baseline: returns (omega, cost, evaluations, seconds)."""
    t0 = time.perf_counter()

    def pi(w):
        return objective.pi(model, [w])[0]

    def cost(w):
        return _lambda_eig(*_pencils_lemma1(model, pi, speed, w))

    grid = np.geomspace(*frequency_range, points)
    values = np.array([cost(w) for w in grid])
    k = int(np.argmin(values))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, points - 1)]
    res = optimize.minimize_scalar(cost, bounds=(a, b), method='bounded',
                                   options={'xatol': 1e-10 * a})
    return float(res.x), float(res.fun), points + int(res.nfev), time.perf_counter() - t0


def multistart_slsqp(model, objective, speed, omega0, starts=8, seed=0):
    """Local baseline: returns (best cost, costs per start, seconds)."""
    t0 = time.perf_counter()
    ell = model.n_actuators
    lam1 = model.Lambda[0]
    skew = 0.5 * (lam1 - lam1.T)

    def parts(x):
        w = np.exp(x[0])
        u = x[1:1 + ell] + 1j * x[1 + ell:]
        Z = speed * lam1 + model.K + 1j * w * model.D - w ** 2 * model.J
        th = np.linalg.solve(Z, model.B @ u)
        xi = np.concatenate((th, u))
        c = 0.5 * np.real(np.vdot(xi, objective.pi(model, [w])[0] @ xi))
        num = np.real(np.vdot(th, 1j * w * skew @ th))
        den = np.real(np.vdot(th, model.Qd @ th)) + 2 * model.a1
        return c, num - speed * den

    rng = np.random.default_rng(seed)
    costs = []
    cscale = abs(speed) * 2 * model.a1
    for _ in range(starts):
        x0 = np.concatenate(([np.log(omega0) + rng.normal(scale=1.0)],
                             rng.normal(size=2 * ell)))
        # Scale the random input so that it meets the speed constraint (when it can):
        # the constraint is num * s^2 = speed * (q * s^2 + 2 a_1).
        w = np.exp(x0[0])
        u = x0[1:1 + ell] + 1j * x0[1 + ell:]
        Z = speed * lam1 + model.K + 1j * w * model.D - w ** 2 * model.J
        th = np.linalg.solve(Z, model.B @ u)
        num = np.real(np.vdot(th, 1j * w * skew @ th))
        q = np.real(np.vdot(th, model.Qd @ th))
        s2 = 2 * model.a1 * speed / (num - speed * q) if num != speed * q else -1
        s = np.sqrt(s2) if s2 > 0 else 1.0
        x0[1:] *= s
        # Optimize in variables of order one: u = s * xi.
        scaled = lambda y: np.concatenate(([y[0]], s * y[1:]))  # noqa: E731
        y0 = np.concatenate(([x0[0]], x0[1:] / s))
        c0 = max(abs(parts(x0)[0]), 1e-300)
        res = optimize.minimize(lambda y: parts(scaled(y))[0] / c0, y0, method='SLSQP',
                                constraints=[{'type': 'eq',
                                              'fun': lambda y: parts(scaled(y))[1] / cscale}],
                                options={'maxiter': 300, 'ftol': 1e-14})
        c, gap = parts(scaled(res.x))
        costs.append(c if abs(gap) <= 1e-6 * cscale else np.inf)
    return float(np.min(costs)), costs, time.perf_counter() - t0
