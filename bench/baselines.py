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
Baselines the planner is measured against, written the obvious way.

* :func:`eig_loop` -- a straightforward per-frequency loop.  At each frequency:
  form the Lemma 1 pencil (X, Y), call general ``scipy.linalg.eig(X, Y)``, and
  take the largest finite real eigenvalue lambda with X - lambda Y positive
  semidefinite, checked by ``eigvalsh`` from the top (:func:`largest_lambda`);
  then bounded Brent on the cost around the best grid point.  No batching, no
  Cholesky.
* :func:`multistart_slsqp` -- SLSQP over (log omega, Fourier coefficients of a
  single-harmonic u) with the averaged speed constraint (4.10), from 8 starts,
  with exact gradients; each start reports its cost, constraint violation and
  whether it converged.

The pencil's unknown (``basis``).  ``'input'`` is Lemma 1 as printed: the
input phasor u, theta = P u with P = Z^-1 B.  Its X squares the condition
number of P, which grows like n^4 along a link chain: at n = 72 links X has a
condition number ~1e13 and at n = 144 ~1e16, beyond what any eigensolver can
resolve.  ``'shape'`` (the default) is the same pencil written in an
orthonormal basis V of the shapes the actuators can produce at omega,
{theta : N^T Z theta = 0} with N an orthonormal complement of range(B), and
u = B^+ Z V xi: X, Y are congruent to the input-basis ones (same lambda), but
well conditioned.  V comes from ``scipy.linalg.null_space`` (an SVD) at each
frequency.
"""

import time

import numpy as np
from scipy import linalg, optimize

# Relative tolerances (stated, used throughout).
PSD_TOL = 1e-10        # X - lambda Y >= 0 when lambda_min >= -PSD_TOL (|X| + |lambda| |Y|)
FEASIBLE_TOL = 1e-12   # z^* Y z = 1 solvable when lambda_max(Y) > FEASIBLE_TOL |Y|
SPEED_TOL = 1e-6       # an SLSQP start converged when |mean speed / nu - 1| <= SPEED_TOL


class Lemma1Pencil:
    """The pencil (X(omega), Y(omega)) of Lemma 1 for one model, objective and speed."""

    def __init__(self, model, objective, speed, basis='shape'):
        if basis not in ('shape', 'input'):
            raise ValueError(f"basis must be 'shape' or 'input', got {basis!r}")
        self.model, self.objective, self.speed, self.basis = model, objective, speed, basis
        B = np.asarray(model.B, dtype=float)
        U, _, _ = linalg.svd(B)
        self._N = U[:, B.shape[1]:]             # orthonormal complement of range(B)
        self._Bpinv = linalg.pinv(B)
        self._H = (model.skew, model.Qd)

    def maps(self, w):
        """Return (Tq, Tu): theta = Tq z, u = Tu z for the pencil's unknown z at omega."""
        m = self.model
        Z = self.speed * m.Lambda[0] + m.K + 1j * w * m.D - w ** 2 * m.J
        if self.basis == 'input':
            return linalg.solve(Z, m.B.astype(complex)), np.eye(m.n_actuators)
        if self._N.shape[1] == 0:
            V = np.eye(m.n, dtype=complex)
        else:
            V = linalg.null_space(self._N.T @ Z)
        return V, self._Bpinv @ (Z @ V)

    def __call__(self, w):
        """Return the Hermitian X, Y at omega."""
        Tq, Tu = self.maps(w)
        G = np.vstack((Tq, Tu))
        X = 0.5 * G.conj().T @ self.objective.pi(self.model, [w])[0] @ G
        skew, Qd = self._H
        H = 1j * w * skew - self.speed * Qd
        Y = Tq.conj().T @ H @ Tq / (2 * self.model.a1 * self.speed)
        return 0.5 * (X + X.conj().T), 0.5 * (Y + Y.conj().T)


def largest_lambda(X, Y):
    r"""
    Return the largest lambda with X - lambda Y >= 0: min of z^*Xz on z^*Yz = 1.

    +inf when the constraint has no solution (lambda_max(Y) <= FEASIBLE_TOL |Y|,
    a test relative to Y's scale); -inf when no real generalized eigenvalue
    makes X - lambda Y semidefinite (the minimum is unbounded below).

    The top of L = {lambda : X - lambda Y >= 0} is a generalized eigenvalue,
    but not necessarily the largest real one (X indefinite); so the finite
    eigenvalues of ``scipy.linalg.eig`` are checked from the top by
    ``eigvalsh``.  Their real parts are the candidates: if L has an interior
    point the pencil is definite and every eigenvalue is real (an imaginary
    part is rounding); a complex eigenvalue's real part fails the check.
    """
    ny = np.linalg.norm(Y, 2)
    if np.linalg.eigvalsh(Y)[-1] <= FEASIBLE_TOL * ny:
        return np.inf
    vals = linalg.eig(X, Y, right=False)
    cand = np.sort(vals[np.isfinite(vals)].real)[::-1]
    nx = np.linalg.norm(X, 2)
    for lam in cand:
        if np.linalg.eigvalsh(X - lam * Y)[0] >= -PSD_TOL * (nx + abs(lam) * ny):
            return float(lam)
    return -np.inf


