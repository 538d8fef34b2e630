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
The globally optimal gait of a bilinear rectifier (Theorem 1).

.. math::

    \gamma = \min_{\omega} \max_{\lambda}\{\lambda : X(\omega) \succeq \lambda Y(\omega)\}
    \qquad (3.8)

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

For each frequency the inner maximization is Lemma 2
(:func:`rectifier_ros.core.pencil.max_lambda`); frequencies are searched on a
logarithmic grid (batched linear algebra), densified where the sampled
curve could still hide a lower value (:meth:`_Search._densify`: a bound from
the local curvature of :math:`\log\gamma` over :math:`\log\omega`), and the
sampled local minima that can beat the best sample are refined to the root of
:math:`d\gamma/d\omega`, computed analytically as
:math:`\hat u^*(X' - \gamma Y')\hat u` at :math:`\hat u^* Y\hat u = 1`.
"""

import bisect
from dataclasses import dataclass, field
import math
import time

import numpy as np
from scipy import optimize

from . import pencil
from .errors import (BoundaryOptimumError, GaitProblemError, InfeasibleError,
                     InvalidArgumentError, UnboundedError)
from .gait import Gait
from .model import BilinearRectifier
from .objectives import blend, make_objective
from .reflectors import Complement
from .validation import check_frequency, check_frequency_range, check_speed

#: Grid density of the frequency search (points per decade).
POINTS_PER_DECADE = 8
#: Relative tolerance on the optimal frequency.
OMEGA_RTOL = 1e-10
#: Densification of the grid: how far (relative cost) a minimum hidden between
#: samples may lie below the best sample, the safety factor on the curvature
#: estimated from the samples, and a cap on the points added.
DENSIFY_RTOL = 1e-4
DENSIFY_SAFETY = 4.0
DENSIFY_MAX_POINTS = 400
#: Most pieces an interval is cut into per densification level: pencils up to
#: DENSIFY_SMALL wide cost little per frequency next to numpy's per-call
#: overhead, so they are cut to the width the bound asks for (fewer levels);
#: larger ones are halved (fewer points).
DENSIFY_MAX_SPLIT = 8
DENSIFY_SMALL = 40

AMPLITUDE_MEASURES = ('shape_norm', 'shape_max', 'actuator_max', 'actuator_norm')


@dataclass
class GaitResult:
    """
    Outcome of an optimal gait problem (scipy ``OptimizeResult`` style).

    Attributes
    ----------
    status : str
        ``'ok'``, ``'infeasible'``, ``'unbounded'`` or ``'boundary'`` (the
        optimum over the searched frequency range lies at one end of it:
        ``gait`` is the best gait on the range, ``boundary`` says which end
        and ``trend`` how the cost moves there).
    message : str
        Human-readable explanation.
    gait : Gait or None
        The optimal gait (also the best boundary gait for ``'boundary'``).
    omega_grid, cost_grid : ndarray
        The frequency grid searched and the minimum cost at each point
        (``inf`` where infeasible, ``-inf`` where unbounded).
    frequency_range : tuple
        The range searched (rad/s).
    n_evaluations : int
        Number of frequencies at which Lemma 2 was solved.
    solve_time : float
        Wall time of the solver alone (s).
    beta : float
        Weight of the objective in the amplitude blend (3.2).

    """

    status: str
    message: str
    gait: Gait = None
    omega_grid: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cost_grid: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frequency_range: tuple = (float('nan'), float('nan'))
    n_evaluations: int = 0
    solve_time: float = 0.0
    beta: float = 1.0
    boundary: str = None
    trend: str = None
    blended_cost: float = float('nan')

    @property
    def success(self):
        """Return True when ``status == 'ok'``."""
        return self.status == 'ok'

    def raise_for_status(self):
        """Return the gait, or raise the :class:`GaitProblemError` of the status."""
        if self.status == 'ok':
            return self.gait
        cls = {'infeasible': InfeasibleError, 'unbounded': UnboundedError,
               'boundary': BoundaryOptimumError}.get(self.status, GaitProblemError)
        raise cls(self.message, self)

    def summary(self):
        """JSON-able dict: status, message, solver figures and the gait fields."""
        rng = self.frequency_range
        out = {'status': self.status, 'message': self.message,
               'solve_time': self.solve_time, 'n_evaluations': self.n_evaluations,
               'frequency_range': None if rng is None else [float(x) for x in rng],
               'boundary': self.boundary, 'trend': self.trend}
        if self.gait is not None:
            out.update(self.gait.summary())
        return out


#: Continuation reach: a solved frequency within this (log) distance lends its shift.
_REACH = np.log(2.0)


class _Problem:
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
        self._seen = ([], [], [])       # solved (log omega, lam, lam_lo), sorted
        if basis == 'shape':
            U, _, _ = np.linalg.svd(model.B, full_matrices=True)
            N = U[:, ell:]                      # complement of range(B)
            Bp = np.linalg.pinv(model.B)
            base = speed * model.Lambda[0] + model.K
            # B^+ Z(omega) and Z(omega)^* N as polynomials in omega (Z = base + jwD - w^2 J).
            self._BpZ = (Bp @ base, 1j * (Bp @ model.D), -(Bp @ model.J))
            self._ZhN = (base.T @ N, -1j * (model.D.T @ N), -(model.J.T @ N))
            self._r = N.shape[1]
        self._n, self._ell = n, ell

    @property
    def size(self):
        """Order of the pencils X, Y: shapes minus unactuated directions, or inputs."""
        if self.basis == 'input':
            return self._ell
        return self._n - self._r

    # -- pencils --------------------------------------------------------------
    def pencils(self, omega):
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
        :math:`[\vartheta; B^+Z\vartheta]`.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        m = self.model
        w = omega[:, None, None]
        H = (1j * w * self._skew - self.speed * self._Q1) / self._scale
        if self.basis == 'input':
            Z = m.impedance(omega, self.speed)
            K = Z.shape[0]
            Tq = np.linalg.solve(Z, np.broadcast_to(m.B.astype(complex), (K,) + m.B.shape))
            Tu = np.broadcast_to(np.eye(self._ell, dtype=complex), (K, self._ell, self._ell))
            X = self.objective.quadratic(m, omega, Tq, Tu)
            TqH = np.conj(np.swapaxes(Tq, 1, 2))
            return X, TqH @ H @ Tq, Tq, Tu
        c0, c1, c2 = self._BpZ
        Tu = c0 + w * c1 + w * w * c2                       # B^+ Z, (K, l, n)
        X = self.objective.quadratic(m, omega, None, Tu)     # over all shapes
        if self._r == 0:                                     # fully actuated: V = I
            return X, H, np.broadcast_to(np.eye(self._n, dtype=complex), X.shape), Tu
        d0, d1, d2 = self._ZhN
        comp = Complement(d0 + w * d1 + w * w * d2)
        return comp.sandwich(X), comp.sandwich(H), comp.basis(), Tu

    def evaluate(self, omega, vectors=True, newton=True, reach=_REACH):
        """
        Solve Lemma 2 at each frequency: cost (K,), status (K,), theta_hat, u_hat.

        With ``vectors=False`` (a frequency grid) only the costs are computed,
        by the Cholesky path without a polishing Newton step; the phasors are
        then None.  The Cholesky shifts come from the nearest frequency solved
        before (:meth:`_shifts`).  ``newton=False`` leaves the pencils that
        need Newton's method unsolved (status FAILED, cost inf, not counted).
        Shifts come from solved frequencies within ``reach`` (log distance).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        X, Y, Tq, Tu = self.pencils(omega)
        shift, fallback = self._shifts(omega, reach)
        sol = pencil.max_lambda(X, Y, shift=shift, vectors=vectors, polish=vectors,
                                fallback_shift=fallback, newton=newton)
        self._remember(omega, sol)
        self.evaluations += int(np.sum(sol.status != pencil.FAILED)) if not newton \
            else omega.size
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

    def _nearest_seen(self, omega, reach=_REACH):
        """Index of the nearest solved frequency (log distance) and whether it is within reach."""
        xs = self._seen[0]
        j = np.zeros(omega.size, dtype=int)
        near = np.zeros(omega.size, dtype=bool)
        if not xs:
            return j, near
        last = len(xs) - 1
        for k, w in enumerate(omega):
            x = math.log(w)
            i = bisect.bisect(xs, x)
            i = i if i <= last and (i == 0 or xs[i] - x < x - xs[i - 1]) else i - 1
            j[k], near[k] = i, abs(xs[i] - x) <= reach
        return j, near

    def _shifts(self, omega, reach=_REACH):
        r"""
        Cholesky shifts for each frequency: (primary, [fallbacks]).

        L = [lambda_lo, lambda_o] moves smoothly with omega, so the middle of
        the L of the nearest solved frequency (within a factor 2) is usually
        inside L here, and one Cholesky factorization solves the pencil
        instead of Newton iterations (input power, where the objective's
        shift fails at low frequencies, and L narrows near the optimum to
        ~20 % of lambda_o).  Where lambda_lo is unknown (a Newton solve)
        points 50 %, 10 % and 2 % below lambda_o are tried; the objective's
        shift is the last guess.
        """
        default = self._shift
        if not self._seen[0]:
            return default, None
        j, near = self._nearest_seen(omega, reach)
        lam, lo = np.asarray(self._seen[1])[j], np.asarray(self._seen[2])[j]
        span = np.abs(lam)
        mid = np.where(np.isfinite(lo), 0.5 * (lo + lam),
                       np.where(np.isneginf(lo), lam - span, lam - 0.5 * span))
        primary = np.where(near, mid, default)
        fallbacks = [np.where(near, lam - f * span, np.nan) for f in (0.5, 0.1, 0.02)]
        return primary, fallbacks + [default]

    def grid_costs(self, omega):
        """
        Costs and statuses on a sorted frequency grid, by continuation.

        All points first by the Cholesky path (the objective's shift).  Where
        that shift is not inside L (input power at low frequencies) the
        points next to a solved one are tried with shifts from their
        neighbours (:meth:`_shifts`), sweeping inward while that succeeds;
        Newton's method solves what is left.
        """
        omega = np.asarray(omega, dtype=float)
        cost, st, _, _ = self.evaluate(omega, vectors=False, newton=False)
        pending = np.flatnonzero(st == pencil.FAILED)
        while pending.size:
            # Sweep inward from the solved points while their shifts work: every point
            # left tries the shifts of its nearest solved one (a shift that is not
            # inside L only fails the Cholesky factorization, it never gives a wrong
            # lambda), so a batch often clears a run of points at once ...
            for _ in range(16):
                if not self._seen[0]:
                    break
                c, s, _, _ = self.evaluate(omega[pending], vectors=False, newton=False,
                                           reach=np.inf)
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
            c, s, _, _ = self.evaluate(omega[idx], vectors=False)
            cost[idx], st[idx] = c, s
            pending = np.setdiff1d(pending, idx)
        return cost, st

    def derivative(self, omega, theta_hat, u_hat):
        """Return d gamma / d omega at an optimum (envelope theorem on Lemma 2)."""
        m = self.model
        w = float(omega)
        Z = m.impedance(w, self.speed)
        dZ = 1j * m.D - 2.0 * w * m.J
        dtheta = -np.linalg.solve(Z, dZ @ theta_hat)       # (dP/dw) u_hat
        xi = np.concatenate((theta_hat, u_hat))
        dxi = np.concatenate((dtheta, np.zeros_like(u_hat)))
        Pi = self.objective.pi(m, [w])[0]
        dPi = self.objective.dpi(m, [w])[0]
        dX = np.real(np.vdot(dxi, Pi @ xi)) + 0.5 * np.real(np.vdot(xi, dPi @ xi))
        H = 1j * w * self._skew - self.speed * self._Q1
        dH = 1j * self._skew
        dY = (2.0 * np.real(np.vdot(dtheta, H @ theta_hat))
              + np.real(np.vdot(theta_hat, dH @ theta_hat))) / self._scale
        Yq = np.real(np.vdot(theta_hat, H @ theta_hat)) / self._scale
        Xq = 0.5 * np.real(np.vdot(xi, Pi @ xi))
        lam = Xq / Yq
        return (dX - lam * dY) / Yq

    def cost_of(self, objective, theta_hat, u_hat, omega):
        """Cycle-average cost of a gait under another objective (Lemma 6)."""
        xi = np.concatenate((theta_hat, u_hat))
        Pi = objective.pi(self.model, [omega])[0]
        return 0.5 * float(np.real(np.vdot(xi, Pi @ xi)))


