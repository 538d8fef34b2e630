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
Stability of the explicit RK4 step (:mod:`rectifier_ros.core.stepper`).

RK4 is stable for a step :math:`h` while :math:`|R(h\lambda)| \le 1`,
:math:`R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`, for every eigenvalue
:math:`\lambda` of the Jacobian of the right-hand side:
:func:`rk4_step_limit` computes that bound from the whole Jacobian at one
state (a linearization by central differences), :func:`spectral_radius`
estimates :math:`\max|\lambda|` from a few Jacobian-vector products
(cheap enough to repeat as the state moves).  For a nonlinear plant both
are local: the limit at the nominal posture at rest does not bound the
step elsewhere.
"""

import math

import numpy as np

from .stepper import _check_mode, _check_vector, _diverged


def _rk4_radius(direction):
    """Largest ``r`` with ``|R(r * direction)| <= 1`` for the RK4 polynomial R."""
    lo, hi = 0.0, 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        z = mid * direction
        if abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24) <= 1.0 + 1e-12:
            lo = mid
        else:
            hi = mid
    return lo


def rk4_step_limit(plant, mode='torque', x=None, u=None, control=None):
    r"""
    Estimate the largest stable RK4 step of ``plant`` near the state ``x``.

    The right-hand side is linearized by central differences at ``x``
    (default: nominal posture at rest) and input ``u`` (default zero) or,
    in torque mode, the state feedback ``u = control(0, x)`` (closed loop); for
    every eigenvalue :math:`\lambda` with :math:`\Re\lambda < 0` the step
    :math:`h` must keep :math:`|R(h\lambda)| \le 1` with
    :math:`R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`.  Returns the smallest
    such bound in s (``inf`` if the linearization has no decaying mode).
    For a nonlinear plant this is a local estimate: stay well below it.
    """
    mode = _check_mode(mode)
    n, p, ell = int(plant.n), int(plant.p), int(plant.n_actuators)
    x = plant.initial_state() if x is None else _check_vector(x, 'x', 2 * n + 2 * p)
    u = np.zeros(ell) if u is None else _check_vector(u, 'u', ell)
    if mode == 'torque' and control is not None:
        def f(z):
            return plant.rhs_torque(0.0, z, control(0.0, z))
        z0 = np.array(x, dtype=float)
    elif mode == 'torque':
        def f(z):
            return plant.rhs_torque(0.0, z, u)
        z0 = np.array(x, dtype=float)
    else:
        theta, theta_dot = x[:n], x[n:2 * n]

        def f(z):
            return plant.rhs_shape(0.0, z, theta, theta_dot)
        z0 = np.array(x[2 * n:], dtype=float)
    jac = np.empty((z0.size, z0.size))
    for i in range(z0.size):
        eps = 1e-6 * max(1.0, abs(z0[i]))
        zp, zm = z0.copy(), z0.copy()
        zp[i] += eps
        zm[i] -= eps
        jac[:, i] = (f(zp) - f(zm)) / (2 * eps)
    if not np.all(np.isfinite(jac)):
        raise _diverged(0.0, 'linearization for the step limit')
    eig = np.linalg.eigvals(jac)
    scale = max(np.max(np.abs(eig)), np.finfo(float).tiny)
    limit = math.inf
    for lam in eig:
        if lam.real < -1e-9 * scale:
            limit = min(limit, _rk4_radius(lam / abs(lam)) / abs(lam))
    return limit


def spectral_radius(f, x, fx=None, v=None, iterations=2):
    r"""
    Estimate the spectral radius of the Jacobian of ``f`` at ``x`` by power iteration.

    Each iteration takes one forward difference :math:`J v \approx (f(x +
    \epsilon v) - f(x)) / \epsilon` of the unit vector ``v`` and sets
    :math:`\rho = \|J v\|`, :math:`v \leftarrow J v / \|J v\|`; warm-started
    with the ``v`` it returns, the estimate converges to the eigenvalue of
    largest modulus over successive calls (for a complex pair
    :math:`\|J v\|` stays near :math:`|\lambda|`).  RK4 is stable for
    :math:`h |\lambda| \lesssim 2.5` in the left half plane (see
    :func:`rk4_step_limit` for the exact radius), so ``h * rho`` well below
    that keeps a step stable at this state.  Returns ``(rho, v)``; ``fx`` is
    ``f(x)`` if known.
    """
    x = np.asarray(x, dtype=float)
    fx = f(x) if fx is None else fx
    if v is None or not np.all(np.isfinite(v)) or not np.any(v):
        v = np.ones_like(x)
    v = v / np.linalg.norm(v)
    eps = 1e-7 * max(1.0, float(np.linalg.norm(x)))
    rho = 0.0
    for _ in range(max(int(iterations), 1)):
        w = (f(x + eps * v) - fx) / eps
        norm = float(np.linalg.norm(w))
        if not math.isfinite(norm):
            return math.inf, v
        if norm == 0.0:
            return 0.0, v
        rho, v = norm, w / norm
    return rho, v