def eig_cost(model, objective, speed, w, basis='shape'):
    """Cost at one frequency by :func:`largest_lambda` (builds the pencil each call)."""
    return largest_lambda(*Lemma1Pencil(model, objective, speed, basis)(w))


def eig_loop(model, objective, speed, frequency_range, points=200, basis='shape'):
    """
    Search the frequency by a grid of ``points`` then bounded Brent, one eig per omega.

    Returns a dict: omega, cost, evaluations, seconds, basis.
    """
    t0 = time.perf_counter()
    pencil = Lemma1Pencil(model, objective, speed, basis)

    def cost(w):
        return largest_lambda(*pencil(w))

    grid = np.geomspace(*frequency_range, points)
    values = np.array([cost(w) for w in grid])
    k = int(np.argmin(values))
    omega, best, evaluations = float(grid[k]), float(values[k]), points
    if np.isfinite(best):
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, points - 1)]
        res = optimize.minimize_scalar(cost, bounds=(a, b), method='bounded',
                                       options={'xatol': 1e-10 * a})
        evaluations += int(res.nfev)
        if res.fun < best:
            omega, best = float(res.x), float(res.fun)
    return {'omega': omega, 'cost': best, 'evaluations': evaluations,
            'seconds': time.perf_counter() - t0, 'basis': basis}


class _Gait:
    """Cost and relative speed error of u at log omega, with exact gradients (SLSQP)."""

    def __init__(self, model, objective, speed):
        self.m, self.obj, self.speed = model, objective, speed
        self.S, self.Q1 = model.skew, model.Qd
        self.ell = model.n_actuators
        self._last = None

    def _solve(self, t, u):
        m = self.m
        w = np.exp(t)
        Z = self.speed * m.Lambda[0] + m.K + 1j * w * m.D - w ** 2 * m.J
        lu = linalg.lu_factor(Z)
        return w, lu, linalg.lu_solve(lu, m.B @ u)

    def speed_of(self, t, u):
        """Return (num, den) of the mean speed num / den (4.10)."""
        w, _, th = self._solve(t, u)
        return (np.real(np.vdot(th, 1j * w * self.S @ th)),
                np.real(np.vdot(th, self.Q1 @ th)) + 2 * self.m.a1)

    def __call__(self, x):
        """Return (cost, d cost / dx, g, dg / dx), g = mean speed / nu - 1; x = (t, Re u, Im u)."""
        if self._last is not None and np.array_equal(self._last[0], x):
            return self._last[1]
        m, ell, n = self.m, self.ell, self.m.n
        u = x[1:1 + ell] + 1j * x[1 + ell:]
        w, lu, th = self._solve(x[0], u)
        xi = np.concatenate((th, u))
        Pi = self.obj.pi(m, [w])[0]
        Pxi = Pi @ xi
        c = 0.5 * np.real(np.vdot(xi, Pxi))
        Sth = 1j * w * self.S @ th
        Qth = self.Q1 @ th
        num = np.real(np.vdot(th, Sth))
        den = np.real(np.vdot(th, Qth)) + 2 * m.a1
        # Wirtinger gradients: f = Re(theta^* M theta), theta = P u -> df/du = 2 P^* M theta;
        # P^* r = B^T Z^-H r (one solve with Z^H for the three right-hand sides).
        R = linalg.lu_solve(lu, np.column_stack((Pxi[:n], Sth, Qth)), trans=2)
        PtR = m.B.T @ R
        gc = PtR[:, 0] + Pxi[n:]
        gnum, gden = 2 * PtR[:, 1], 2 * PtR[:, 2]
        # d/d omega: d theta = -Z^-1 (jD - 2 w J) theta.
        dth = -linalg.lu_solve(lu, (1j * m.D - 2 * w * m.J) @ th)
        dc = (np.real(np.vdot(dth, Pxi[:n]))
              + 0.5 * np.real(np.vdot(xi, self.obj.dpi(m, [w])[0] @ xi)))
        dnum = 2 * np.real(np.vdot(dth, Sth)) + np.real(np.vdot(th, 1j * self.S @ th))
        dden = 2 * np.real(np.vdot(dth, Qth))

        def full(d_omega, g):
            return np.concatenate(([w * d_omega], g.real, g.imag))

        g = num / (self.speed * den) - 1.0
        dg = (full(dnum, gnum) * den - num * full(dden, gden)) / (self.speed * den ** 2)
        out = (c, full(dc, gc), g, dg)
        self._last = (np.array(x, copy=True), out)
        return out


