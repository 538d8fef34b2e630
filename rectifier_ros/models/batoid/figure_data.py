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
Data of the batoid comparison figures (section 4.2.3, appendix 6.6), as arrays.

No plotting here: each function returns plain arrays and JSON-able numbers
that a plotting front end draws.

* :func:`normalized_cost_curves` -- the minimum cost of the five objectives
  against omega (Figs. 6.16-6.17), each divided by its smallest finite value,
  so that all five share one axis;
* :func:`wing_contours` -- amplitude and phase of z over the right wing's
  joints (Figs. 4.18, 4.24, 4.26: amplitude in m, phase in units of 2 pi);
* :func:`optimal_contours` -- those contours for the optimal gait of every
  objective;
* :func:`gait_comparison` -- the optimal, basic and observed gaits of one ray
  on the same wing, with their tip amplitude and phase lag
  (:func:`reference_gaits`: the basic and observed ones);
* :func:`figure_set` -- all of the above for one ray.
"""

import numpy as np

from . import analyses as an
from ...core.solver import cost_curve

#: Frequencies of the cost curves (rad/s): 0.3 to 300, 10 points per decade.
DEFAULT_OMEGA = np.logspace(np.log10(0.3), np.log10(300.0), 31)

#: Frequency range (rad/s) searched for the optimal gaits when no frequency is imposed.
DEFAULT_RANGE = (0.3, 300.0)


def normalized_cost_curves(bundle, omega=DEFAULT_OMEGA, objectives=an.OBJECTIVES, speed=None):
    """
    Minimum cost of each objective against omega, normalized by its minimum.

    ``bundle`` should be a reduced (symmetric or antisymmetric) model, or a
    full one whose halves are solved separately (the full curve is the
    smaller of the two halves at every omega, section 3.1.2).  Returns
    ``{'omega': (K,), 'curves': {objective: (K,)}, 'minimum': {objective:
    {'omega', 'cost'}}}``; infeasible points are ``inf``.
    """
    omega = np.asarray(omega, dtype=float)
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    halves = (list(an.reduced_bundles(bundle).values()) if bundle.info['reduction'] == 'full'
              else [bundle])
    curves, minimum = {}, {}
    for obj in objectives:
        cost = np.full(omega.size, np.inf)
        for half in halves:
            c, _ = cost_curve(half.bilinear, obj, speed, omega)
            cost = np.minimum(cost, np.where(np.isfinite(c), c, np.inf))
        finite = np.isfinite(cost) & (cost > 0)
        if not np.any(finite):
            curves[obj] = cost
            minimum[obj] = {'omega': float('nan'), 'cost': float('nan')}
            continue
        k = int(np.argmin(np.where(finite, cost, np.inf)))
        curves[obj] = cost / cost[k]
        minimum[obj] = {'omega': float(omega[k]), 'cost': float(cost[k])}
    return {'omega': omega, 'curves': curves, 'minimum': minimum}


def wing_contours(bundle, theta_hat):
    """
    Amplitude (m) and phase (units of 2 pi, head leading positive) of the right wing's joints.

    Returns ``{'x', 'y', 'amplitude', 'phase'}`` over the joints of the right
    wing; the phase is relative to the joint of largest amplitude, wrapped
    to (-0.5, 0.5].
    """
    grid = bundle.extras['grid']
    _, zr = an.wing_heights(bundle, theta_hat)
    ref = zr[int(np.argmax(np.abs(zr)))]
    rel = zr * np.conj(ref) / max(abs(ref), np.finfo(float).tiny)
    phase = np.angle(rel) / (2.0 * np.pi)
    return {'x': grid.right.joints[:, 0].copy(), 'y': grid.right.joints[:, 1].copy(),
            'amplitude': np.abs(zr), 'phase': phase}


def _solve(bundle, objective, frequency, max_tip, frequency_range, speed):
    if max_tip is not None:
        return an.bounded_optimal(bundle, objective, max_tip, frequency=frequency,
                                  frequency_range=frequency_range, speed=speed)
    return an.optimal(bundle, objective, frequency=frequency, frequency_range=frequency_range,
                      speed=speed)


def _optimal_entry(objective, contours):
    """Return the comparison's optimal entry made of an entry of :func:`optimal_contours`."""
    met = contours.get('metrics')
    if met is None:
        return {'objective': objective, 'status': contours['status']}
    return {'contours': contours['contours'], 'tip_amplitude': met['tip_amplitude'],
            'phase_lag': met['phase_lag'], 'frequency': met['frequency'],
            'objective': objective, 'status': met['status'], 'beta': met['beta']}


