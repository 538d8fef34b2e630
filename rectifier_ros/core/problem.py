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
The optimal gait problem at fixed frequencies: the pencils X(omega), Y(omega).

For each frequency the cost is :math:`\max\{\lambda : X(\omega) \succeq
\lambda Y(\omega)\}` (Lemma 2, :func:`rectifier_ros.core.pencil.max_lambda`)
with (3.5)

.. math::

    X &= \tfrac12 \begin{bmatrix}P\\I\end{bmatrix}^*\Pi(j\omega)
                  \begin{bmatrix}P\\I\end{bmatrix}, \quad
    Y = \frac{P^*(S(\omega) - \nu Q_1)P}{2 a_1 \nu},\\
    S &= j\omega(\Lambda_1 - \Lambda_1^\top)/2, \quad
    P = (\nu\Lambda_1 + K + j\omega D - \omega^2 J)^{-1} B .

Two equivalent parametrizations of the gait are offered (``basis``):

``'input'``
    Lemma 1 as printed: the unknown is the input phasor :math:`\hat u`.
``'shape'`` (default)
    The unknown is the shape phasor restricted to the gaits the actuators can
    produce, :math:`\hat\vartheta = V\xi` with V an orthonormal basis of
    :math:`\{\hat\vartheta : N^\top Z\hat\vartheta = 0\}` (N spans the
    complement of range B) and :math:`\hat u = B^+ Z V \xi`.  It avoids
    :math:`Z^{-1}`, whose columns span many orders of magnitude for long
    chains, and is better conditioned.