def steady_speed(model, theta_hat, omega):
    r"""
    Average speed of an imposed sinusoidal motion (4.10).

    .. math:: \nu = \frac{\hat\vartheta^* S(\omega)\hat\vartheta}
                         {\hat\vartheta^* Q_1\hat\vartheta + 2a_1}
    """
    th = np.asarray(theta_hat, dtype=complex).reshape(-1)
    if th.shape != (model.n,):
        raise InvalidArgumentError(f'theta_hat has shape {th.shape}; expected ({model.n},)')
    w = check_frequency(omega)
    num = np.real(np.vdot(th, 1j * w * model.skew @ th))
    den = np.real(np.vdot(th, model.Qd @ th)) + 2.0 * model.a1
    return float(num / den)


def auto_frequency_range(model, speed):
    """
    Return a frequency range spanning the model's time scales by two decades.

    (The search widens it by three decades at a time while the optimum sits
    at an end.)

    The scales are ``|nu Lambda_1 + K| / |D|``, ``sqrt(|nu Lambda_1 + K| / |J|)``
    and ``|D| / |J|`` (spectral norms), whichever exist.
    """
    stiff = np.linalg.norm(speed * model.Lambda[0] + model.K, 2)
    damp = np.linalg.norm(model.D, 2)
    inert = np.linalg.norm(model.J, 2)
    scales = []
    if damp > 0 and stiff > 0:
        scales.append(stiff / damp)
    if inert > 0 and stiff > 0:
        scales.append(np.sqrt(stiff / inert))
    if inert > 0 and damp > 0:
        scales.append(damp / inert)
    scales = [s for s in scales if np.isfinite(s) and s > 0] or [1.0]
    lo, hi = 1e-2 * min(scales), 1e2 * max(scales)
    # Keep the grid finite for degenerate scales (at most 16 decades around the median).
    mid = float(np.median(scales))
    return max(lo, mid * 1e-8), min(hi, mid * 1e8)