def _random_start(gait, rng, t_center, t_bounds, tries=20):
    """
    Draw (t, u) at random and scale u to meet the speed constraint, if scaling can.

    Returns (t, u, feasible).  Scaling meets it when the draw moves the right way:
    the mean speed of s u is s^2 num / (s^2 q + 2 a_1) = nu for s^2 = 2 a_1 nu /
    (num - nu q) > 0.  When no draw of ``tries`` does (the leech: few directions
    of u swim backwards), the last draw starts infeasible, scaled to the same
    |s^2| -- SLSQP must then find the constraint itself.
    """
    ell = gait.ell
    for _ in range(tries):
        t = float(np.clip(t_center + rng.normal(), *t_bounds))
        u = rng.normal(size=ell) + 1j * rng.normal(size=ell)
        num, den = gait.speed_of(t, u)
        q = den - 2 * gait.m.a1
        s2 = 2 * gait.m.a1 * gait.speed / (num - gait.speed * q)
        if np.isfinite(s2) and s2 > 0:
            return t, np.sqrt(s2) * u, True
    return t, np.sqrt(abs(s2)) * u if np.isfinite(s2) and s2 != 0 else u, False


def multistart_slsqp(model, objective, speed, omega0, frequency_range, starts=8, seed=0,
                     maxiter=3000, ftol=1e-10):
    """
    Multi-start local baseline: SLSQP from ``starts`` random feasible points.

    Unknowns: t = log omega (bounded to ``frequency_range``) and the real and
    imaginary parts of u, in units of the start's |u| (so of order one).  The
    objective is the cost over the start's cost; the equality constraint is the
    relative speed error g = mean speed / nu - 1 (dimensionless).  Starts:
    log omega drawn from N(log omega0, 1) -- ``omega0`` is the global optimum,
    which favours the baseline -- and u with independent normal parts, scaled
    to meet the constraint.  A start *converged* when SLSQP reports success
    and |g| <= SPEED_TOL.

    Returns a dict: ``best_cost`` (over converged starts, inf if none),
    ``starts`` (per start: start_feasible, cost, omega, constraint_violation =
    |g|, converged, iterations, message), ``seconds``.
    """
    t0 = time.perf_counter()
    gait = _Gait(model, objective, speed)
    ell = model.n_actuators
    rng = np.random.default_rng(seed)
    bounds_t = (float(np.log(frequency_range[0])), float(np.log(frequency_range[1])))
    runs = []
    for _ in range(starts):
        t, u, feasible = _random_start(gait, rng, float(np.log(omega0)), bounds_t)
        s = float(np.linalg.norm(u)) / np.sqrt(ell)
        y0 = np.concatenate(([t], u.real / s, u.imag / s))
        scale = np.concatenate(([1.0], np.full(2 * ell, s)))
        c0 = max(abs(gait(y0 * scale)[0]), np.finfo(float).tiny)

        def fun(y, scale=scale, c0=c0):
            c, dc, _, _ = gait(y * scale)
            return c / c0, dc * scale / c0

        def con(y, scale=scale):
            return gait(y * scale)[2]

        def con_jac(y, scale=scale):
            return gait(y * scale)[3] * scale

        bounds = [bounds_t] + [(None, None)] * (2 * ell)
        res = optimize.minimize(fun, y0, jac=True, method='SLSQP', bounds=bounds,
                                constraints=[{'type': 'eq', 'fun': con, 'jac': con_jac}],
                                options={'maxiter': maxiter, 'ftol': ftol})
        c, _, g, _ = gait(res.x * scale)
        runs.append({'start_feasible': feasible, 'cost': float(c),
                     'omega': float(np.exp(res.x[0])),
                     'constraint_violation': float(abs(g)),
                     'converged': bool(res.success and abs(g) <= SPEED_TOL),
                     'iterations': int(res.nit), 'message': str(res.message)})
    good = [r['cost'] for r in runs if r['converged']]
    return {'best_cost': float(min(good)) if good else float('inf'), 'starts': runs,
            'speed_tol': SPEED_TOL, 'seconds': time.perf_counter() - t0}