:class:`Problem` assembles the pencils for a batch of frequencies, solves
them with Cholesky shifts continued from the frequencies solved before, and
gives the analytic derivative :math:`d\gamma/d\omega = \hat u^*(X' - \gamma
Y')\hat u` at :math:`\hat u^* Y\hat u = 1` (envelope theorem).
"""

import bisect
import math
import weakref

import numpy as np
from scipy.linalg import lapack

from . import pencil
from .errors import InvalidArgumentError
from .model import BilinearRectifier
from .reflectors import Complement

#: Continuation reach: a solved frequency within this (log) distance lends its shift.
CONTINUATION_REACH = np.log(2.0)


#: Per model: the speed-independent factors of the shape basis (see :func:`_actuation`).
_ACTUATION = weakref.WeakKeyDictionary()


def _actuation(model):
    """
    N (complement of range B), B^+ and the speed-independent terms of B^+ Z and Z^* N.

    Kept per model (weakly: a model's entry goes with it), since every problem of one
    model, whatever its speed and objective, shares them.
    """
    out = _ACTUATION.get(model)
    if out is None:
        U, _, _ = np.linalg.svd(model.B, full_matrices=True)
        N = U[:, model.n_actuators:]
        Bp = np.linalg.pinv(model.B)
        out = (N, Bp, 1j * (Bp @ model.D), -(Bp @ model.J), -1j * (model.D.T @ N),
               -(model.J.T @ N))
        _ACTUATION[model] = out
    return out


class Problem:
    """Pencils X(omega), Y(omega) of one model, objective and speed, batched."""

    def __init__(self, model, objective, speed, basis):
        if not isinstance(model, BilinearRectifier):
            raise InvalidArgumentError(f'model must be a BilinearRectifier, got {model!r}')
        if basis not in ('shape', 'input'):
            raise InvalidArgumentError(f"basis must be 'shape' or 'input', got {basis!r}")
        self.model = model
        self.objective = objective
        self.speed = speed
        self.basis = basis
        self.evaluations = 0
        n, ell = model.n, model.n_actuators
        self._Q1 = model.Qd
        self._skew = model.skew
        self._scale = 2.0 * model.a1 * speed
        self._shift = objective.definite_shift(model, speed)
        # The speed form H(omega) = omega H1 + H0 (speed_form) and where it may be negative.
        self._H1 = (1j / self._scale) * self._skew
        self._H0 = (-speed / self._scale) * self._Q1
        self._negative_below = self._negative_edge()
        # Frequency-independent terms of derivative(): nu Lambda_1 + K, jD, dH/dw, nu Q_1.
        self._derivative_terms = (speed * model.Lambda[0] + model.K, 1j * model.D,
                                  1j * self._skew, speed * self._Q1)
        self._seen = ([], [], [])       # solved (log omega, lam, lam_lo), sorted
        if basis == 'shape':
            N, Bp, BpZ1, BpZ2, ZhN1, ZhN2 = _actuation(model)
            base = speed * model.Lambda[0] + model.K
            # B^+ Z(omega) and Z(omega)^* N as polynomials in omega (Z = base + jwD - w^2 J).
            self._BpZ = (Bp @ base, BpZ1, BpZ2)
            self._ZhN = (base.T @ N, ZhN1, ZhN2)
            self._r = N.shape[1]
            # X over all shapes as a polynomial in omega, where the objective is one.
            coefficients = objective.shape_coefficients(model, self._BpZ)
            if coefficients:
                powers = sorted(coefficients)
                self._X_powers = np.array(powers, dtype=float)
                self._X_coefficients = np.stack([coefficients[k] for k in powers]).reshape(
                    len(powers), n * n)
            else:
                self._X_powers = None
        self._n, self._ell = n, ell

    @property
    def size(self):
        """Order of the pencils X, Y: shapes minus unactuated directions, or inputs."""
        if self.basis == 'input':
            return self._ell
        return self._n - self._r

    # -- pencils --------------------------------------------------------------
    def speed_form(self, omega):
        r"""Return H (K, n, n), the form of Y over all shapes: (S(omega) - nu Q_1) / (2 a_1 nu)."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))[:, None, None]
        return w * self._H1 + self._H0

    def _negative_edge(self):
        r"""
        Frequency below which H(omega) may be negative definite (0: nowhere, inf: everywhere).

        -H(omega) = -H_0 - omega H_1 is affine in omega, so the frequencies where it is
        positive definite form an interval; when -H_0 = L L^* is (well conditioned)
        positive definite, it is [0, 1/mu) with mu the largest eigenvalue of
        L^-1 H_1 L^-*, else no test is skipped (inf).  Only a preselection: every
        frequency below 1.001 times the edge is still proven by its own factorization.
        """
        n = self._skew.shape[0]
        c, info = lapack.zpotrf(-self._H0.astype(complex), lower=1, clean=1)
        if info != 0:
            return np.inf
        d = np.abs(c.diagonal())
        if not np.all(np.isfinite(d)) or d.min() <= 1e-6 * d.max():
            return np.inf
        M, info = lapack.zhegst(np.asarray(self._H1, dtype=complex), c, lower=1)
        if info != 0:
            return np.inf
        w, _, _, _, info = lapack.zheevr(M, compute_v=0, range='I', lower=1, il=n, iu=n)
        if info != 0 or not np.isfinite(w[0]):
            return np.inf
        return 1.0 / w[0] if w[0] > 0 else np.inf

    def pencils(self, omega, H=None):
        r"""
        Return X, Y (K, r, r) and the maps (Tq, Tu) of the unknown z.

        ``theta_hat = Tq z``; ``u_hat = Tu z`` in the input basis, but
        ``u_hat = Tu theta_hat`` in the shape basis, where
        :math:`T_u = B^+ Z` and :math:`T_q = V` spans
        :math:`\{\vartheta : N^\top Z\vartheta = 0\}`: V is the orthonormal
        complement of :math:`Z^* N` as Householder reflectors
        (:class:`~rectifier_ros.core.reflectors.Complement`), so
        :math:`X = V^* X_\vartheta V` and :math:`Y = V^* Y_\vartheta V` cost
        O(n^2) per unactuated degree of freedom, with :math:`X_\vartheta`,
        :math:`Y_\vartheta` the forms over all shapes
        :math:`[\vartheta; B^+Z\vartheta]`.  ``H`` is :meth:`speed_form` at
        ``omega`` when the caller has it.
        """
        pair, Tq, Tu = self.pencil_pair(omega, H)
        return pair[0], pair[1], Tq, Tu

    def pencil_pair(self, omega, H=None, maps=True):
        r"""
        Return the pencils of :meth:`pencils` as one (2, K, r, r) array, Tq and Tu.

        Without ``maps`` Tq and Tu are None (not formed).  In the shape basis
        :math:`X_\vartheta` is the objective's polynomial in omega
        (:meth:`Objective.shape_coefficients`) where it has one.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        m = self.model
        w = omega[:, None, None]
        if H is None:
            H = self.speed_form(omega)
        if self.basis == 'input':
            Z = m.impedance(omega, self.speed)
            K = Z.shape[0]
            Tq = np.linalg.solve(Z, np.broadcast_to(m.B.astype(complex), (K,) + m.B.shape))
            Tu = np.broadcast_to(np.eye(self._ell, dtype=complex), (K, self._ell, self._ell))
            X = self.objective.quadratic(m, omega, Tq, Tu)
            TqH = np.conj(np.swapaxes(Tq, 1, 2))
            return np.stack((X, TqH @ H @ Tq)), Tq, Tu
        n, K = self._n, omega.size
        Tu = None
        if maps or self._X_powers is None:
            c0, c1, c2 = self._BpZ
            Tu = c0 + w * c1 + w * w * c2                   # B^+ Z, (K, l, n)
        XH = np.empty((2, K, n, n), dtype=complex)          # X and H over all shapes
        if self._X_powers is None:
            XH[0] = self.objective.quadratic(m, omega, None, Tu)
        else:
            np.matmul(omega[:, None] ** self._X_powers, self._X_coefficients,
                      out=XH[0].reshape(K, n * n))
        XH[1] = H
        if self._r == 0:                                     # fully actuated: V = I
            Tq = np.broadcast_to(np.eye(n, dtype=complex), (K, n, n)) if maps else None
            return XH, Tq, Tu
        d0, d1, d2 = self._ZhN
        comp = Complement(d0 + w * d1 + w * w * d2)
        if self._r == 1:                                     # both forms in one pass
            pair = comp.sandwich(XH)
        else:
            pair = np.stack((comp.sandwich(XH[0]), comp.sandwich(XH[1])))
        return pair, (comp.basis() if maps else None), Tu

    def evaluate(self, omega, vectors=True, newton=True, reach=CONTINUATION_REACH):
        """
        Solve Lemma 2 at each frequency: cost (K,), status (K,), theta_hat, u_hat.

        With ``vectors=False`` (a frequency grid) only the costs are computed,
        by the Cholesky path without a polishing Newton step; the phasors are
        then None.  The Cholesky shifts come from the nearest frequency solved
        before (:meth:`_shifts`).  ``newton=False`` leaves the pencils that
        need Newton's method unsolved (status FAILED, cost inf, not counted).
        Shifts come from solved frequencies within ``reach`` (log distance).
        Frequencies where :meth:`speed_form_negative` proves the constraint
        unreachable are infeasible without forming X and Y.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        K = omega.size
        cost = np.full(K, np.inf)
        status = np.full(K, pencil.INFEASIBLE)
        theta_hat = np.zeros((K, self._n), dtype=complex) if vectors else None
        u_hat = np.zeros((K, self._ell), dtype=complex) if vectors else None
        todo = np.flatnonzero(~self.speed_form_negative(omega))
        self.evaluations += K - todo.size
        if todo.size:
            pair, Tq, Tu = self.pencil_pair(omega[todo], maps=vectors)
            c, st, th, uh = self._solve(omega[todo], pair, Tq, Tu, newton, reach)
            cost[todo], status[todo] = c, st
            if vectors:
                theta_hat[todo], u_hat[todo] = th, uh
        return cost, status, theta_hat, u_hat

    def speed_form_negative(self, omega, H=None):
        r"""
        Frequencies (mask) where the constraint form is negative definite on every shape.

        Y is a congruence of :math:`H(\omega) = (S(\omega) - \nu Q_1)/(2 a_1\nu)`
        (:meth:`pencils`), so when -H - delta I has a Cholesky factor, with delta
        = 1e-9 max|H| far above the factorization's rounding error, Y has no
        positive eigenvalue: no gait reaches the speed (status INFEASIBLE, the
        same verdict Lemma 2 reaches on X and Y).  One n-by-n factorization per
        frequency below the edge of :meth:`_negative_edge` (none above it); a
        frequency that fails the test is solved in full.  ``H`` is
        :meth:`speed_form` at ``omega`` when the caller has it.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        out = np.zeros(omega.size, dtype=bool)
        test = np.flatnonzero(omega < 1.001 * self._negative_below)
        if test.size == 0:
            return out
        H = self.speed_form(omega[test]) if H is None else H[test]
        delta = 1e-9 * np.abs(H).max(axis=(1, 2))
        A = -H
        A[:, np.arange(self._n), np.arange(self._n)] -= delta[:, None]
        for j in np.flatnonzero((delta > 0) & (delta < np.inf)):
            out[test[j]] = lapack.zpotrf(A[j], lower=1, clean=0)[1] == 0
        return out

    def _solve(self, omega, pair, Tq, Tu, newton, reach):
        """Solve the formed pencils ``pair`` at ``omega`` (phasors where Tq is given)."""
        vectors = Tq is not None
        shift, fallback = self._shifts(omega, reach)
        sol = pencil.max_lambda_pair(pair, shift=shift, vectors=vectors, polish=vectors,
                                     fallback_shift=fallback, newton=newton)
        self._remember(omega, sol)
        self.evaluations += int(np.sum(sol.status != pencil.FAILED)) if not newton else omega.size
        cost = np.where(sol.status == pencil.OK, sol.lam,
                        np.where(sol.status == pencil.UNBOUNDED, -np.inf, np.inf))
        if not vectors:
            return cost, sol.status, None, None
        z = np.where(np.isfinite(sol.z), sol.z, 0)
        theta_hat = np.einsum('kij,kj->ki', Tq, z)
        u_hat = np.einsum('kij,kj->ki', Tu, theta_hat if self.basis == 'shape' else z)
        return cost, sol.status, theta_hat, u_hat

    # -- continuation of the Cholesky shift -----------------------------------
    def _remember(self, omega, sol):
        # Sorted Python lists: a few points per call, where numpy's per-call cost dominates.
        xs, lams, los = self._seen
        lower = sol.lower if sol.lower is not None else np.full(omega.size, np.nan)
        for k in np.flatnonzero(sol.status == pencil.OK):
            x = math.log(omega[k])
            i = bisect.bisect(xs, x)
            xs.insert(i, x)
            lams.insert(i, float(sol.lam[k]))
            los.insert(i, float(lower[k]))

    def _nearest_seen(self, omega, reach=CONTINUATION_REACH):
        """
        Nearest solved frequency (log distance) on each side of every frequency.

        Returns ``(j, near, o, o_near)``: the index of the nearest solved
        frequency and whether it is within ``reach``, and the same for the
        nearest one on the other side (``o_near`` False where there is none).
        """
        xs = self._seen[0]
        j = np.zeros(omega.size, dtype=int)
        near = np.zeros(omega.size, dtype=bool)
        o = np.zeros(omega.size, dtype=int)
        o_near = np.zeros(omega.size, dtype=bool)
        if not xs:
            return j, near, o, o_near
        last = len(xs) - 1
        for k, w in enumerate(omega):
            x = math.log(w)
            i = bisect.bisect(xs, x)             # xs[i - 1] <= x < xs[i]
            left, right = i - 1, i
            if right > last or (left >= 0 and x - xs[left] <= xs[right] - x):
                j[k], other = left, right
            else:
                j[k], other = right, left
            near[k] = abs(xs[j[k]] - x) <= reach
            if 0 <= other <= last:
                o[k], o_near[k] = other, abs(xs[other] - x) <= reach
        return j, near, o, o_near

    def _shifts(self, omega, reach=CONTINUATION_REACH):
        r"""
        Cholesky shifts for each frequency: (primary, [fallbacks]).

        L = [lambda_lo, lambda_o] moves smoothly with omega, so the middle of
        the L of the nearest solved frequency (within a factor 2) is usually
        inside L here, and one Cholesky factorization solves the pencil
        instead of Newton iterations (input power, where the objective's
        shift fails at low frequencies, and L narrows near the optimum to
        ~20 % of lambda_o).  Next the middle of the L of the nearest solved
        frequency on the other side is tried (where L changes fast, e.g. near
        the edge of feasibility, the two neighbours' L can both hold the
        point but only one its middle); where lambda_lo is unknown (a Newton
        solve) points 50 %, 10 % and 2 % below lambda_o; the objective's
        shift is the last guess.
        """
        default = self._shift
        if not self._seen[0]:
            return default, None
        j, near, o, o_near = self._nearest_seen(omega, reach)
        lams, los = np.asarray(self._seen[1]), np.asarray(self._seen[2])

        def middle(i):
            lam, lo = lams[i], los[i]
            span = np.abs(lam)
            return np.where(np.isfinite(lo), 0.5 * (lo + lam),
                            np.where(np.isneginf(lo), lam - span, lam - 0.5 * span))

        lam = lams[j]
        span = np.abs(lam)
        primary = np.where(near, middle(j), default)
        fallbacks = [np.where(o_near, middle(o), np.nan)]
        fallbacks += [np.where(near, lam - f * span, np.nan) for f in (0.5, 0.1, 0.02)]
        return primary, fallbacks + [default]

    def grid_costs(self, omega):
        """
        Costs and statuses on a sorted frequency grid, by continuation.

        All points first by the Cholesky path (the objective's shift).  Where
        that shift is not inside L (input power at low frequencies) the
        points next to a solved one are tried with shifts from their
        neighbours (:meth:`_shifts`), sweeping inward while that succeeds;
        Newton's method solves what is left.  The pencils are formed once.
        """
        omega = np.asarray(omega, dtype=float)
        cost = np.full(omega.size, np.inf)
        st = np.full(omega.size, pencil.INFEASIBLE)
        formed = np.flatnonzero(~self.speed_form_negative(omega))
        self.evaluations += omega.size - formed.size
        if formed.size:
            w = omega[formed]
            cost[formed], st[formed] = self._sweep(w, self.pencil_pair(w, maps=False)[0])
        return cost, st

    def _sweep(self, omega, pair):
        """Costs and statuses of the formed pencils ``pair`` of :meth:`grid_costs`."""
        cost, st, _, _ = self._solve(omega, pair, None, None, False, CONTINUATION_REACH)
        pending = np.flatnonzero(st == pencil.FAILED)
        while pending.size:
            # Sweep inward from the solved points while their shifts work: every point
            # left tries the shifts of its nearest solved one (a shift that is not
            # inside L only fails the Cholesky factorization, it never gives a wrong
            # lambda), so a batch often clears a run of points at once ...
            for _ in range(16):
                if not self._seen[0]:
                    break
                c, s, _, _ = self._solve(omega[pending], pair[:, pending], None, None, False,
                                         np.inf)
                cost[pending], st[pending] = c, s
                unsolved = s == pencil.FAILED
                if np.all(unsolved):
                    break
                pending = pending[unsolved]
                if pending.size == 0:
                    break
            if pending.size == 0:
                break
            # ... then Newton on every third point left, and sweep again from those.
            idx = pending[::3] if pending.size > 2 else pending
            c, s, _, _ = self._solve(omega[idx], pair[:, idx], None, None, True,
                                     CONTINUATION_REACH)
            cost[idx], st[idx] = c, s
            pending = np.setdiff1d(pending, idx)
        return cost, st

    def derivative(self, omega, theta_hat, u_hat):
        """Return d gamma / d omega at an optimum (envelope theorem on Lemma 2)."""
        m = self.model
        w = float(omega)
        base, jD, jskew, speed_Q1 = self._derivative_terms
        Z = base + 1j * w * m.D - w ** 2 * m.J            # impedance(w, speed)
        dZ = jD - 2.0 * w * m.J
        dtheta = -np.linalg.solve(Z, dZ @ theta_hat)       # (dP/dw) u_hat
        xi = np.concatenate((theta_hat, u_hat))
        dxi = np.concatenate((dtheta, np.zeros_like(u_hat)))
        Pi_xi = self.objective.pi(m, [w])[0] @ xi
        dPi = self.objective.dpi(m, [w])[0]
        dX = np.real(np.vdot(dxi, Pi_xi)) + 0.5 * np.real(np.vdot(xi, dPi @ xi))
        H_theta = (1j * w * self._skew - speed_Q1) @ theta_hat
        dY = (2.0 * np.real(np.vdot(dtheta, H_theta))
              + np.real(np.vdot(theta_hat, jskew @ theta_hat))) / self._scale
        Yq = np.real(np.vdot(theta_hat, H_theta)) / self._scale
        Xq = 0.5 * np.real(np.vdot(xi, Pi_xi))
        lam = Xq / Yq
        return (dX - lam * dY) / Yq

    def cost_of(self, objective, theta_hat, u_hat, omega):
        """Cycle-average cost of a gait under another objective (Lemma 6)."""
        xi = np.concatenate((theta_hat, u_hat))
        Pi = objective.pi(self.model, [omega])[0]
        return 0.5 * float(np.real(np.vdot(xi, Pi @ xi)))