def _log_grid(lo, hi, points_per_decade):
    decades = np.log10(hi) - np.log10(lo)
    count = max(int(np.ceil(min(decades, 400.0) * points_per_decade)) + 1, 5)
    return np.geomspace(lo, hi, count)


def _local_minima(cost):
    """Return the indices of local minima (interior or edge) of a sampled curve."""
    finite = np.isfinite(cost)
    idx = []
    for k in np.flatnonzero(finite):
        left = cost[k - 1] if k > 0 else np.inf
        right = cost[k + 1] if k + 1 < cost.size else np.inf
        left = left if np.isfinite(left) else np.inf
        right = right if np.isfinite(right) else np.inf
        if cost[k] <= left and cost[k] <= right:
            idx.append(k)
    return sorted(idx, key=lambda k: cost[k])


def _amplitude(measure, model, theta_hat):
    if callable(measure):
        return float(measure(theta_hat))
    if measure == 'shape_norm':
        return float(np.linalg.norm(theta_hat))
    if measure == 'shape_max':
        return float(np.max(np.abs(theta_hat)))
    phi = model.B.T @ theta_hat
    if measure == 'actuator_max':
        return float(np.max(np.abs(phi)))
    return float(np.linalg.norm(phi))


class _Search:
    """One objective (possibly blended) searched over frequency."""

    def __init__(self, problem, omega_fixed, frequency_range, auto_range, points_per_decade):
        self.problem = problem
        self.omega_fixed = omega_fixed
        self.range = frequency_range if omega_fixed is None else (omega_fixed, omega_fixed)
        self.auto = auto_range
        self.ppd = points_per_decade

    def run(self):
        """Return (status, message, omega, theta, u, cost, grid, costs, boundary, trend)."""
        p = self.problem
        if self.omega_fixed is not None:
            w = self.omega_fixed
            cost, st, th, uh = p.evaluate([w])
            grid, costs = np.array([w]), cost
            status = pencil.STATUS_NAMES[int(st[0])]
            if status != 'ok':
                return (status, self._fail_message(status, grid, st), None, None, None,
                        np.nan, grid, costs, None, None)
            return ('ok', f'optimal gait at the imposed frequency {w:.6g} rad/s',
                    w, th[0], uh[0], float(cost[0]), grid, costs, None, None)

        lo, hi = self.range
        grids, costs_all, sts = [], [], []
        for _ in range(4):   # auto mode widens a range whose optimum is at an end
            grid = _log_grid(lo, hi, self.ppd)
            cost, st = p.grid_costs(grid)
            grids.append(grid)
            costs_all.append(cost)
            sts.append(st)
            if np.any(st == pencil.UNBOUNDED) or not np.any(np.isfinite(cost)):
                break
            k = int(np.nanargmin(np.where(np.isfinite(cost), cost, np.nan)))
            if not self.auto or 0 < k < grid.size - 1:
                break
            if k == 0 and lo > 1e-9:
                lo, hi = lo * 1e-3, lo * 1.0001
            elif k == grid.size - 1 and hi < 1e9:
                lo, hi = hi / 1.0001, hi * 1e3
            else:
                break
        grid = np.concatenate(grids)
        cost = np.concatenate(costs_all)
        st = np.concatenate(sts)
        grid, first = np.unique(grid, return_index=True)   # sorted; widened ranges overlap
        cost, st = cost[first], st[first]
        self.range = (float(grid[0]), float(grid[-1]))
        if np.any(st == pencil.UNBOUNDED):
            return ('unbounded', self._fail_message('unbounded', grid, st), None, None, None,
                    np.nan, grid, cost, None, None)
        if not np.any(np.isfinite(cost)):
            status = 'infeasible' if np.all(st == pencil.INFEASIBLE) else 'failed'
            return (status, self._fail_message(status, grid, st), None, None, None,
                    np.nan, grid, cost, None, None)

        grid, cost, st, lower = self._densify(grid, cost, st)
        if np.any(st == pencil.UNBOUNDED):
            return ('unbounded', self._fail_message('unbounded', grid, st), None, None, None,
                    np.nan, grid, cost, None, None)
        best = None
        minima = _local_minima(cost)
        # Refine every sampled minimum whose bracket may hold a value below the best
        # sample (the curvature bound of _densify), best first; at least the best.
        floor = cost[minima[0]]
        keep = [k for k in minima if k == minima[0] or lower(k) < floor][:8]
        for k in keep:
            cand = self._refine(grid, cost, k)
            if cand is not None and (best is None or cand[3] < best[3]):
                best = cand
        w, th, uh, c = best
        edge = self._diverging_edge(grid, cost, st) if c < 0 else None
        if edge is not None:
            msg = (f'unbounded: the cost falls without bound toward {edge:.6g} rad/s, where '
                   'Y(omega) loses its positive eigenvalue (the objective rewards motion)')
            return ('unbounded', msg, None, None, None, np.nan, grid, cost, None, None)
        k = int(np.nanargmin(np.where(np.isfinite(cost), cost, np.nan)))
        at_edge = None
        if w <= grid[0] * (1 + 1e-12) or (k == 0 and w <= grid[1]):
            at_edge = 'lower'
        elif w >= grid[-1] * (1 - 1e-12) or (k == grid.size - 1 and w >= grid[-2]):
            at_edge = 'upper'
        if at_edge:
            trend = ('cost decreasing toward lower frequencies' if at_edge == 'lower'
                     else 'cost decreasing toward higher frequencies')
            msg = (f'optimum on the {at_edge} boundary of the frequency range '
                   f'[{grid[0]:.4g}, {grid[-1]:.4g}] rad/s at {w:.6g} rad/s: {trend}; '
                   'widen the range or fix the frequency')
            return ('boundary', msg, w, th, uh, c, grid, cost, at_edge, trend)
        return ('ok', f'globally optimal frequency {w:.6g} rad/s', w, th, uh, c,
                grid, cost, None, None)

    def _densify(self, grid, cost, st):
        r"""
        Add grid points wherever the sampled curve could hide a lower cost.

        Work with :math:`y = \log\gamma` over :math:`x = \log\omega` (or
        :math:`\gamma` itself when some cost is not positive).  With a bound
        :math:`M` on :math:`|y''|` an interval :math:`[x_a, x_b]` of width h
        holds no value below :math:`\min(y_a, y_b) - M h^2/8`; M is estimated
        as ``DENSIFY_SAFETY`` times the largest second divided difference of
        the samples around the interval.  Every interval whose bound is more
        than ``DENSIFY_RTOL`` below the best sample is halved (one batch per
        level), until none is or ``DENSIFY_MAX_POINTS`` are added.  This finds
        narrow minima of multimodal curves that a fixed grid steps over (two
        minima in one grid interval, a dip near a resonance).  For small
        pencils an interval is cut at once into the number of pieces the
        bound asks for, :math:`\lceil h\sqrt{S c/(8(\min(y_a, y_b) -
        y_{best} + tol))}\rceil` (at most ``DENSIFY_MAX_SPLIT``): the same
        stopping rule in fewer batches.

        Returns the augmented ``grid, cost, st`` and ``lower(k)``, the bound
        on the cost in the two intervals next to sample k.
        """
        p = self.problem
        added = 0
        max_split = DENSIFY_MAX_SPLIT if p.size <= DENSIFY_SMALL else 2
        while True:
            finite = np.isfinite(cost)
            positive = bool(np.all(cost[finite] > 0))
            with np.errstate(divide='ignore', invalid='ignore'):
                y = np.log(cost) if positive else cost.astype(float)
            x = np.log(grid)
            bound, ymin = self._interval_bounds(x, y)
            best = np.min(y[finite])
            tol = DENSIFY_RTOL if positive else DENSIFY_RTOL * max(abs(best), 1e-300)
            h = np.diff(x)
            split = np.flatnonzero((bound < best - tol) & (h > 4 * OMEGA_RTOL))
            if split.size == 0 or added >= DENSIFY_MAX_POINTS:
                break
            split = split[np.argsort(bound[split])]
            # Pieces per interval: the width at which the bound would clear best - tol.
            with np.errstate(divide='ignore', invalid='ignore'):
                need = np.sqrt((ymin[split] - bound[split]) / (ymin[split] - best + tol))
            pieces = np.clip(np.ceil(np.nan_to_num(need, nan=2.0, posinf=max_split)),
                             2, max_split).astype(int)
            room = DENSIFY_MAX_POINTS - added
            mids = []
            for i, m in zip(split, pieces):
                if room <= 0:
                    break
                m = min(int(m), room + 1)
                mids.append(np.exp(x[i] + h[i] * np.arange(1, m) / m))
                room -= m - 1
            mid = np.concatenate(mids)
            c, s, _, _ = p.evaluate(mid, vectors=False)
            added += mid.size
            grid = np.concatenate((grid, mid))
            cost = np.concatenate((cost, c))
            st = np.concatenate((st, s))
            order = np.argsort(grid)
            grid, cost, st = grid[order], cost[order], st[order]
            if np.any(s == pencil.UNBOUNDED):
                break

        def lower(k):
            near = [bound[i] for i in (k - 1, k) if 0 <= i < bound.size]
            b = min(near) if near else -np.inf
            return float(np.exp(b)) if positive else float(b)

        return grid, cost, st, lower

    @staticmethod
    def _interval_bounds(x, y):
        """
        Lower bound of y on each interval [x_i, x_i+1] from the curvature of the samples.

        Returns the bounds and the smaller endpoint value of each interval.
        """
        n = x.size
        bound = np.full(max(n - 1, 0), np.inf)
        if n < 2:
            return bound, bound.copy()
        h = np.diff(x)
        with np.errstate(divide='ignore', invalid='ignore'):
            slope = np.diff(y) / h
            d2 = np.full(n, np.nan)
            if n >= 3:
                d2[1:-1] = 2.0 * np.diff(slope) / (x[2:] - x[:-2])
        d2 = np.where(np.isfinite(d2), np.abs(d2), np.nan)
        # Curvature near interval i: the divided differences centred at i-1 .. i+2.
        pad = np.concatenate(([np.nan], d2, [np.nan]))
        near = np.stack([pad[j:j + n - 1] for j in range(4)])
        curv = np.nanmax(np.where(np.isnan(near), -np.inf, near), axis=0)
        curv = np.where(np.isfinite(curv), curv, 0.0)
        both = np.isfinite(y[:-1]) & np.isfinite(y[1:])
        ymin = np.minimum(y[:-1], y[1:])
        lo = ymin - DENSIFY_SAFETY * curv * h ** 2 / 8.0
        bound[both] = lo[both]
        return bound, np.where(both, ymin, np.inf)

    def _refine(self, grid, cost, k):
        """
        Refine a grid minimum to the root of d gamma / d omega.

        Start at the vertex of the parabola through the three grid points (in
        log omega), then secant steps on the analytic derivative, kept inside
        the grid bracket; Brent's root finder (or bounded Brent on the cost
        when the derivative has no sign change) is the fallback.
        """
        p = self.problem
        a = float(grid[max(k - 1, 0)])
        b = float(grid[min(k + 1, grid.size - 1)])
        cache = {}

        def solve_many(ws):
            todo = [w for w in dict.fromkeys(ws) if w not in cache]
            if todo:                             # one batched call for the new points
                c, st, th, uh = p.evaluate(todo)
                for i, w in enumerate(todo):
                    ci = float(c[i])
                    g = p.derivative(w, th[i], uh[i]) if np.isfinite(ci) else np.nan
                    cache[w] = (ci, th[i], uh[i], g)
            return [cache[w] for w in ws]

        def solve(w):
            return solve_many([w])[0]

        def slope(w):
            return solve(w)[3]

        wk = float(grid[k])
        if a == b:
            c, th, uh, _ = solve(wk)
            return (wk, th, uh, c)
        x = np.log([a, wk, b])
        y = np.array([cost[max(k - 1, 0)], cost[k], cost[min(k + 1, grid.size - 1)]])
        x0 = x[1]
        denom = (x[0] - x[1]) * (x[0] - x[2]) * (x[1] - x[2])
        if np.all(np.isfinite(y)) and denom != 0:
            ca = (x[2] * (y[1] - y[0]) + x[1] * (y[0] - y[2]) + x[0] * (y[2] - y[1])) / denom
            cb = (x[2] ** 2 * (y[0] - y[1]) + x[1] ** 2 * (y[2] - y[0])
                  + x[0] ** 2 * (y[1] - y[2])) / denom
            if ca > 0 and x[0] < -cb / (2 * ca) < x[2]:
                x0 = -cb / (2 * ca)
        lo, hi = x[0], x[2]
        w_star = None
        # The vertex and a point 1e-4 to either side in one call; the secant starts from
        # the vertex and the side its slope points to.
        sides = [x0 - 1e-4 if lo < x0 - 1e-4 else 0.5 * (x0 + lo),
                 x0 + 1e-4 if x0 + 1e-4 < hi else 0.5 * (x0 + hi)]
        g0, g_lo, g_hi = (r[3] for r in solve_many([float(np.exp(v)) for v in [x0] + sides]))
        if np.isfinite(g0):
            x1, g1 = (sides[1], g_hi) if g0 < 0 else (sides[0], g_lo)
            for _ in range(40):
                if not np.isfinite(g1) or g1 == g0:
                    break
                x2 = x1 - g1 * (x1 - x0) / (g1 - g0)
                if abs(x2 - x1) <= OMEGA_RTOL:       # the next step is below tolerance
                    w_star = float(np.exp(x1))
                    break
                if not lo < x2 < hi:
                    break
                x0, g0, x1 = x1, g1, x2
                g1 = slope(float(np.exp(x1)))
        if w_star is None:
            ga, gb = slope(a), slope(b)
            if np.isfinite(ga) and np.isfinite(gb) and ga < 0 < gb:
                try:
                    w_star = optimize.brentq(slope, a, b, xtol=OMEGA_RTOL * a, rtol=1e-15,
                                             maxiter=200)
                except (ValueError, RuntimeError):
                    w_star = None
        if w_star is None:
            res = optimize.minimize_scalar(lambda w: solve(float(w))[0], bounds=(a, b),
                                           method='bounded',
                                           options={'xatol': OMEGA_RTOL * a, 'maxiter': 200})
            w_star = float(res.x)
        # The best point evaluated (the grid point itself if nothing beat it).
        c, th, uh, _ = solve(w_star)
        best = (w_star, th, uh, c)
        for w, (cw, thw, uhw, _) in cache.items():
            if a <= w <= b and np.isfinite(cw) and (
                    not np.isfinite(best[3]) or cw < best[3] * (1 - 1e-13) - 1e-300):
                best = (w, thw, uhw, cw)
        if not np.isfinite(best[3]) or best[3] > cost[k]:
            c, th, uh, _ = solve(wk)
            best = (wk, th, uh, c)
        return best

    def _diverging_edge(self, grid, cost, st):
        """
        Frequency where a negative cost diverges at the edge of feasibility, or None.

        Near a frequency where Y(omega) loses its last positive eigenvalue the
        constraint needs ever larger gaits; a cost that is negative there (an
        objective that rewards motion) then has no lower bound over omega even
        though every fixed-frequency problem is bounded.  Objectives with
        Pi >= 0 never get here (their cost is >= 0).
        """
        p = self.problem
        for k in np.flatnonzero(np.isfinite(cost) & (cost < 0)):
            for nb in (k - 1, k + 1):
                if not 0 <= nb < grid.size or st[nb] != pencil.INFEASIBLE:
                    continue
                a, b, last = float(grid[k]), float(grid[nb]), float(cost[k])
                for _ in range(60):
                    mid = float(np.sqrt(a * b))
                    c, s, _, _ = p.evaluate([mid], vectors=False)
                    if s[0] == pencil.INFEASIBLE:
                        b = mid
                    elif np.isfinite(c[0]):
                        a, last = mid, float(c[0])
                    else:
                        return mid
                if last < 1e3 * float(cost[k]):
                    return b
        return None

    def _fail_message(self, status, grid, st):
        p = self.problem
        span = (f'at {grid[0]:.6g} rad/s' if grid.size == 1 else
                f'for any frequency in [{grid[0]:.4g}, {grid[-1]:.4g}] rad/s')
        if status == 'infeasible':
            return (f'infeasible: no gait reaches the speed {p.speed:g} {span} -- Y(omega) has '
                    'no positive eigenvalue (no rectification: e.g. isotropic drag, or the '
                    'wrong direction for this posture)')
        if status == 'unbounded':
            where = grid[st == pencil.UNBOUNDED]
            return (f'unbounded: the cost has no lower bound on the speed constraint at '
                    f'{where.size} frequencies (first {where[0]:.6g} rad/s): no lambda makes '
                    f'X - lambda Y semidefinite (the objective rewards some motion)')
        return f'numerical failure solving the eigenvalue problem {span}'


