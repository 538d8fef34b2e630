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
The globally optimal gait of a bilinear rectifier (Theorem 1): the public API.

.. math::

    \gamma = \min_{\omega} \max_{\lambda}\{\lambda : X(\omega) \succeq \lambda Y(\omega)\}
    \qquad (3.8)

:func:`solve_optimal_gait` validates the request, runs the frequency search
(:class:`~rectifier_ros.core.search.FrequencySearch`) of the fixed-frequency
problem (:class:`~rectifier_ros.core.problem.Problem`: the pencils X, Y of
(3.5) and Lemma 2) and, for an amplitude bound, searches the largest weight
beta of the blend (3.2) that meets it.  The result is a :class:`GaitResult`
holding the :class:`~rectifier_ros.core.gait.Gait`.  Also here:
:func:`solve_at_frequency`, :func:`cost_curve` (Fig. 3.4),
:func:`steady_speed` (4.10) and :func:`auto_frequency_range`.
"""

from dataclasses import dataclass, field
import time

import numpy as np

from . import pencil
from .amplitude import amplitude, AMPLITUDE_MEASURES, check_amplitude_measure
from .errors import (BoundaryOptimumError, GaitProblemError, InfeasibleError,
                     InvalidArgumentError, UnboundedError)
from .gait import Gait
from .model import BilinearRectifier
from .objectives import blend, make_objective
from .problem import Problem
from .search import FrequencySearch, POINTS_PER_DECADE
from .validation import check_frequency, check_frequency_range, check_speed

__all__ = ('AMPLITUDE_MEASURES', 'GaitResult', 'POINTS_PER_DECADE', 'auto_frequency_range',
           'cost_curve', 'solve_at_frequency', 'solve_optimal_gait', 'steady_speed')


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
    stiff = _spectral_norm(speed * model.Lambda[0] + model.K)
    damp = _spectral_norm(model.D)
    inert = _spectral_norm(model.J)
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


def _spectral_norm(A):
    """Return the largest singular value of A (``numpy.linalg.norm(A, 2)``, one call)."""
    return np.linalg.svd(A, compute_uv=False)[0]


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
    check_amplitude_measure(amplitude_measure)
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
        problem = Problem(model, blend(obj, beta), speed, basis)
        s = FrequencySearch(problem, omega_fixed, rng, auto, ppd)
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
        amp = np.inf if out[3] is None else amplitude(amplitude_measure, out[3], model.B)
        if amp > max_amplitude:
            out0, problem0, searched0 = search(0.0)
            if out0[0] not in ('ok', 'boundary'):
                out, problem, searched = out0, problem0, searched0
            elif amplitude(amplitude_measure, out0[3], model.B) > max_amplitude:
                amp0 = amplitude(amplitude_measure, out0[3], model.B)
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
            message += (f'; amplitude {amplitude(amplitude_measure, th, model.B):.6g} '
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
        gap = amplitude(measure, out[3], model.B) - bound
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
    problem = Problem(model, make_objective(objective), check_speed(speed), basis)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if np.any(~np.isfinite(omega)) or np.any(omega <= 0):
        raise InvalidArgumentError('frequencies must be positive and finite')
    cost, st, _, _ = problem.evaluate(omega)
    return cost, [pencil.STATUS_NAMES[int(s)] for s in st]