def _contours_of(bundle, res, metrics):
    if res.gait is None:
        return {'status': res.status}
    return {'contours': wing_contours(bundle, res.gait.theta_hat), 'metrics': metrics}


def reference_gaits(bundle, speed=None):
    """
    Return the basic and observed gaits of one ray on the same wing (contours and metrics).

    The basic gait (2.8) is scaled to the observed tip amplitude (it is
    defined up to scale); the observed gait (Table 4.4) is imposed on the
    wings with the body angles responding passively at ``speed`` (default
    the nominal speed).  Returns ``{'basic': {...}, 'observed': {...}}``,
    each with ``contours`` (:func:`wing_contours`), ``tip_amplitude`` (m),
    ``phase_lag`` (rad) and ``frequency`` (rad/s); no ``observed`` entry for a
    grid without an observed gait.
    """
    obs = bundle.info.get('observed')
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    basic_bundle, bg, bmet = an.basic(bundle.info['parameters'])
    th_b = bg.gait.theta_hat
    if obs is not None:
        th_b = th_b * (obs['tip_amplitude'] / an.tip_amplitude(basic_bundle, th_b))
    out = {'basic': {'contours': wing_contours(basic_bundle, th_b),
                     'tip_amplitude': an.tip_amplitude(basic_bundle, th_b),
                     'phase_lag': bmet['phase_lag'], 'frequency': bmet['frequency']}}
    if obs is not None:
        zl, zr = an.observed_wing(bundle)
        th_o = an.imposed_shape(bundle, zl, zr, obs['frequency'], speed)
        out['observed'] = {'contours': wing_contours(bundle, th_o),
                           'tip_amplitude': an.tip_amplitude(bundle, th_o),
                           'phase_lag': an.phase_lag(bundle, th_o),
                           'frequency': obs['frequency']}
    return out


def gait_comparison(bundle, objective='power', frequency=None, max_tip=None,
                    frequency_range=DEFAULT_RANGE, speed=None):
    """
    Optimal, basic and observed gaits of one ray on the same wing (contours and metrics).

    ``frequency`` None searches ``frequency_range``; ``max_tip`` bounds the
    optimal gait's tip amplitude through beta (3.2); ``speed`` defaults to
    the nominal speed.  Returns ``{'optimal': {...}, **reference_gaits}``;
    the optimal entry has ``contours`` (:func:`wing_contours`),
    ``tip_amplitude`` (m), ``phase_lag`` (rad), ``frequency`` (rad/s),
    ``objective``, ``status`` and ``beta`` (only ``objective`` and
    ``status`` if no gait was found).
    """
    res, met = _solve(bundle, objective, frequency, max_tip, frequency_range, speed)
    return {'optimal': _optimal_entry(objective, _contours_of(bundle, res, met)),
            **reference_gaits(bundle, speed)}


def optimal_contours(bundle, objectives=an.OBJECTIVES, frequency=None, max_tip=None,
                     frequency_range=DEFAULT_RANGE, speed=None):
    """
    Contours and metrics of the optimal gait of each objective.

    ``frequency`` None searches ``frequency_range``; ``max_tip`` bounds the
    tip amplitude through beta (3.2); ``speed`` defaults to the nominal
    speed.  Returns ``{objective: {'contours', 'metrics'}}`` (metrics of
    :func:`analyses.gait_metrics`, plus status and beta); an objective
    without a gait maps to ``{'status': ...}``.
    """
    out = {}
    for obj in objectives:
        res, met = _solve(bundle, obj, frequency, max_tip, frequency_range, speed)
        out[obj] = _contours_of(bundle, res, met)
    return out


def figure_set(bundle, objective='power', max_tip=None, omega=DEFAULT_OMEGA, frequency=None,
               frequency_range=DEFAULT_RANGE, speed=None):
    """
    Return the data of the three comparison figures of one ray.

    ``{'cost_curves': normalized_cost_curves, 'optimal': optimal_contours,
    'comparison': gait_comparison}``, the optimal gaits at ``frequency``
    (None: searched over ``frequency_range``) with the tip bound
    ``max_tip``; the comparison's optimal gait is the ``objective`` entry of
    the optimal contours (solved once) when ``objective`` is one of them.
    """
    optimal = optimal_contours(bundle, frequency=frequency, max_tip=max_tip,
                               frequency_range=frequency_range, speed=speed)
    if objective in optimal:
        comparison = {'optimal': _optimal_entry(objective, optimal[objective]),
                      **reference_gaits(bundle, speed)}
    else:
        comparison = gait_comparison(bundle, objective, frequency, max_tip, frequency_range,
                                     speed)
    return {'cost_curves': normalized_cost_curves(bundle, omega=omega, speed=speed),
            'optimal': optimal, 'comparison': comparison}
