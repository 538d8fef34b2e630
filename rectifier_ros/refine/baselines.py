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
Periodic motions of given gaits, and the speed-corrected bilinear baselines.

:class:`Evaluator` solves the periodic steady state (:mod:`.collocation`) of
a gait ``(omega, phi_hat)`` warm-started from the nearest solved one.  The
two baselines correct the bilinear optimum's speed on the nonlinear chain by
a 1-D root find (secant with a bracket, stopped at a relative speed error of
:data:`SPEED_RTOL`):

* time scaling: the frequency times :math:`s` (phasors kept);
* re-planning: the bilinear optimum for an inflated target :math:`\nu'`.
"""

from dataclasses import dataclass

import numpy as np

from .collocation import COST, PeriodicCollocation, SPEED
from ..core.errors import RectifierValueError

#: Relative speed error at which the 1-D root finds stop (the refinement's own
#: constraint is met to rounding; the issue asks for 0.1 %).
SPEED_RTOL = 1e-6
ROOT_MAX_ITER = 30


class PeriodicSolveError(RectifierValueError):
    """The periodic steady state of a gait was not found (Newton did not converge)."""


@dataclass
class Motion:
    """A gait and its periodic motion: ``p``, ``y`` and the outputs ``g``."""

    p: np.ndarray
    y: np.ndarray
    g: np.ndarray
    u: np.ndarray

    @property
    def speed(self):
        """Return the forward speed averaged over the period, in m/s."""
        return float(self.g[SPEED])

    @property
    def cost(self):
        """Return the cycle-average cost on the periodic motion."""
        return float(self.g[COST])


class Evaluator:
    """Periodic motions of one chain and objective on one grid, warm-started."""

    def __init__(self, collocation: PeriodicCollocation):
        self.col = collocation
        self._seen = []
        self.solves = 0

    def _warm(self, p):
        if not self._seen:
            return None
        size = np.linalg.norm(p[1:]) + 1e-300
        dist = [abs(np.log(p[0] / m.p[0])) + np.linalg.norm(p[1:] - m.p[1:]) / size
                for m in self._seen]
        return self._seen[int(np.argmin(dist))].y

    def motion(self, p, y0=None):
        """
        Return the :class:`Motion` of ``p`` (raises :class:`PeriodicSolveError`).

        Newton starts from ``y0`` if given, and from the nearest motion solved
        before if not (or if it fails from ``y0``).
        """
        p = np.asarray(p, dtype=float)
        warm = self._warm(p)
        starts = [y for y in (y0, warm) if y is not None]
        if not starts:
            raise PeriodicSolveError('no initial guess for the periodic steady state')
        for start in starts:
            y, iterations, ok = self.col.solve(p, start)
            self.solves += 1
            if ok:
                break
        if not ok:
            raise PeriodicSolveError(
                f'periodic steady state not found at omega = {p[0]:.6g} rad/s (Newton did not '
                f'converge in {iterations} iterations)')
        _, g, u = self.col.evaluate(p, y)
        m = Motion(p, y, g, u)
        self._seen.append(m)
        if len(self._seen) > 64:
            self._seen.pop(0)
        return m

    def gait_motion(self, gait):
        """Periodic motion of a :class:`~rectifier_ros.core.gait.Gait` (its joint phasors)."""
        p = self.col.pack_p(gait.omega, gait.phi_hat)
        y0 = self._warm(p)
        if y0 is None:
            y0 = self.col.initial_y(gait.theta_hat, gait.speed)
        return self.motion(p, y0)


def root_find(fun, x0, x1, target, rtol=SPEED_RTOL, max_iter=ROOT_MAX_ITER):
    """
    Solve ``fun(x) = target`` by the secant method, bisecting once a bracket exists.

    Returns ``(x, value, evaluations)``; raises :class:`PeriodicSolveError` when
    it does not reach ``|value - target| <= rtol |target|``.
    """
    f0, f1 = fun(x0) - target, fun(x1) - target
    evals = 2
    lo = hi = None
    for _ in range(max_iter):
        if abs(f1) <= rtol * abs(target):
            return x1, f1 + target, evals
        for x, f in ((x0, f0), (x1, f1)):
            if f < 0:
                lo = (x, f) if lo is None or abs(f) < abs(lo[1]) else lo
            else:
                hi = (x, f) if hi is None or abs(f) < abs(hi[1]) else hi
        x2 = x1 - f1 * (x1 - x0) / (f1 - f0) if f1 != f0 else 0.5 * (x0 + x1)
        if lo is not None and hi is not None:
            a, b = sorted((lo[0], hi[0]))
            if not a < x2 < b:
                x2 = 0.5 * (a + b)
        x0, f0 = x1, f1
        x1 = x2
        f1 = fun(x1) - target
        evals += 1
    raise PeriodicSolveError(f'1-D root find for the speed {target:g} m/s did not converge '
                             f'in {max_iter} steps (last {f1 + target:.6g})')


def time_scaled(evaluator, gait, target):
    """
    Baseline (i): the gait with its frequency scaled until the nonlinear speed is ``target``.

    Returns ``(scale, Motion, evaluations)``.
    """
    base = evaluator.col.pack_p(gait.omega, gait.phi_hat)
    first = evaluator.gait_motion(gait)

    def speed(scale):
        p = base.copy()
        p[0] *= scale
        return evaluator.motion(p).speed
    scale, _, evals = root_find(speed, 1.0, target / first.speed, target)
    p = base.copy()
    p[0] *= scale
    return scale, evaluator.motion(p), evals + 1


def replanned(evaluator, replan, target, first_speed):
    """
    Baseline (ii): the bilinear optimum re-planned at an inflated target.

    ``replan(speed) -> Gait`` is the bilinear planner; ``first_speed`` the
    nonlinear speed of its gait at ``target``.  Returns ``(planned speed, Gait,
    Motion, evaluations)``.
    """
    gaits = {}

    def speed(planned):
        g = replan(planned)
        gaits[planned] = (g, evaluator.gait_motion(g))
        return gaits[planned][1].speed
    planned, _, evals = root_find(speed, target, target * target / first_speed, target)
    gait, motion = gaits[planned]
    return planned, gait, motion, evals