def solve_optimal_gait(model, objective, speed, frequency=None, frequency_range=None,
                       max_amplitude=None, amplitude_measure='shape_norm', basis='shape',
                       points_per_decade=POINTS_PER_DECADE):
    """
    Globally optimal sinusoidal gait of a bilinear rectifier (Theorem 1).

    Parameters
    ----------
    model : BilinearRectifier
        The bilinear rectifier (2.6).
    objective : str, dict or Objective
        Objective name (``'power'``, ``'torque'``, ``'shape_rate'``, ...),
        weighted names ``{'power': 1, 'torque': 0.1}`` or an Objective.
    speed : float
        Required average speed along the first axis (m/s, signed, nonzero).
    frequency : float, pair or None
        A fixed frequency (rad/s), a search range ``(lo, hi)``, or None for a
        global search over an automatic range.
    frequency_range : pair, optional
        Search range (alternative to passing a pair as ``frequency``).
    max_amplitude : float, optional
        Hard bound on the amplitude measure of the gait, enforced by the
        largest beta of the blend (3.2) that meets it (bisection).
    amplitude_measure : str or callable
        ``'shape_norm'`` (``||theta_hat||``), ``'shape_max'`` (max
        ``|theta_hat_i|``), ``'actuator_max'`` (max ``|phi_hat_i|``),
        ``'actuator_norm'``, or ``f(theta_hat) -> float``.
    basis : {'shape', 'input'}
        Parametrization (see the module docstring); results agree.
    points_per_decade : int
        Density of the logarithmic frequency grid.

    Returns
    -------
    GaitResult
        ``status`` 'ok', 'infeasible', 'unbounded' or 'boundary'; invalid
        input raises :class:`~rectifier_ros.core.errors.RectifierValueError`.

    """
    t0 = time.perf_counter()
    speed = check_speed(speed)
    obj = make_objective(objective)
    omega_fixed, rng, auto = None, None, False
    if frequency is not None and frequency_range is not None:
        raise InvalidArgumentError('give either frequency or frequency_range, not both')
    if frequency_range is not None:
        rng = check_frequency_range(frequency_range)
    elif frequency is None:
        auto = True
    elif np.ndim(frequency) == 0:
        omega_fixed = check_frequency(frequency)
    else:
        rng = check_frequency_range(frequency)
    if auto:
        rng = auto_frequency_range(model, speed) if isinstance(model, BilinearRectifier) \
            else (1.0, 2.0)
    if not callable(amplitude_measure) and amplitude_measure not in AMPLITUDE_MEASURES:
        raise InvalidArgumentError(
            f'amplitude_measure must be one of {", ".join(AMPLITUDE_MEASURES)} or a callable, '
            f'got {amplitude_measure!r}')
    if max_amplitude is not None:
        try:
            max_amplitude = float(max_amplitude)
        except (TypeError, ValueError):
            raise InvalidArgumentError(
                f'max_amplitude must be a positive number, got {max_amplitude!r}') from None
        if not np.isfinite(max_amplitude) or max_amplitude <= 0:
            raise InvalidArgumentError(f'max_amplitude must be positive, got {max_amplitude}')
    try:
        ppd = int(points_per_decade)
    except (TypeError, ValueError):
        raise InvalidArgumentError('points_per_decade must be an integer') from None
    if ppd < 2:
        raise InvalidArgumentError('points_per_decade must be at least 2')

    evaluations = [0]

    def search(beta):
        problem = _Problem(model, blend(obj, beta), speed, basis)
        s = _Search(problem, omega_fixed, rng, auto, ppd)
        out = s.run()
        evaluations[0] += problem.evaluations
        return out, problem, s.range

    try:
        return _solve(search, model, obj, speed, max_amplitude, amplitude_measure, t0,
                      evaluations)
    except (np.linalg.LinAlgError, FloatingPointError, OverflowError) as exc:
        # Finite inputs whose scale overflows double precision (|speed| ~ 1e150,
        # omega ~ 1e200, ...): a status, not an escaped exception.
        return GaitResult('failed', f'numerical failure: {type(exc).__name__}: {exc} '
                          '(are the model and speed in sensible units?)',
                          n_evaluations=evaluations[0],
                          solve_time=time.perf_counter() - t0)


