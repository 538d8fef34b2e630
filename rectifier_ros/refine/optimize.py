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
The local problem on the nonlinear periodic motion, solved by SQP from a warm start.

.. math::

    \min_{\omega, \hat\phi}\ c(\omega, \hat\phi) \quad \text{s.t.} \quad
    \bar v_x = \nu_k, \ [\bar v_y = 0,\ \bar\Omega = 0], \ [a(\hat\vartheta_1) \le a_{max}]

with every function evaluated on the periodic steady state
(:mod:`.collocation`), its gradient exact (implicit function theorem and
complex-step partials).  Variables are scaled: :math:`\log(\omega/\omega_0)`
and :math:`\hat\phi/a_0`.  :func:`run_sqp` is one SLSQP solve (scipy) at one
target :math:`\nu_k`; the continuation in :mod:`.refine` calls it along a
path of targets.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .baselines import PeriodicSolveError
from .collocation import COST, LATERAL, SPEED, YAW

#: SLSQP settings: tolerance on the scaled cost, iteration cap per continuation step.
SQP_FTOL = 1e-12
SQP_MAX_ITER = 500


@dataclass
class Scaling:
    """Scaled variables ``x = [log(omega / omega0), Re phi / a0, Im phi / a0]``."""

    omega0: float
    a0: float
    cost0: float
    speed0: float

    def to_p(self, x):
        """Return the gait parameters ``p`` of ``x``."""
        return np.concatenate(([self.omega0 * np.exp(x[0])], self.a0 * x[1:]))

    def to_x(self, p):
        """Return ``x`` of the gait parameters ``p``."""
        return np.concatenate(([np.log(p[0] / self.omega0)], p[1:] / self.a0))

    def dp_dx(self, x):
        """Diagonal of ``dp/dx``."""
        d = np.full(x.size, self.a0)
        d[0] = self.omega0 * np.exp(x[0])
        return d


