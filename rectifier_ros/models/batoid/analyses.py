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
Batoid analyses of section 4.2: modes, basic, observed and optimal gaits.

Gait metrics are reported in physical units on the full wing: reduced
models are expanded with their embedding first (``theta = T theta_r``).

* tip amplitude: largest |z| over the outermost joints of the wings (m);
* phase lag down the wing: unwrapped phase of z along the right wing's outer
  edge (the last joint of each row, head to tail, skipping joints below 10 %
  of the largest edge amplitude), first minus last (rad, positive when the
  head leads, i.e. a wave travelling head to tail);
* symmetry: 'symmetric' (z_L = z_R), 'antisymmetric' (z_L = -z_R) or 'mixed';
* amplitude_bound_active: the gait is the optimum of the beta blend (3.2) with
  beta < 1, i.e. an amplitude bound moved it away from the unbounded optimum.
"""

import numpy as np

from . import data
from ..registry import build_model, resolve_parameters
from ...core.analysis import basic_gait, min_perturbation_gait, natural_modes
from ...core.errors import InvalidArgumentError
from ...core.objectives import blend, make_objective
from ...core.solver import solve_optimal_gait, steady_speed

OBJECTIVES = ('curvature', 'curvature_rate', 'power', 'actuation', 'actuation_rate')
#: |z_L -+ z_R| / |z_L +- z_R| below which a gait counts as (anti)symmetric.
SYMMETRY_TOL = 1e-6


def expand(bundle, theta_hat):
    """Full-model shape phasor ``T theta_hat`` (physical coordinates)."""
    T = bundle.extras['embedding']
    th = np.asarray(theta_hat, dtype=complex).reshape(-1)
    if th.shape != (T.shape[1],):
        raise InvalidArgumentError(
            f'theta_hat has {th.size} entries; the model has {T.shape[1]} shape variables')
    return T @ th


def wing_heights(bundle, theta_hat):
    """(z_left, z_right) joint-height phasors in m."""
    grid = bundle.extras['grid']
    full = expand(bundle, theta_hat)
    nl = grid.left.size
    return full[:nl], full[nl:nl + grid.right.size]


def body_angles(bundle, theta_hat):
    """Amplitudes (yaw, roll, pitch) in rad, zeros for the surge-only body."""
    grid = bundle.extras['grid']
    full = expand(bundle, theta_hat)
    ang = full[grid.n_points:]
    return np.abs(ang) if ang.size == 3 else np.zeros(3)


def tip_amplitude(bundle, theta_hat):
    """Largest amplitude over the outermost joints of both wings (m)."""
    grid = bundle.extras['grid']
    zl, zr = wing_heights(bundle, theta_hat)
    return float(max(np.abs(zl[grid.left.tip()]).max(), np.abs(zr[grid.right.tip()]).max()))


#: Default tip-amplitude bound as a fraction of the half span (docs/batoid.md, "Default
#: amplitude bound"): the reference's own 3 cm bound on the Atlantic ray (section 4.2.3).
TIP_BOUND_FRACTION = 0.3


def default_tip_bound(bundle):
    """Return the default tip-amplitude bound (m): TIP_BOUND_FRACTION times the half span."""
    return TIP_BOUND_FRACTION * bundle.info['half_span']


def tip_measure(bundle):
    """Callable ``theta_hat -> tip amplitude`` (an ``amplitude_measure`` for the solver)."""
    return lambda theta_hat: tip_amplitude(bundle, theta_hat)


#: Edge joints below this fraction of the largest edge amplitude carry no phase.
EDGE_AMPLITUDE_FLOOR = 0.1


def edge_phases(bundle, theta_hat):
    """
    Unwrapped phases of z along the right wing's outer edge, head to tail.

    Edge joints whose amplitude is below ``EDGE_AMPLITUDE_FLOOR`` times the
    largest edge amplitude are skipped (their phase is ill-defined).
    """
    grid = bundle.extras['grid']
    _, zr = wing_heights(bundle, theta_hat)
    z = zr[grid.right.edge()]
    a = np.abs(z)
    keep = a >= EDGE_AMPLITUDE_FLOOR * a.max()
    return np.unwrap(np.angle(z[keep]))


def phase_lag(bundle, theta_hat):
    """Phase lag down the wing: edge phase at the head minus at the tail (rad)."""
    ph = edge_phases(bundle, theta_hat)
    return float(ph[0] - ph[-1])


def symmetry(bundle, theta_hat):
    """('symmetric' | 'antisymmetric' | 'mixed', antisymmetric fraction in [0, 1])."""
    zl, zr = wing_heights(bundle, theta_hat)
    s = np.linalg.norm(zl + zr)
    a = np.linalg.norm(zl - zr)
    frac = float(a / max(np.hypot(s, a), np.finfo(float).tiny))
    if frac <= SYMMETRY_TOL:
        return 'symmetric', frac
    if frac >= 1.0 - SYMMETRY_TOL:
        return 'antisymmetric', frac
    return 'mixed', frac


def gait_metrics(bundle, gait):
    """Return JSON-able metrics of a Gait: tip amplitude, phase lag, symmetry, body angles."""
    th = gait.theta_hat
    kind, frac = symmetry(bundle, th)
    yaw, roll, pitch = body_angles(bundle, th)
    return {'frequency': gait.omega, 'tip_amplitude': tip_amplitude(bundle, th),
            'phase_lag': phase_lag(bundle, th), 'symmetry': kind,
            'antisymmetric_fraction': frac,
            'body_angles': {'yaw': float(yaw), 'roll': float(roll), 'pitch': float(pitch)},
            'speed': float(gait.speed), 'cost': float(gait.cost),
            'amplitude_bound_active': bool(gait.beta < 1.0)}


# -- bending test (section 4.1.3) --------------------------------------------------------------
def bending_test(bundle, force=1.0):
    """
    Apply a static tip load to the clamped wing (Fig. 4.9); return (tip stiffness, z).

    The force pulls the outermost joints of the right wing up (shared equally);
    the body is held, so only the wing block of K acts.
    """
    grid = bundle.extras['grid']
    K = bundle.extras['full_matrices']['K']
    N = grid.n_points
    tips = grid.left.size + grid.right.tip()
    f = np.zeros(N)
    f[tips] = float(force) / tips.size
    z = np.linalg.solve(K[:N, :N], f)
    return float(force / z[tips].mean()), z


# -- natural modes -------------------------------------------------------------
def modes(bundle, count=10):
    """
    Compute the first ``count`` undamped natural modes; rigid rotations are skipped.

    Returns a list of ``{'frequency', 'symmetry', 'tip_amplitude'}`` (mode
    shapes J-normalized) and the :class:`NaturalModes` object.
    """
    nm = natural_modes(bundle.bilinear, count=count)
    out = []
    for k, w in enumerate(nm.frequencies):
        shape = nm.shapes[:, k]
        out.append({'frequency': float(w), 'symmetry': symmetry(bundle, shape)[0],
                    'tip_amplitude': tip_amplitude(bundle, shape)})
    return out, nm


# -- basic gait (2.8) --------------------------------------------------------------
def basic(params, omega=1.0):
    """
    Compute the basic gait of section 4.2.2: body translating along y only, curvature measure.

    ``params`` are batoid parameters; the surge-only, symmetric model is built
    (the wings are independent there, footnote 1 of section 4.2.2, so the
    symmetric and antisymmetric results coincide).  Returns
    ``(bundle, BasicGait, metrics)`` with the gait normalized to unit
    curvature, ``theta_hat^* T_c theta_hat = 1``.
    """
    p = dict(resolve_parameters('batoid', params))
    p.update(body_dof='surge', reduction='symmetric')
    bundle = build_model('batoid', p)
    bg = basic_gait(bundle.bilinear, omega, weight='curvature')
    th = bg.gait.theta_hat
    metrics = {'frequency': float(omega), 'thrust_ratio': bg.thrust_ratio,
               'phase_lag': phase_lag(bundle, th), 'tip_amplitude': tip_amplitude(bundle, th),
               'speed_direction': float(np.sign(steady_speed(bundle.bilinear, th, omega)))}
    return bundle, bg, metrics


# -- observed gait (Table 4.4), (4.10) and Lemma 5 -------------------------------------
def observed_wing(bundle, tip=None, lag=None):
    """
    Return the wing phasor of Table 4.4: amplitude proportional to x^2, straight phase lag in y.

    The amplitude is ``tip * (x / x_tip)^2`` (x from the midline, x_tip the
    outermost joint), the phase ``lag * (y - y_tail) / (y_head - y_tail)``
    (head leads).  Returns (z_left, z_right), symmetric.
    """
    grid = bundle.extras['grid']
    obs = bundle.info.get('observed')
    if obs is None and (tip is None or lag is None):
        raise InvalidArgumentError('no observed gait for this grid; give tip and lag')
    tip = obs['tip_amplitude'] if tip is None else float(tip)
    lag = obs['phase_lag'] if lag is None else float(lag)
    out = []
    for w in grid.wings:
        x = np.abs(w.joints[:, 0])
        y = w.joints[:, 1]
        amp = tip * (x / x.max()) ** 2
        y_head, y_tail = y.max(), y.min()
        phase = lag * (y - y_tail) / (y_head - y_tail)
        out.append(amp * np.exp(1j * phase))
    return tuple(out)


def imposed_shape(bundle, z_left, z_right, omega, speed, passive_body=True):
    r"""
    Model shape phasor for imposed wing heights; body angles respond passively.

    The unactuated rows of (2.6) give the body angles,
    :math:`Z_{bb}\hat\phi_b = -Z_{bz}\hat z` (or zero if not ``passive_body``).
    """
    T = bundle.extras['embedding']
    grid = bundle.extras['grid']
    full = np.zeros(T.shape[0], dtype=complex)
    full[:grid.n_points] = np.concatenate((z_left, z_right))
    th = T.T @ full            # orthonormal: the reduced coordinates of the wing part
    m = bundle.bilinear
    body = np.flatnonzero(np.all(m.B == 0, axis=1))
    if body.size and passive_body:
        Z = m.impedance(omega, speed)
        wing = np.setdiff1d(np.arange(m.n), body)
        th[body] = np.linalg.solve(Z[np.ix_(body, body)], -Z[np.ix_(body, wing)] @ th[wing])
    return th


def observed_analysis(bundle, omega=None, speed=None):
    """
    Steady speed (4.10) of the observed gait and the Lemma 5 gait reaching ``speed``.

    Defaults: the observed frequency of Table 4.4 and 2 body lengths per second.
    """
    obs = bundle.info.get('observed')
    if obs is None:
        raise InvalidArgumentError('no observed gait (Table 4.4) for this grid')
    omega = obs['frequency'] if omega is None else float(omega)
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    m = bundle.bilinear
    zl, zr = observed_wing(bundle)
    th_passive = imposed_shape(bundle, zl, zr, omega, speed)
    th_fixed = imposed_shape(bundle, zl, zr, omega, speed, passive_body=False)
    v_passive = steady_speed(m, th_passive, omega)
    v_fixed = steady_speed(m, th_fixed, omega)
    gait = min_perturbation_gait(m, th_passive, omega, speed)
    return {
        'frequency': omega, 'speed_target': speed,
        'observed': {'speed': v_passive, 'speed_body_fixed': v_fixed,
                     'tip_amplitude': tip_amplitude(bundle, th_passive),
                     'phase_lag': phase_lag(bundle, th_passive)},
        'perturbed': {'speed': float(gait.speed), **gait_metrics(bundle, gait),
                      'distance': float(np.linalg.norm(gait.theta_hat - th_passive)),
                      'observed_norm': float(np.linalg.norm(th_passive))},
        'theta_observed': th_passive, 'gait': gait,
    }


# -- optimal gaits (section 4.2.3) ------------------------------------------------------
def _solve(bundle, objective, speed, **kw):
    """Solve directly, or through the two reductions for a full mirror-symmetric model."""
    if bundle.info['reduction'] == 'full' and bundle.info.get('parameters'):
        return solve_by_symmetry(bundle, objective, speed, **kw)
    return solve_optimal_gait(bundle.bilinear, objective, speed, **kw)


def optimal(bundle, objective, frequency=None, frequency_range=(0.3, 300.0), max_tip=None,
            speed=None):
    """
    Solve one optimal gait problem and attach the batoid metrics.

    ``frequency`` fixes omega (e.g. the observed one), otherwise the range is
    searched; ``max_tip`` bounds the tip amplitude through beta (3.2).
    A full model is solved through its two reductions
    (:func:`solve_by_symmetry`, same optimum, about four times faster).
    Returns ``(GaitResult, metrics or None)``.
    """
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    kw = {}
    if max_tip is not None:
        kw = {'max_amplitude': float(max_tip), 'amplitude_measure': tip_measure(bundle)}
    if frequency is not None:
        res = _solve(bundle, objective, speed, frequency=frequency, **kw)
    else:
        res = _solve(bundle, objective, speed, frequency_range=frequency_range, **kw)
    metrics = None if res.gait is None else {'status': res.status, 'beta': res.beta,
                                             **gait_metrics(bundle, res.gait)}
    return res, metrics


def bounded_optimal(bundle, objective, max_tip, frequency=None, frequency_range=(0.3, 300.0),
                    speed=None, rtol=1e-3, points_per_decade=12):
    r"""
    Optimal gait with the tip amplitude bounded through beta of (3.2).

    The largest beta whose optimum of :math:`(1-\beta)\Pi_a + \beta\Pi_o`
    keeps the tip amplitude within ``max_tip`` is found by bisection on
    logit(beta) until the amplitude lies in ``[(1 - rtol) max_tip, max_tip]``
    (the amplitude is nondecreasing in beta).  Returns ``(GaitResult,
    metrics)``; ``metrics['cost']`` is the cost of the original objective
    and ``metrics['beta']`` the weight found.
    """
    max_tip = float(max_tip)
    if not np.isfinite(max_tip) or max_tip <= 0:
        raise InvalidArgumentError(f'max_tip must be positive, got {max_tip}')
    model = bundle.bilinear
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    obj = make_objective(objective)
    kw = ({'frequency': frequency} if frequency is not None
          else {'frequency_range': frequency_range, 'points_per_decade': points_per_decade})

    def solve(beta):
        res = _solve(bundle, blend(obj, beta), speed, **kw)
        if res.gait is None:
            return res, np.inf
        return res, tip_amplitude(bundle, res.gait.theta_hat)

    best, amp = solve(1.0)
    beta = 1.0
    if amp > max_tip:
        best, amp = solve(0.0)
        beta = 0.0
        if amp > max_tip:
            raise InvalidArgumentError(
                f'no gait reaches {speed:g} m/s with a tip amplitude below {max_tip:g} m '
                f'(smallest {amp:.4g} m)')
        t_lo, t_hi = -40.0, 40.0
        for _ in range(100):
            t = 0.5 * (t_lo + t_hi)
            b = 1.0 / (1.0 + np.exp(-t))
            res, a = solve(b)
            if a <= max_tip:
                t_lo, best, beta, amp = t, res, b, a
                if a >= (1.0 - rtol) * max_tip:
                    break
            else:
                t_hi = t
            if t_hi - t_lo < 1e-9:
                break
    g = best.gait
    xi = np.concatenate((g.theta_hat, g.u_hat))
    cost = 0.5 * float(np.real(np.vdot(xi, obj.pi(model, [g.omega])[0] @ xi)))
    metrics = {'status': best.status, **gait_metrics(bundle, g), 'beta': beta, 'cost': cost}
    return best, metrics


def reduced_bundles(bundle):
    """Return the symmetric and antisymmetric reductions of a full-model bundle (cached)."""
    if bundle.info['reduction'] != 'full':
        raise InvalidArgumentError('reduced_bundles needs a full model (reduction = full)')
    cache = bundle.extras.setdefault('_reduced', {})
    if not cache:
        params = dict(bundle.info['parameters'])
        for red in ('symmetric', 'antisymmetric'):
            cache[red] = build_model('batoid', {**params, 'reduction': red})
    return cache


def solve_by_symmetry(bundle, objective, speed=None, **kwargs):
    """
    Solve the full model's optimal gait through its two reductions (section 3.1.2).

    The mirror symmetry block-diagonalizes X(omega) and Y(omega), so the full
    optimum is the better of the symmetric and antisymmetric optima (tested
    against the direct solve); each half problem costs about 1/8 of the full
    eigenvalue work.  ``kwargs`` go to :func:`solve_optimal_gait`; an
    ``amplitude_measure`` callable receives the *full* shape phasor.  Returns
    a :class:`GaitResult` whose gait lives on the full model.
    """
    from ...core.gait import Gait
    full = bundle.bilinear
    speed = bundle.info['speed_nominal'] if speed is None else float(speed)
    results = {}
    for red, b in reduced_bundles(bundle).items():
        kw = dict(kwargs)
        measure = kw.get('amplitude_measure')
        if callable(measure):
            T = b.extras['embedding']
            kw['amplitude_measure'] = (lambda th, T=T, f=measure: f(T @ th))
        results[red] = (b, solve_optimal_gait(b.bilinear, objective, speed, **kw))
    with_gait = [(r.gait.cost, red) for red, (_, r) in results.items() if r.gait is not None]
    if any(r.status == 'unbounded' for _, r in results.values()):
        pick = next(red for red, (_, r) in results.items() if r.status == 'unbounded')
    elif with_gait:
        pick = min(with_gait)[1]
    else:
        pick = 'symmetric'
    b, res = results[pick]
    other = results['antisymmetric' if pick == 'symmetric' else 'symmetric'][1]
    if res.gait is not None:
        g = res.gait
        T, Tu = b.extras['embedding'], b.extras['input_embedding']
        res.gait = Gait(omega=g.omega, u_hat=Tu @ g.u_hat, theta_hat=T @ g.theta_hat,
                        eta=full.eta, B=full.B, cost=g.cost, speed=g.speed,
                        speed_target=g.speed_target, beta=g.beta, objective=g.objective,
                        joint_names=full.actuator_names)
    if other.omega_grid.shape == res.omega_grid.shape and \
            np.allclose(other.omega_grid, res.omega_grid):
        res.cost_grid = np.minimum(res.cost_grid, other.cost_grid)
    res.solve_time += other.solve_time
    res.n_evaluations += other.n_evaluations
    res.message += f' ({pick} half of the mirror-symmetric model)'
    return res


def optimal_table(bundle, objectives=OBJECTIVES, frequency_range=(0.3, 300.0)):
    """Optimal gaits at the observed frequency and at the best frequency, per objective."""
    obs = bundle.info.get('observed')
    rows = {}
    for obj in objectives:
        row = {}
        if obs is not None:
            row['observed_frequency'] = optimal(bundle, obj, frequency=obs['frequency'])[1]
        res, met = optimal(bundle, obj, frequency_range=frequency_range)
        row['global'] = met if met is not None else {'status': res.status}
        row['global']['message'] = res.message
        rows[obj] = row
    return rows


def observed_frequency(species):
    """Observed flapping frequency of Table 4.4 (rad/s)."""
    return data.OBSERVED[species][0]
