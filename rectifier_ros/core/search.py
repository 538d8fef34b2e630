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
The global search over frequency of the optimal gait problem (3.8).

.. math::

    \gamma = \min_{\omega} \gamma(\omega), \qquad
    \gamma(\omega) = \max_{\lambda}\{\lambda : X(\omega) \succeq \lambda Y(\omega)\}

with :math:`\gamma(\omega)` from :class:`~rectifier_ros.core.problem.Problem`.
Frequencies are searched on a logarithmic grid (batched linear algebra, by
continuation of the Cholesky shifts), widened while an automatic range has
its optimum at an end, densified where the sampled curve could still hide a
lower value (:meth:`FrequencySearch._densify`: a bound from the local
curvature of :math:`\log\gamma` over :math:`\log\omega`), and the sampled
local minima that can beat the best sample are refined to the root of the
analytic :math:`d\gamma/d\omega` (:meth:`FrequencySearch._refine`).
"""

import numpy as np
from scipy import optimize

from . import pencil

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


def log_grid(lo, hi, points_per_decade):
    """Logarithmic grid from lo to hi, ``points_per_decade`` per decade (at least 5 points)."""
    decades = np.log10(hi) - np.log10(lo)
    count = max(int(np.ceil(min(decades, 400.0) * points_per_decade)) + 1, 5)
    return np.geomspace(lo, hi, count)


def local_minima(cost):
    """Return the indices of local minima (interior or edge) of a sampled curve."""
    cost = np.asarray(cost, dtype=float)
    finite = np.isfinite(cost)
    c = np.where(finite, cost, np.inf)      # a non-finite neighbour never bounds a minimum
    left = np.concatenate(([np.inf], c[:-1]))
    right = np.concatenate((c[1:], [np.inf]))
    idx = np.flatnonzero(finite & (c <= left) & (c <= right))
    return idx[np.argsort(c[idx], kind='stable')].tolist()


class FrequencySearch:
    """
    One objective (possibly blended) searched over frequency.

    ``problem`` is the :class:`~rectifier_ros.core.problem.Problem`; with
    ``omega_fixed`` only that frequency is solved, otherwise the range
    ``frequency_range`` (widened when ``auto_range``).  :meth:`run` returns
    ``(status, message, omega, theta_hat, u_hat, cost, grid, costs,
    boundary, trend)``.
    """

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
            grid = log_grid(lo, hi, self.ppd)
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
        minima = local_minima(cost)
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
        # Curvature near interval i: the largest finite |divided difference| centred at
        # i-1 .. i+2 (0 where none is finite).
        pad = np.concatenate(([-np.inf], np.where(np.isfinite(d2), np.abs(d2), -np.inf),
                              [-np.inf]))
        curv = np.maximum(np.maximum(pad[:n - 1], pad[1:n]), np.maximum(pad[2:n + 1], pad[3:]))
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