def _solve(search, model, obj, speed, max_amplitude, amplitude_measure, t0, evaluations):
    """Run the search at beta = 1 and, for an amplitude bound, the beta search."""
    out, problem, searched = search(1.0)
    beta = 1.0
    if max_amplitude is not None and out[0] in ('ok', 'boundary', 'unbounded'):
        # Unbounded at beta = 1 means the amplitude grows without bound: the blend
        # with the amplitude term (3.2) is what makes such a problem well posed.
        amp = np.inf if out[3] is None else _amplitude(amplitude_measure, model, out[3])
        if amp > max_amplitude:
            out0, problem0, searched0 = search(0.0)
            if out0[0] not in ('ok', 'boundary'):
                out, problem, searched = out0, problem0, searched0
            elif _amplitude(amplitude_measure, model, out0[3]) > max_amplitude:
                amp0 = _amplitude(amplitude_measure, model, out0[3])
                elapsed = time.perf_counter() - t0
                return GaitResult(
                    'infeasible',
                    f'infeasible: the amplitude bound {max_amplitude:g} is below the smallest '
                    f'amplitude {amp0:.6g} that reaches the speed {speed:g}',
                    omega_grid=out0[6], cost_grid=out0[7], frequency_range=searched0,
                    n_evaluations=evaluations[0], solve_time=elapsed, beta=0.0)
            else:
                out, problem, searched, beta = _bisect_beta(
                    search, amplitude_measure, model, max_amplitude, out0, problem0, searched0)

    status, message, w, th, uh, c, grid, costs, edge, trend = out
    gait = None
    blended = float('nan')
    if w is not None:
        own = obj if beta != 1.0 else problem.objective
        blended = c
        cost = problem.cost_of(own, th, uh, w) if beta != 1.0 else c
        gait = Gait(omega=w, u_hat=uh, theta_hat=th, eta=model.eta, B=model.B, cost=cost,
                    speed=steady_speed(model, th, w), speed_target=speed, beta=beta,
                    objective=obj.name, joint_names=model.actuator_names)
        if max_amplitude is not None:
            message += (f'; amplitude {_amplitude(amplitude_measure, model, th):.6g} '
                        f'(bound {max_amplitude:g}, beta = {beta:.6g})')
    return GaitResult(status, message, gait, grid, costs, searched, evaluations[0],
                      time.perf_counter() - t0, beta, edge, trend, blended)