class Problem:
    """
    Cost and constraints of the refinement in scaled variables, cached per point.

    ``held``: which of ``'lateral'`` (speed) and ``'yaw'`` (rate) are held at
    zero besides the forward speed.  ``amplitude``: None or ``(measure, bound)``
    with measure ``'shape_norm'``, ``'shape_max'``, ``'actuator_norm'`` or
    ``'actuator_max'`` on the first harmonics (the planner's amplitude measures).
    """

    def __init__(self, evaluator, scaling, held=(), amplitude=None):
        self.ev = evaluator
        self.col = evaluator.col
        self.sc = scaling
        self.held = tuple(held)
        self.amplitude = amplitude
        self.target = scaling.speed0
        self._x = None
        self._cache = None
        self.evaluations = 0

    def _at(self, x):
        if self._x is None or not np.array_equal(x, self._x):
            p = self.sc.to_p(x)
            guess = None
            if self._cache is not None:
                # First-order prediction of the periodic motion from the last point.
                last, _, _, dy_dp = self._cache
                guess = last.y + dy_dp @ (p - last.p)
            motion = self.ev.motion(p, guess)
            g, dg, dy_dp = self.col.gradients(p, motion.y)
            self._x = np.array(x)
            self._cache = (motion, g, dg * self.sc.dp_dx(x)[None, :], dy_dp)
            self.evaluations += 1
        return self._cache

    def motion(self, x):
        """Return the :class:`~.baselines.Motion` at ``x``."""
        return self._at(x)[0]

    def cost(self, x):
        """Return the scaled cost."""
        return self._at(x)[1][COST] / self.sc.cost0

    def cost_grad(self, x):
        """Return the gradient of the scaled cost."""
        return self._at(x)[2][COST] / self.sc.cost0

    def equalities(self, x):
        """Return the scaled equality constraints (speed [, lateral, yaw])."""
        g = self._at(x)[1]
        v = abs(self.sc.speed0)
        out = [(g[SPEED] - self.target) / v]
        if 'lateral' in self.held:
            out.append(g[LATERAL] / v)
        if 'yaw' in self.held:
            out.append(g[YAW] / self.sc.omega0)
        return np.array(out)

    def equalities_jac(self, x):
        """Return the Jacobian of :meth:`equalities`."""
        dg = self._at(x)[2]
        v = abs(self.sc.speed0)
        rows = [dg[SPEED] / v]
        if 'lateral' in self.held:
            rows.append(dg[LATERAL] / v)
        if 'yaw' in self.held:
            rows.append(dg[YAW] / self.sc.omega0)
        return np.array(rows)

    def _amplitude_parts(self, x):
        g, dg = self._at(x)[1:3]
        n = self.col.system.n
        re, im = g[4:4 + n], g[4 + n:4 + 2 * n]
        dre, dim = dg[4:4 + n], dg[4 + n:4 + 2 * n]
        measure, bound = self.amplitude
        if measure.startswith('actuator'):
            B = self.col.system.B
            re, im, dre, dim = B.T @ re, B.T @ im, B.T @ dre, B.T @ dim
        sq = re * re + im * im
        dsq = 2.0 * (re[:, None] * dre + im[:, None] * dim)
        if measure.endswith('norm'):
            total = np.array([1.0 - np.sum(sq) / bound ** 2])
            return total, -np.sum(dsq, axis=0)[None] / bound ** 2
        return 1.0 - sq / bound ** 2, -dsq / bound ** 2

    def inequalities(self, x):
        """Return the scaled amplitude constraints (>= 0)."""
        return self._amplitude_parts(x)[0]

    def inequalities_jac(self, x):
        """Return the Jacobian of :meth:`inequalities`."""
        return self._amplitude_parts(x)[1]

    def constraints(self):
        """Return the SLSQP constraint dicts."""
        out = [{'type': 'eq', 'fun': self.equalities, 'jac': self.equalities_jac}]
        if self.amplitude is not None:
            out.append({'type': 'ineq', 'fun': self.inequalities, 'jac': self.inequalities_jac})
        return out

    def kkt_residual(self, x, active_tol=1e-8):
        r"""
        Relative stationarity residual :math:`\|\nabla c - A^\top\lambda\| / \|\nabla c\|`.

        ``A``: the equality constraints and the active inequalities, ``lambda``
        their least-squares multipliers (inequality multipliers must be >= 0 to
        count: a negative one leaves the residual as if the constraint were absent).
        """
        grad = self.cost_grad(x)
        rows = [self.equalities_jac(x)]
        n_eq = rows[0].shape[0]
        if self.amplitude is not None:
            val, jac = self._amplitude_parts(x)
            rows.append(jac[val <= active_tol])
        A = np.vstack(rows)
        lam = np.linalg.lstsq(A.T, grad, rcond=None)[0]
        if A.shape[0] > n_eq and np.any(lam[n_eq:] < 0):
            A = A[:n_eq]
            lam = np.linalg.lstsq(A.T, grad, rcond=None)[0]
        return float(np.linalg.norm(grad - A.T @ lam) / max(np.linalg.norm(grad), 1e-300))


def run_sqp(problem, x0, target, max_iter=SQP_MAX_ITER, ftol=SQP_FTOL):
    """
    One SLSQP solve at speed ``target`` from ``x0``; returns ``(x, ok, message, iterations)``.

    A periodic steady state that cannot be found during the search ends it
    (``ok`` False, the message says where).
    """
    problem.target = float(target)
    try:
        res = minimize(problem.cost, x0, jac=problem.cost_grad, method='SLSQP',
                       constraints=problem.constraints(),
                       options={'maxiter': int(max_iter), 'ftol': ftol})
    except PeriodicSolveError as exc:
        return np.array(x0), False, f'SLSQP stopped: {exc}', 0
    ok = bool(res.success) and bool(np.all(np.abs(problem.equalities(res.x)) < 1e-6))
    return res.x, ok, f'SLSQP: {res.message}', int(res.nit)
