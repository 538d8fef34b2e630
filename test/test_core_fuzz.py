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
Property-based tests of the numerical core under bad input, no ROS.

1. Every defect of a model (shape, NaN/Inf, asymmetry, sign, definiteness, rank,
   names) raises :class:`InvalidModelError` naming the field; every bad solver
   argument raises :class:`InvalidArgumentError` naming the argument.
2. Over random models the solver returns either a valid gait -- the speed of
   (4.10) equals the target to 1e-8 relative and the cost is that of its own
   phasors (Lemma 6, recomputed by ``core_models.direct_cost``) to 1e-8 relative --
   or one of the documented statuses with its message.  Families with a known
   outcome: no skew part (infeasible), a negative-definite objective (unbounded),
   a narrow range away from the optimum (boundary or a local optimum that never
   beats the global one).

Tolerances: 1e-8 relative is four orders above the solver's own refinement
(1e-10 on omega, Newton-polished eigenvectors) and below any modelling effect;
the models are kept in a well-conditioned range (speeds 1e-3..10 m/s, frequency
ranges inside 1e-3..1e4 rad/s).  What happens outside that range is pinned by
the targeted tests at the end (inputs at the edge of validation that the core must
handle).
"""

import re
import warnings

from core_models import direct_cost, random_model
from hypothesis import assume, event, given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
from rectifier_ros.core.errors import (GaitProblemError, InvalidArgumentError,
                                       InvalidModelError, RectifierValueError)
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.objectives import make_objective, PolynomialObjective
from rectifier_ros.core.solver import solve_optimal_gait

#: Outcomes documented by GaitResult / GaitProblemError.
STATUSES = ('ok', 'infeasible', 'unbounded', 'boundary', 'failed')
OBJECTIVES = ('power', 'torque', 'shape_rate', 'torque_rate', 'shape', 'perturbation',
              'power+0.5*torque', {'torque': 1.0, 'shape_rate': 0.01})
RTOL = 1e-8
MODEL_FIELDS = ('J', 'D', 'K', 'B', 'Lambda', 'Q0', 'm', 'A0', 'Q1', 'Q2', 'eta')
SETTINGS = {'deadline': None, 'derandomize': True, 'database': None,
            'suppress_health_check': [HealthCheck.too_slow, HealthCheck.data_too_large]}


def _fields(model):
    return {k: getattr(model, k) for k in model.__dataclass_fields__}


@st.composite
def base_models(draw, p=None, min_n=2, full=False):
    """
    Draw a valid random rectifier (core_models.random_model) of ``min_n``-5 shapes.

    One shape (n = 1) has no skew part: such a model never rectifies (infeasible).
    ``full``: as many actuators as shapes (l = n).
    """
    n = draw(st.integers(min_n, 5), label='n')
    ell = n if full else draw(st.integers(1, n), label='ell')
    p = draw(st.sampled_from([1, 2]), label='p') if p is None else p
    seed = draw(st.integers(0, 2 ** 16), label='seed')
    return random_model(n=n, ell=ell, seed=seed, p=p,
                        skew=draw(st.floats(0.2, 1.5), label='skew'),
                        stiffness=draw(st.booleans(), label='stiffness'),
                        # no subnormal scales: see test_overflowing_scales_...
                        sym=draw(st.just(0.0) | st.floats(1e-3, 0.6), label='sym'))


@st.composite
def single_actuator_models(draw):
    """Draw a random rectifier with one actuator (l = 1): Y(omega) is a scalar."""
    return random_model(n=draw(st.integers(2, 5)), ell=1, seed=draw(st.integers(0, 2 ** 16)),
                        skew=draw(st.floats(0.2, 1.5)))


# -- 1. bad models --------------------------------------------------------------------------
def _defect(data, model):
    """Draw one defect: return (changes, field named in the message, message regex)."""
    n, ell, p = model.n, model.n_actuators, model.p
    kind = data.draw(st.sampled_from(
        ['shape', 'nonfinite', 'asymmetric', 'mass', 'not_psd', 'rank', 'drag', 'names',
         'not_numeric', 'no_lambda', 'weights']), label='defect')
    if kind == 'shape':
        field = data.draw(st.sampled_from(['D', 'K', 'B', 'Lambda', 'Q0', 'A0', 'Q1', 'Q2',
                                           'eta', 'J']))
        good = np.asarray(getattr(model, field))
        axis = data.draw(st.integers(0, good.ndim - 1))
        bad = np.concatenate([good, np.take(good, [0], axis=axis)], axis=axis)
        if field == 'J':
            return {'J': bad}, 'J', r'J must be a nonempty square matrix'
        if field == 'B' and axis == 1:
            # an extra actuator column is a valid shape, but a repeated column has rank < l
            return {'B': bad}, 'B', r'B \(.*\) must have full column rank'
        if field == 'Lambda' and axis == 0:
            # a longer Lambda is a larger p: the drag Q0 no longer fits
            return {'Lambda': bad}, 'Q0', r'Q0 has shape'
        return {field: bad}, field, rf'{field} has shape'
    if kind == 'nonfinite':
        field = data.draw(st.sampled_from(MODEL_FIELDS))
        value = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        if field == 'm':
            return {'m': value}, 'm', r'm must be finite'
        bad = np.array(getattr(model, field), dtype=float)
        flat = bad.reshape(-1)
        flat[data.draw(st.integers(0, flat.size - 1))] = value
        return {field: bad}, field, rf'{field} must be finite'
    if kind == 'asymmetric':
        field = data.draw(st.sampled_from(['J', 'D', 'K'] + (['Q0'] if p > 1 else [])))
        bad = np.array(getattr(model, field))
        assume(bad.shape[0] >= 2)                   # a 1 x 1 matrix is always symmetric
        rel = data.draw(st.floats(1e-6, 1.0), label='relative asymmetry')
        i, j = data.draw(st.permutations(range(bad.shape[0])))[:2]
        bad[i, j] += rel * max(np.abs(bad).max(), 1e-3)
        return {field: bad}, field, rf'{field} must be symmetric'
    if kind == 'mass':
        m = data.draw(st.floats(-1e6, 0.0), label='m')
        return {'m': m}, 'm', r'm must be > 0'
    if kind == 'not_psd':
        field = data.draw(st.sampled_from(['J', 'D']))
        good = np.asarray(getattr(model, field))
        lo = np.linalg.eigvalsh(good)[0]
        depth = data.draw(st.floats(1e-6, 10.0)) * max(np.abs(good).max(), 1e-3)
        return ({field: good - (lo + depth) * np.eye(n)}, field,
                rf'{field} must be positive semidefinite')
    if kind == 'rank':
        B = np.array(model.B)
        k = data.draw(st.integers(0, ell - 1))
        if ell == 1 or data.draw(st.booleans()):
            B[:, k] = 0.0
        else:
            j = (k + 1) % ell
            B[:, k] = data.draw(st.floats(-3, 3)) * B[:, j]
        return {'B': B}, 'B', r'must have full column rank'
    if kind == 'drag':
        Q0 = np.array(model.Q0)
        Q0[0, 0] = -data.draw(st.floats(0.0, 10.0))
        return {'Q0': Q0}, 'Q0', r'a_1 must be positive'
    if kind == 'names':
        which = data.draw(st.sampled_from(['actuator_names', 'shape_names']))
        count = ell if which == 'actuator_names' else n
        if count > 1 and data.draw(st.booleans()):
            return {which: ['same'] * count}, which, rf'{which} must be unique'
        return ({which: [f'x{i}' for i in range(count + 1)]}, which,
                rf'{which} has {count + 1} entries')
    if kind == 'not_numeric':
        field = data.draw(st.sampled_from(['J', 'D', 'K', 'B', 'Lambda', 'Q0']))
        bad = data.draw(st.sampled_from(['stiff', [[1.0, 'x']], [[1.0], [1.0, 2.0]],
                                         (np.eye(n) * 1j).tolist()]))
        return {field: bad}, field, rf'{field} must be a real numeric array'
    if kind == 'no_lambda':
        return {'Lambda': np.zeros((0, n, n))}, 'Lambda', r'at least one matrix'
    w = -np.eye(n) * data.draw(st.floats(1e-3, 10.0))
    return {'weights': {'curvature': w}}, "weights['curvature']", r'positive semidefinite'


@settings(max_examples=300, **SETTINGS)
@given(data=st.data())
def test_every_model_defect_is_a_named_invalid_model_error(data):
    model = data.draw(base_models(min_n=1), label='model')
    before = {k: np.copy(v) for k, v in _fields(model).items() if isinstance(v, np.ndarray)}
    changes, field, pattern = _defect(data, model)
    fields = _fields(model)
    fields.update(changes)
    with pytest.raises(InvalidModelError, match=pattern) as exc:
        BilinearRectifier(**fields)
    assert field in str(exc.value)
    # The failed construction loses nothing: the valid model is unchanged and still solves.
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(model, k), v)
    with pytest.raises(InvalidModelError, match=pattern):
        model.replace(**changes)


# -- 1b. bad solver arguments -----------------------------------------------------------------
BAD_ARGUMENTS = [
    ({'speed': 0.0}, 'speed', 'speed must be nonzero'),
    ({'speed': -0.0}, 'speed', 'speed must be nonzero'),
    ({'speed': float('nan')}, 'speed', 'speed must be finite'),
    ({'speed': float('-inf')}, 'speed', 'speed must be finite'),
    ({'speed': None}, 'speed', 'speed must be a real number'),
    ({'speed': [0.1, 0.2]}, 'speed', 'speed must be a real number'),
    ({'speed': 'fast'}, 'speed', 'speed must be a real number'),
    ({'frequency': 0.0}, 'frequency', 'frequency must be positive'),
    ({'frequency': -3.0}, 'frequency', 'frequency must be positive'),
    ({'frequency': float('inf')}, 'frequency', 'frequency must be positive and finite'),
    ({'frequency': 'high'}, 'frequency', 'frequency must be a real number'),
    ({'frequency': (1.0, 2.0, 3.0)}, 'frequency', 'frequency range must be a pair'),
    ({'frequency_range': (5.0, 1.0)}, 'frequency range', 'empty or reversed'),
    ({'frequency_range': (2.0, 2.0)}, 'frequency range', 'empty or reversed'),
    ({'frequency_range': (-1.0, 1.0)}, 'frequency range', 'must be positive'),
    ({'frequency_range': (0.0, 1.0)}, 'frequency range', 'must be positive'),
    ({'frequency_range': (-5.0, -1.0)}, 'frequency range', 'must be positive'),
    ({'frequency_range': (1.0, float('nan'))}, 'frequency range', 'must be finite'),
    ({'frequency_range': (1.0, float('inf'))}, 'frequency range', 'must be finite'),
    ({'frequency_range': 5.0}, 'frequency range', 'must be a pair'),
    ({'frequency': 2.0, 'frequency_range': (1.0, 3.0)}, 'frequency', 'not both'),
    ({'objective': {'power': -1.0}}, 'objective weights', '>= 0'),
    ({'objective': {'power': 1.0, 'torque': -1e-12}}, 'objective weights', '>= 0'),
    ({'objective': {'power': float('nan')}}, 'objective weights', 'finite'),
    ({'objective': {'power': 0.0, 'torque': 0.0}}, 'objective', 'needs a positive weight'),
    ({'objective': 'power+-0.5*torque'}, 'objective weights', '>= 0'),
    ({'objective': 'nope'}, 'objective', 'unknown objective'),
    ({'objective': ''}, 'objective', 'unknown objective'),
    ({'objective': 42}, 'objective', 'must be a name or an Objective'),
    ({'objective': {'power': 'x'}}, 'objective weight', 'must be a number'),
    ({'max_amplitude': 0.0}, 'max_amplitude', 'must be positive'),
    ({'max_amplitude': -1.0}, 'max_amplitude', 'must be positive'),
    ({'max_amplitude': float('nan')}, 'max_amplitude', 'must be positive'),
    ({'amplitude_measure': 'loudness'}, 'amplitude_measure', 'must be one of'),
    ({'points_per_decade': 1}, 'points_per_decade', 'at least 2'),
    ({'points_per_decade': 'many'}, 'points_per_decade', 'must be an integer'),
    ({'basis': 'fourier'}, 'basis', "must be 'shape' or 'input'"),
]


@pytest.mark.parametrize('bad, field, match', BAD_ARGUMENTS)
def test_bad_solver_arguments_are_named_invalid_argument_errors(bad, field, match):
    model = random_model(n=3, seed=1)
    kwargs = {'objective': 'power', 'speed': 0.3}
    kwargs.update(bad)
    with pytest.raises(InvalidArgumentError, match=match) as exc:
        solve_optimal_gait(model, **kwargs)
    assert field in str(exc.value)


def test_a_model_that_is_not_a_rectifier_is_a_named_error():
    with pytest.raises(InvalidArgumentError, match='model must be a BilinearRectifier'):
        solve_optimal_gait({'J': np.eye(2)}, 'power', 0.3)


@settings(max_examples=60, **SETTINGS)
@given(data=st.data())
def test_fuzzed_frequency_ranges_and_weights_are_named_errors(data):
    """Any empty, reversed or non-positive range and any negative weight: a named error."""
    model = random_model(n=2, seed=data.draw(st.integers(0, 50)))
    kind = data.draw(st.sampled_from(['range', 'weights', 'speed']))
    if kind == 'range':
        lo = data.draw(st.floats(-1e6, 1e6, allow_nan=False))
        hi = data.draw(st.floats(-1e6, 1e6, allow_nan=False) | st.just(lo))
        if lo > 0 and hi > lo:
            hi = lo - data.draw(st.floats(0.0, 1e6))        # reversed or empty
        reason = 'must be positive' if lo <= 0 else 'is empty or reversed'
        with pytest.raises(InvalidArgumentError, match=f'frequency range {reason}'):
            solve_optimal_gait(model, 'power', 0.3, frequency_range=(lo, hi))
    elif kind == 'weights':
        names = data.draw(st.lists(st.sampled_from(['power', 'torque', 'shape_rate']),
                                   min_size=1, max_size=3, unique=True))
        weights = {nm: data.draw(st.floats(0.0, 10.0)) for nm in names}
        weights[data.draw(st.sampled_from(names))] = -data.draw(st.floats(1e-300, 1e6))
        with pytest.raises(InvalidArgumentError, match='>= 0'):
            solve_optimal_gait(model, weights, 0.3)
    else:
        speed = data.draw(st.sampled_from([0.0, -0.0, np.nan, np.inf, -np.inf]))
        with pytest.raises(InvalidArgumentError, match='speed must be'):
            solve_optimal_gait(model, 'torque', speed)


@pytest.mark.parametrize('coefficient, match', [
    (lambda n, ell: np.zeros((n + ell + 1, n + ell + 1)), 'has shape'),
    (lambda n, ell: np.triu(np.ones((n + ell, n + ell))), 'not Hermitian'),
    (lambda n, ell: np.full((n + ell, n + ell), np.nan), 'omega\\*\\*0'),
])
def test_bad_custom_objective_is_a_named_error(coefficient, match):
    model = random_model(n=3, seed=2)
    obj = PolynomialObjective('custom', lambda m: {0: coefficient(m.n, m.n_actuators)})
    with pytest.raises(InvalidArgumentError, match=match) as exc:
        solve_optimal_gait(model, obj, 0.3, frequency=1.0)
    assert 'objective custom' in str(exc.value)


# -- 2. solver outcomes over random models -------------------------------------------------------
def _pi(objective, model):
    obj = make_objective(objective)
    return lambda w: obj.pi(model, [w])[0]


def check_result(model, objective, speed, res, max_amplitude=None, measure='shape_norm'):
    """Assert that ``res`` is a valid gait or a documented failure; return its status."""
    assert res.status in STATUSES, res.status
    assert isinstance(res.message, str) and res.message
    if res.status not in ('ok', 'boundary'):
        assert res.gait is None
        with pytest.raises(GaitProblemError) as exc:
            res.raise_for_status()
        assert exc.value.status == res.status and exc.value.result is res
        return res.status
    g = res.gait
    assert g is not None and g.omega > 0 and np.isfinite(g.omega)
    lo, hi = res.frequency_range
    assert lo * (1 - 1e-12) <= g.omega <= hi * (1 + 1e-12)
    cost, v, th = direct_cost(model, _pi(objective, model), g.omega, g.u_hat, speed)
    # (4.10): the imposed motion swims at the target speed.
    assert v == pytest.approx(speed, rel=RTOL)
    assert g.speed == pytest.approx(speed, rel=RTOL)
    assert g.speed_target == speed
    # Lemma 6: the reported cost is the cost of the reported phasors.
    assert cost == pytest.approx(g.cost, rel=RTOL)
    np.testing.assert_allclose(th, g.theta_hat, rtol=1e-6,
                               atol=1e-9 * np.abs(g.theta_hat).max())
    if max_amplitude is not None:
        assert _amplitude(model, th, measure) <= max_amplitude * (1 + 1e-9)
    if res.status == 'boundary':
        assert res.boundary in ('lower', 'upper') and res.trend
    return res.status


@st.composite
def frequency_specs(draw):
    kind = draw(st.sampled_from(['auto', 'fixed', 'range']), label='frequency kind')
    if kind == 'auto':
        return {}
    lo = draw(st.floats(1e-3, 1e3), label='omega')
    if kind == 'fixed':
        return {'frequency': lo}
    return {'frequency_range': (lo, lo * draw(st.floats(1.01, 1e3), label='span'))}


speeds = st.floats(1e-3, 10.0).flatmap(lambda s: st.sampled_from([s, -s]))


@settings(max_examples=150, **SETTINGS)
@given(model=base_models(), objective=st.sampled_from(OBJECTIVES), speed=speeds,
       freq=frequency_specs())
def test_solver_on_random_models_gives_a_valid_gait_or_a_documented_status(
        model, objective, speed, freq):
    res = solve_optimal_gait(model, objective, speed, **freq)
    status = check_result(model, objective, speed, res)
    event(f'status {status}')
    # These models are well conditioned: a numerical failure would be a solver bug.
    assert status != 'failed', res.message
    if 'frequency' in freq and status == 'ok':
        assert res.gait.omega == freq['frequency']


@settings(max_examples=50, **SETTINGS)
@given(model=base_models(min_n=1), objective=st.sampled_from(OBJECTIVES), speed=speeds,
       freq=frequency_specs(), data=st.data())
def test_no_skew_part_is_always_infeasible(model, objective, speed, freq, data):
    """Symmetric Lambda_1 (skew = 0 in (3.5)): S = 0, Y <= 0, no gait reaches any speed."""
    lam = np.array(model.Lambda)
    lam[0] = 0.5 * (lam[0] + lam[0].T)
    flat = model.replace(Lambda=lam)
    bound = data.draw(st.none() | st.floats(1e-3, 10.0), label='max_amplitude')
    res = solve_optimal_gait(flat, objective, speed, max_amplitude=bound, **freq)
    assert check_result(flat, objective, speed, res) == 'infeasible'
    assert 'infeasible' in res.message


def _pencil_y(model, speed, omega):
    """Y(omega) of (3.5) from first principles, for the inertia checks below."""
    Z = speed * model.Lambda[0] + model.K + 1j * omega * model.D - omega ** 2 * model.J
    P = np.linalg.solve(Z, model.B.astype(complex))
    H = 1j * omega * model.skew - speed * model.Qd
    Y = P.conj().T @ H @ P / (2 * model.a1 * speed)
    return 0.5 * (Y + Y.conj().T)


def _reward(weight):
    return PolynomialObjective('reward', lambda m: {0: -weight * np.eye(m.n + m.n_actuators)})


@settings(max_examples=50, **SETTINGS)
@given(model=base_models(full=True), speed=speeds, freq=frequency_specs(),
       weight=st.floats(1e-3, 1e3))
def test_negative_definite_objective_is_unbounded(model, speed, freq, weight):
    """
    Pi = -w I with l = n: no lambda makes X - lambda Y >= 0 (Lemma 2) wherever feasible.

    With l = n, P is invertible and Y (3.5) has the inertia of
    j omega S / nu - Q_1, whose trace is -tr(Q_1) < 0 (j omega S is Hermitian and
    traceless): Y always has a negative eigenvalue, so at any feasible frequency (a
    positive eigenvalue) z* Y z = 1 admits unbounded z and the cost has no lower bound.
    """
    reward = _reward(weight)
    res = solve_optimal_gait(model, reward, speed, **freq)
    status = check_result(model, reward, speed, res)
    event(f'status {status}')
    # Infeasible only when Y has no positive eigenvalue on the whole imposed frequency
    # (range); the automatic range always reaches frequencies where it has one.
    assert status == 'unbounded' or (status == 'infeasible' and freq)
    if status == 'unbounded':
        assert 'unbounded' in res.message
    if 'frequency' in freq:
        eig = np.linalg.eigvalsh(_pencil_y(model, speed, freq['frequency']))
        assert (status == 'unbounded') == (eig[-1] > 0)


@settings(max_examples=60, **SETTINGS)
@given(model=base_models() | base_models(full=True) | single_actuator_models(), speed=speeds,
       omega=st.floats(1e-2, 1e2), weight=st.floats(1e-3, 1e3))
def test_negative_definite_objective_at_one_frequency_follows_the_inertia_of_y(
        model, speed, omega, weight):
    """
    At one frequency, min{z* X z : z* Y z = 1} with X < 0 is decided by Y alone.

    Y indefinite: unbounded; Y <= 0: infeasible; Y > 0 (e.g. a single actuator, Y a
    positive scalar): the bounded minimum, the smallest eigenvalue of the pencil.
    """
    eig = np.linalg.eigvalsh(_pencil_y(model, speed, omega))
    scale = np.abs(eig).max()
    assume(scale > 0 and np.abs(eig).min() > 1e-9 * scale)     # inertia well defined
    reward = _reward(weight)
    res = solve_optimal_gait(model, reward, speed, frequency=omega)
    status = check_result(model, reward, speed, res)
    expected = ('infeasible' if eig[-1] < 0 else 'ok' if eig[0] > 0 else 'unbounded')
    event(f'status {status}')
    assert status == expected, res.message


@settings(max_examples=40, **SETTINGS)
@given(model=base_models(), objective=st.sampled_from(['power', 'torque', 'torque_rate']),
       speed=speeds, factor=st.floats(3.0, 30.0), side=st.sampled_from(['above', 'below']),
       width=st.floats(1.001, 1.2))
def test_narrow_range_away_from_the_optimum(model, objective, speed, factor, side, width):
    """A narrow range off the global optimum: a boundary gait, never better than global."""
    best = solve_optimal_gait(model, objective, speed)
    check_result(model, objective, speed, best)
    if best.status != 'ok':
        event(f'global {best.status}')
        return
    w = best.gait.omega
    lo = w * factor if side == 'above' else w / factor / width
    res = solve_optimal_gait(model, objective, speed, frequency_range=(lo, lo * width))
    status = check_result(model, objective, speed, res)
    if status == 'infeasible':
        event('narrow range infeasible')
        # at low frequencies -nu Q_1 dominates S(omega): Y has no positive eigenvalue
        for w in res.omega_grid:
            assert np.linalg.eigvalsh(_pencil_y(model, speed, w))[-1] <= 1e-12
        return
    assert status in ('ok', 'boundary')
    # Restricting the frequency can never beat the global optimum (Theorem 1).
    assert res.gait.cost >= best.gait.cost - 1e-9 * abs(best.gait.cost)
    expected = 'lower' if side == 'above' else 'upper'
    event(f'{status}, {"expected side" if res.boundary == expected else res.boundary}')


def _amplitude(model, theta_hat, measure):
    return {'shape_norm': np.linalg.norm(theta_hat), 'shape_max': np.abs(theta_hat).max(),
            'actuator_max': np.abs(model.B.T @ theta_hat).max()}[measure]


@settings(max_examples=25, **SETTINGS)
@given(model=base_models(p=1), objective=st.sampled_from(['power', 'torque']),
       speed=speeds, fraction=st.floats(0.05, 0.95),
       measure=st.sampled_from(['shape_norm', 'shape_max', 'actuator_max']))
def test_amplitude_bound_is_met_or_reported(model, objective, speed, fraction, measure):
    """
    A bound between the smallest feasible amplitude and the free optimum's is met (3.2).

    At the optimal frequency the perturbation gait (beta = 0) has the smallest shape
    norm that reaches the speed; any bound below it is infeasible, any bound between
    its amplitude and the free optimum's is met by some beta in (0, 1).
    """
    best = solve_optimal_gait(model, objective, speed)
    assume(best.status in ('ok', 'boundary'))
    omega = best.gait.omega
    free = solve_optimal_gait(model, objective, speed, frequency=omega)
    floor = solve_optimal_gait(model, 'perturbation', speed, frequency=omega)
    assert free.status == floor.status == 'ok'
    amp = _amplitude(model, free.gait.theta_hat, measure)
    low = _amplitude(model, floor.gait.theta_hat, measure)
    assume(amp > low * (1 + 1e-6))
    bound = low + fraction * (amp - low)
    res = solve_optimal_gait(model, objective, speed, frequency=omega, max_amplitude=bound,
                             amplitude_measure=measure)
    assert check_result(model, objective, speed, res, bound, measure) == 'ok', res.message
    assert 0.0 <= res.beta < 1.0
    assert res.gait.cost >= free.gait.cost - 1e-9 * abs(free.gait.cost)
    if measure == 'shape_norm':
        tight = solve_optimal_gait(model, objective, speed, frequency=omega,
                                   max_amplitude=low * (1 - 1e-3))
        assert check_result(model, objective, speed, tight) == 'infeasible'
        assert 'amplitude bound' in tight.message


# -- inputs at the validators' edge that the solver must handle ----------------------------
def test_complex_matrix_is_rejected():
    fields = _fields(random_model(n=2, seed=3))
    fields['K'] = np.array(fields['K']) * (1 + 1e-3j)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', np.exceptions.ComplexWarning)
        with pytest.raises(InvalidModelError, match='K must be a real numeric array'):
            BilinearRectifier(**fields)


@pytest.mark.parametrize('bound', ['tight', [0.1, 0.2]])
def test_non_numeric_max_amplitude_is_a_named_error(bound):
    with pytest.raises(InvalidArgumentError, match='max_amplitude'):
        solve_optimal_gait(random_model(n=3, seed=1), 'power', 0.3, max_amplitude=bound)


def test_unknown_name_in_an_objective_sum_is_reported_as_unknown():
    with pytest.raises(InvalidArgumentError, match='unknown objective'):
        make_objective('power+nope')


def test_infinite_objective_coefficient_is_a_named_error():
    model = random_model(n=3, seed=1)
    obj = PolynomialObjective('inf', lambda m: {0: np.diag(
        np.r_[np.full(m.n, np.inf), np.zeros(m.n_actuators)])})
    with pytest.raises(InvalidArgumentError, match='finite'):
        solve_optimal_gait(model, obj, 0.3, frequency=1.0)


def test_reward_with_one_actuator_is_unbounded_over_frequency():
    model = random_model(n=2, ell=1, seed=13)
    res = solve_optimal_gait(model, _reward(1.0), 0.3)
    assert res.status == 'unbounded', res.message
    # Y changes sign at the frequency the message names, where the cost has no lower bound.
    w = float(re.search(r'toward ([0-9.e+-]+) rad/s', res.message).group(1))
    ys = [np.linalg.eigvalsh(_pencil_y(model, 0.3, w * f))[-1] for f in (0.999, 1.001)]
    assert min(ys) < 0 < max(ys)


@pytest.mark.parametrize('kwargs', [
    {'speed': 1e150}, {'speed': -1e-300},
    {'speed': 0.3, 'frequency_range': (1e-200, 1e200)}, {'speed': 0.3, 'frequency': 1e200},
    {'speed': 0.3, 'tiny': 1e-308}],
    ids=['speed 1e150', 'speed -1e-300', 'range 1e-200..1e200', 'frequency 1e200',
         'auto range of a valid model with Lambda = 1e-308 and K = 0'])
def test_overflowing_scales_give_a_status_or_a_named_error(kwargs):
    kwargs = dict(kwargs)
    tiny = kwargs.pop('tiny', None)
    if tiny is None:
        model = random_model(n=3, seed=1)
    else:
        # found by hypothesis: auto_frequency_range spans 1e-2 |nu Lambda_1| / |D| to ...,
        # and log10(hi / lo) overflows in the grid size
        model = random_model(n=1, seed=0, stiffness=False).replace(Lambda=[[[tiny]]])
    try:
        res = solve_optimal_gait(model, 'power', **kwargs)
    except RectifierValueError:
        return
    assert res.status in STATUSES and res.message
