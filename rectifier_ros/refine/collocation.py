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
The periodic steady state of a joint-prescribed link chain by Fourier collocation.

Gait parameters ``p = [omega, Re phi_hat (l), Im phi_hat (l)]``.  Unknowns
``y = [Q (N x r), V (N x 2), Omega]``: the free shape coordinates
:math:`q = [\alpha, q_u]` (:mod:`.chain`) and the body-frame velocity at the
``N`` collocation phases, and the mean yaw rate :math:`\bar\Omega`
(:math:`\alpha(t) = \bar\Omega t + \alpha_p(t)`, :math:`\alpha_p` periodic).
The residual :math:`R(p, y) = 0` collects, at every phase,

.. math::

    Z^\top\tau = 0, \qquad m(\dot v_b + \dot\alpha J_2 v_b) + N^\top\xi = 0,

with :math:`\dot q = \omega D Q + \bar\Omega e_1`, :math:`\ddot q = \omega^2 D^2 Q`,
:math:`\dot v_b = \omega D V` (:mod:`.fourier`), and the gauge
:math:`\mathrm{mean}(\alpha_p) = 0` (the body's mean link angle over a period is
its nominal one, as the bilinear theory's zero-mean :math:`\vartheta`).  The
system is square; :meth:`PeriodicCollocation.solve` runs Newton on it.

Outputs ``g(p, y)``: the cycle-average cost (:class:`.fourier.HarmonicCost`)
of :math:`[\vartheta; u]`, the period-averaged velocity
:math:`\bar v = \mathrm{mean}_i R(\alpha_p(t_i)) v_b(t_i)` (forward, lateral:
the world velocity when :math:`\bar\Omega = 0`), :math:`\bar\Omega`, and the
first harmonics :math:`\hat\vartheta_1, \hat u_1`.  Derivatives of ``R`` and
``g`` are complex-step exact (:func:`.fourier.complex_step_jacobian`);
:meth:`PeriodicCollocation.gradients` eliminates ``y`` by the implicit
function theorem.
"""

import math

import numpy as np
import scipy.linalg as sla

from .fourier import (COMPLEX_STEP, complex_step_jacobian, differentiation_matrix,
                      HarmonicCost, phases)

#: Newton on R(p, y) = 0 stops when the step is below this (rad; m/s and rad/s per
#: ``length * omega`` and ``omega``); convergence is quadratic, so R is then at rounding.
NEWTON_TOL = 1e-11
NEWTON_MAX_ITER = 30

#: Output rows of ``g``: cost, forward and lateral speed, yaw rate, then the harmonics.
COST, SPEED, LATERAL, YAW = 0, 1, 2, 3


class PeriodicCollocation:
    """
    Residual, outputs and their derivatives for one chain, objective and grid size.

    Parameters
    ----------
    system : PrescribedJointChain
        The joint-prescribed chain.
    terms : list of (int, ndarray)
        The objective as :func:`.fourier.polynomial_terms`.
    count : int
        Collocation points per period (odd).

    """

    def __init__(self, system, terms, count):
        self.system = system
        self.count = int(count)
        self.tau = phases(self.count)
        self.D = differentiation_matrix(self.count)
        self.D2 = self.D @ self.D
        self.cost_model = HarmonicCost(terms, self.count)
        s = system
        self.n_p = 2 * s.ell + 1
        self.n_y = self.count * s.r + 2 * self.count + 1
        self.n_g = 4 + 2 * s.n + 2 * s.ell
        self.J2 = np.array([[0.0, -1.0], [1.0, 0.0]])
        self._e1 = np.zeros(s.r)
        self._e1[0] = 1.0

    # -- layout ------------------------------------------------------------------------
    def split_p(self, p):
        """Return ``omega (...), phi_re (..., l), phi_im (..., l)``."""
        ell = self.system.ell
        return p[..., 0], p[..., 1:1 + ell], p[..., 1 + ell:]

    def split_y(self, y):
        """Return ``Q (..., N, r), V (..., N, 2), Omega (...)``."""
        N, r = self.count, self.system.r
        Q = y[..., :N * r].reshape(y.shape[:-1] + (N, r))
        V = y[..., N * r:N * r + 2 * N].reshape(y.shape[:-1] + (N, 2))
        return Q, V, y[..., -1]

    def pack_y(self, Q, V, omega_bar):
        """Inverse of :meth:`split_y`."""
        return np.concatenate((np.ravel(Q), np.ravel(V), [omega_bar]))

    @staticmethod
    def pack_p(omega, phi_hat):
        """Return ``p`` from a frequency and joint phasors."""
        phi_hat = np.asarray(phi_hat, dtype=complex)
        return np.concatenate(([float(omega)], phi_hat.real, phi_hat.imag))

    # -- evaluation -----------------------------------------------------------------------
    def _prescribed(self, p):
        """Joint-prescribed parts of theta_b, theta_dot, theta_ddot and the shape (..., N, n)."""
        s = self.system
        omega, pr, pi_ = self.split_p(p)
        w = omega[..., None, None]
        phi, dphi, ddphi = s.joint_signals(pr, pi_, self.tau)
        return (s.eta + _mm(phi, s.P.T), w * _mm(dphi, s.P.T), (w * w) * _mm(ddphi, s.P.T),
                _mm(phi, s.P.T))

    def _local(self, base, qu, dq, ddq, V, dV):
        """Pointwise residuals ``(res_q (..., N, r), res_v (..., N, 2))`` and torques ``u``."""
        s = self.system
        Zt = s.Z.T
        theta_b = base[0] + _mm(qu, Zt[1:])
        tau, f = s.generalized_forces(theta_b, base[1] + _mm(dq, Zt), base[2] + _mm(ddq, Zt), V)
        res_q = _mm(tau, s.Z)
        res_v = s.m * (dV + dq[..., 0:1] * _mm(V, self.J2.T)) + f
        return res_q, res_v, _mm(tau, s.P)

    def _derivatives(self, p, y):
        """Return the pointwise inputs ``qu, dq, ddq, V, dV`` of :meth:`_local` (..., N, .)."""
        omega = p[..., 0][..., None, None]
        Q, V, omega_bar = self.split_y(y)
        dQ = omega * _lmm(self.D, Q)
        dQ = dQ + omega_bar[..., None, None] * self._e1
        return Q[..., 1:], dQ, omega * omega * _lmm(self.D2, Q), V, omega * _lmm(self.D, V)

    def residual(self, p, y):
        """Return ``R(p, y)`` (..., n_y) (module docstring)."""
        base = self._prescribed(p)
        res_q, res_v, _ = self._local(base, *self._derivatives(p, y))
        Q = self.split_y(y)[0]
        return self._pack_residual(res_q, res_v, np.mean(Q[..., 0], axis=-1))

    @staticmethod
    def _pack_residual(res_q, res_v, gauge):
        return np.concatenate((res_q.reshape(res_q.shape[:-2] + (-1,)),
                               res_v.reshape(res_v.shape[:-2] + (-1,)), gauge[..., None]),
                              axis=-1)

    def evaluate(self, p, y):
        """
        Return ``(R, g, u)`` for batches ``p`` (..., n_p) and ``y`` (..., n_y).

        ``R`` (..., n_y) is the residual, ``g`` (..., n_g) the outputs (module
        docstring: cost, speed, lateral, yaw, Re/Im theta_hat_1, Re/Im u_hat_1)
        and ``u`` (..., N, l) the joint torques at the collocation phases.
        """
        s = self.system
        base = self._prescribed(p)
        res_q, res_v, u = self._local(base, *self._derivatives(p, y))
        Q, V, omega_bar = self.split_y(y)
        R = self._pack_residual(res_q, res_v, np.mean(Q[..., 0], axis=-1))
        alpha = Q[..., 0]
        ca, sa = np.cos(alpha), np.sin(alpha)
        vx = np.mean(ca * V[..., 0] - sa * V[..., 1], axis=-1)
        vy = np.mean(sa * V[..., 0] + ca * V[..., 1], axis=-1)
        x = np.concatenate((base[3] + _mm(Q, s.Z.T), u), axis=-1)
        cost = self.cost_model.cost(p[..., 0], x)
        _, a, b = self.cost_model.transform(x)
        g = np.concatenate((np.stack((cost, vx, vy, omega_bar), axis=-1),
                            a[..., 0, :s.n], b[..., 0, :s.n], a[..., 0, s.n:],
                            b[..., 0, s.n:]), axis=-1)
        return R, g, u

    def initial_y(self, theta_hat, speed):
        """Guess ``y`` from a bilinear shape phasor (n,) and its predicted speed."""
        s = self.system
        th = np.asarray(theta_hat, dtype=complex)
        qh = np.linalg.lstsq(s.Z, th - s.P @ (s.B.T @ th), rcond=None)[0]
        Q = (qh[None, :] * np.exp(1j * self.tau)[:, None]).real
        Q[:, 0] -= np.mean(Q[:, 0])
        V = np.zeros((self.count, 2))
        V[:, 0] = speed
        return self.pack_y(Q, V, 0.0)

    def step_scale(self, omega):
        """Scale of the Newton step per unknown (rad; m/s per length*omega; rad/s per omega)."""
        s = self.system
        N = self.count
        return np.concatenate((np.ones(N * s.r), np.full(2 * N, s.length * omega), [omega]))

    # -- derivatives ---------------------------------------------------------------------
    def _local_jacobian(self, p, y):
        """
        Pointwise values and Jacobians of ``(res_q, res_v, u)`` by the complex step.

        Inputs per point: ``[qu (r-1), dq (r), ddq (r), V (2), dV (2)]``; one
        batched evaluation perturbs each of them at every point at once.
        Returns ``(values (N, out), L (N, out, inputs))``: the real part of a
        complex-step evaluation is the unperturbed value (to O(h^2)).
        """
        r = self.system.r
        base = self._prescribed(p)
        parts = self._derivatives(p, y)
        sizes = [r - 1, r, r, 2, 2]
        total = sum(sizes)
        h = COMPLEX_STEP
        pert = []
        offset = 0
        for part, size in zip(parts, sizes):
            E = np.zeros((total, 1, size), dtype=complex)
            E[offset:offset + size, 0, :] = 1j * h * np.eye(size)
            pert.append(part[None, :, :] + E)
            offset += size
        res_q, res_v, u = self._local(base, *pert)
        out = np.concatenate((res_q, res_v, u), axis=-1)      # (inputs, N, out)
        return np.real(out[0]), np.imag(np.transpose(out, (1, 2, 0))) / h

    def _assemble(self, L, omega):
        """
        Chain rule from pointwise Jacobians ``L`` (N, out, inputs) to d/dy (N, out, n_y).

        Column layout of y: Q (N x r) row-major, V (N x 2), Omega.
        """
        N, r = self.count, self.system.r
        eye = np.eye(N)
        Lqu, Ldq = L[:, :, :r - 1], L[:, :, r - 1:2 * r - 1]
        Lddq = L[:, :, 2 * r - 1:3 * r - 1]
        Lv, Ldv = L[:, :, 3 * r - 1:3 * r + 1], L[:, :, 3 * r + 1:]
        dQ = (omega * self.D[:, None, :, None] * Ldq[:, :, None, :]
              + omega * omega * self.D2[:, None, :, None] * Lddq[:, :, None, :])
        dQ[..., 1:] += eye[:, None, :, None] * Lqu[:, :, None, :]
        dV = (eye[:, None, :, None] * Lv[:, :, None, :]
              + omega * self.D[:, None, :, None] * Ldv[:, :, None, :])
        out = L.shape[1]
        return np.concatenate((dQ.reshape(N, out, N * r), dV.reshape(N, out, 2 * N),
                               Ldq[:, :, 0:1]), axis=-1)

    def _residual_parts(self, p, y):
        """Return ``R``, ``dR/dy`` (n_y, n_y), the torques ``u`` (N, l) and ``du/dy``."""
        N, r = self.count, self.system.r
        values, L = self._local_jacobian(p, y)
        A = self._assemble(L, p[0])
        gauge = np.zeros(self.n_y)
        gauge[0:N * r:r] = 1.0 / N
        Jy = np.concatenate((A[:, :r, :].reshape(N * r, -1), A[:, r:r + 2, :].reshape(2 * N, -1),
                             gauge[None, :]), axis=0)
        Q = self.split_y(y)[0]
        R = self._pack_residual(values[:, :r], values[:, r:r + 2], np.mean(Q[:, 0]))
        return R, Jy, values[:, r + 2:], A[:, r + 2:, :]

    def residual_jacobian(self, p, y):
        """Return ``R(p, y)`` and ``dR/dy`` (n_y, n_y)."""
        R, Jy, _, _ = self._residual_parts(p, y)
        return R, Jy

    def solve(self, p, y0, tol=NEWTON_TOL, max_iter=NEWTON_MAX_ITER):
        """
        Newton on ``R(p, y) = 0`` from ``y0``; return ``(y, iterations, converged)``.

        Converged: the last step, divided by :meth:`step_scale`, is below ``tol``
        in the max norm.  A step that does not reduce ``|R|`` is halved (up to
        10 times).
        """
        p = np.asarray(p, dtype=float)
        y = np.array(y0, dtype=float)
        scale = self.step_scale(p[0])
        R, Jy = self.residual_jacobian(p, y)
        for it in range(1, max_iter + 1):
            try:
                step = sla.lu_solve(sla.lu_factor(Jy, check_finite=True), R)
            except (ValueError, np.linalg.LinAlgError):
                return y, it, False
            norm0 = np.linalg.norm(R)
            lam = 1.0
            for _ in range(10):
                y_try = y - lam * step
                R_try = self.residual(p, y_try)
                decrease = np.linalg.norm(R_try) <= norm0 * (1 - 1e-4 * lam)
                if np.all(np.isfinite(R_try)) and decrease:
                    break
                lam *= 0.5
            y = y_try
            if np.max(np.abs(lam * step) / scale) < tol:
                return y, it, bool(np.all(np.isfinite(y)))
            R, Jy = self.residual_jacobian(p, y)
        return y, max_iter, False

    def output_jacobian(self, p, y, parts=None):
        """
        Return ``(g, dg/dy)`` for the rows ``g[:4 + 2n]`` (cost, speed, lateral, yaw, theta_hat).

        The cost's gradient in the samples ``x = [shape; u]`` is analytic
        (:meth:`.fourier.HarmonicCost.gradient`); ``u``'s pointwise Jacobian is
        the complex step of :meth:`_local_jacobian`.  ``parts``: the result of
        :meth:`_residual_parts` at ``(p, y)`` if already computed.
        """
        s = self.system
        N, r, n = self.count, s.r, s.n
        omega = p[0]
        _, g, _ = self.evaluate(p, y)
        _, _, u, du = self._residual_parts(p, y) if parts is None else parts
        Q, V, _ = self.split_y(y)
        base = self._prescribed(p)
        x = np.concatenate((base[3] + Q @ s.Z.T, u), axis=-1)
        G = self.cost_model.gradient(omega, x)                    # (N, n + l)
        dcost = np.einsum('il,ily->y', G[:, n:], du)
        dcost[:N * r] += (G[:, :n] @ s.Z).ravel()
        alpha = Q[:, 0]
        ca, sa = np.cos(alpha), np.sin(alpha)
        dvx, dvy = np.zeros(self.n_y), np.zeros(self.n_y)
        dvx[0:N * r:r] = (-sa * V[:, 0] - ca * V[:, 1]) / N
        dvy[0:N * r:r] = (ca * V[:, 0] - sa * V[:, 1]) / N
        vcols = N * r + 2 * np.arange(N)
        dvx[vcols], dvx[vcols + 1] = ca / N, -sa / N
        dvy[vcols], dvy[vcols + 1] = sa / N, ca / N
        dyaw = np.zeros(self.n_y)
        dyaw[-1] = 1.0
        c1 = (2.0 / N) * self.cost_model.cos[0]
        s1 = -(2.0 / N) * self.cost_model.sin[0]
        dth_re = np.zeros((n, self.n_y))
        dth_im = np.zeros((n, self.n_y))
        for k in range(r):
            dth_re[:, k:N * r:r] = s.Z[:, k:k + 1] * c1[None, :]
            dth_im[:, k:N * r:r] = s.Z[:, k:k + 1] * s1[None, :]
        jac = np.vstack((dcost, dvx, dvy, dyaw, dth_re, dth_im))
        return g[:4 + 2 * n], jac

    def gradients(self, p, y):
        r"""
        Return ``(g, dg/dp, dy/dp)`` (``g`` rows as :meth:`output_jacobian`) where ``R = 0``.

        Implicit function theorem: :math:`dy/dp = -R_y^{-1} R_p`,
        :math:`dg/dp = g_p + g_y\,dy/dp`; ``R_p`` and ``g_p`` by one batched
        complex step over ``p``.
        """
        p = np.asarray(p, dtype=float)
        y = np.asarray(y, dtype=float)
        rows = 4 + 2 * self.system.n

        def fun(P):
            R, g, _ = self.evaluate(P, np.broadcast_to(y, (P.shape[0], y.size)))
            return np.concatenate((R, g[:, :rows]), axis=-1)
        jac_p = complex_step_jacobian(fun, p)
        Rp, gp = jac_p[:self.n_y], jac_p[self.n_y:]
        parts = self._residual_parts(p, y)
        g, gy = self.output_jacobian(p, y, parts)
        dy_dp = -sla.lu_solve(sla.lu_factor(parts[1]), Rp)
        return g, gp + gy @ dy_dp, dy_dp


def _mm(a, M):
    """Return ``a @ M`` for a batch ``a`` (..., k) as one 2-D product."""
    lead = a.shape[:-1]
    return (a.reshape(math.prod(lead), a.shape[-1]) @ M).reshape(lead + (M.shape[1],))


def _lmm(M, a):
    """Return ``M @ a`` over the second-last axis of a batch ``a`` (..., N, k)."""
    moved = np.moveaxis(a, -2, -1)
    return np.moveaxis(_mm(moved, M.T), -1, -2)