def _bisect_beta(search, measure, model, bound, out0, problem0, searched0):
    """
    Largest beta in [0, 1] whose optimum meets the amplitude bound (3.2).

    The amplitude is nondecreasing in beta; the search runs on
    ``t = logit(beta)`` so that weights very close to 0 or 1 are resolved.
    """
    holder = {'best': (out0, problem0, searched0, 0.0)}

    def gap_at(t):
        beta = 1.0 / (1.0 + np.exp(-t))
        out, problem, searched = search(beta)
        if out[0] not in ('ok', 'boundary'):
            return np.inf
        gap = _amplitude(measure, model, out[3]) - bound
        if gap <= 0 and beta > holder['best'][3]:
            holder['best'] = (out, problem, searched, beta)
        return gap

    t_lo, t_hi = -40.0, 40.0
    g_hi = gap_at(t_hi)
    g_lo = gap_at(t_lo)
    if g_hi <= 0 or g_lo > 0:
        return holder['best']
    # Illinois regula falsi on the bracket [t_lo, t_hi] (gap(t_lo) <= 0 < gap(t_hi)),
    # with bisection whenever the secant point is not well inside.
    side = 0
    for _ in range(200):
        width = t_hi - t_lo
        t = 0.5 * (t_lo + t_hi)
        if np.isfinite(g_hi) and g_hi != g_lo:
            t_sec = t_hi - g_hi * width / (g_hi - g_lo)
            if t_lo + 0.01 * width < t_sec < t_hi - 0.01 * width:
                t = t_sec
        g = gap_at(t)
        if g <= 0:
            t_lo, g_lo = t, g
            if side == -1 and np.isfinite(g_hi):
                g_hi *= 0.5
            side = -1
            if g > -1e-8 * bound:
                break
        else:
            t_hi, g_hi = t, g
            if side == 1:
                g_lo *= 0.5
            side = 1
        if t_hi - t_lo < 1e-12:
            break
    return holder['best']


def solve_at_frequency(model, objective, speed, omega, **kwargs):
    """Optimal gait at an imposed frequency (Lemma 2 at one omega)."""
    return solve_optimal_gait(model, objective, speed, frequency=check_frequency(omega),
                              **kwargs)


def cost_curve(model, objective, speed, omega, basis='shape'):
    """Minimum cost at each frequency of ``omega`` (Fig. 3.4): (cost, status names)."""
    problem = _Problem(model, make_objective(objective), check_speed(speed), basis)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if np.any(~np.isfinite(omega)) or np.any(omega <= 0):
        raise InvalidArgumentError('frequencies must be positive and finite')
    cost, st, _, _ = problem.evaluate(omega)
    return cost, [pencil.STATUS_NAMES[int(s)] for s in st]
