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

"""The optimal gait solver against closed forms, brute force and local optimizers."""

import os
import sys

from core_models import direct_cost, random_model
import numpy as np
import pytest
from rectifier_ros.core import pencil
from rectifier_ros.core.errors import (BoundaryOptimumError, InfeasibleError,
                                       InvalidArgumentError, UnboundedError)
from rectifier_ros.core.model import BilinearRectifier
from rectifier_ros.core.objectives import make_objective, PolynomialObjective
from rectifier_ros.core.solver import cost_curve, solve_optimal_gait, steady_speed
from rectifier_ros.models.smr import closed_form, smr_model
from scipy import optimize

SMR_CASES = [
    # mass, friction c, loss d, bearing a, speed
    (0.1, 1.0, 0.5, 0.2, 1.0),
    (0.1, 1.0, 0.5, 0.2, -1.0),
    (0.01, 2.0, 0.1, 0.05, 3.0),
    (1.0, 0.3, 2.0, 1.5, -0.2),
    (0.5, 5.0, 0.01, 0.4, 10.0),
    (0.02, 0.7, 4.0, 0.01, -7.5),
]


@pytest.mark.parametrize('objective', ['power', 'shape_rate'])
@pytest.mark.parametrize('case', SMR_CASES)
def test_smr_matches_closed_form(objective, case):
    """
    Lemma 4 re-derived (cycle-average convention of (3.1)); rel. error <= 1e-6.

    Table 3.2 prints the costs as rho_hat^* X rho_hat, i.e. twice the cycle
    average, and the power amplitude as sqrt(a_c) sqrt(1 + 1/d_c) where the
    proof gives sqrt(a_c) (1 + 1/d_c)^(1/4); closed_form() follows the proof.
    1e-6 is far above the solver's refinement (1e-10 on omega) and far below
    any modelling difference.
    """
    mass, c, d, a, speed = case
    model = smr_model(mass, c, d, a, disk_inertia=1.0)
    res = solve_optimal_gait(model, objective, speed)
    assert res.status == 'ok', res.message
    ref = closed_form(objective, speed, c, d, a)
    g = res.gait
    assert g.omega == pytest.approx(ref['omega'], rel=1e-6)
    assert g.cost == pytest.approx(ref['cost'], rel=1e-6)
    assert ref['cost_table_3_2'] == pytest.approx(2 * g.cost, rel=1e-6)
    amp = np.abs(g.theta_hat)
    assert amp == pytest.approx([ref['alpha'], ref['alpha']], rel=1e-6)
    # Circular orbit, rho_1 leads rho_2 by 90 deg for positive speed (Lemma 4).
    lead = np.angle(g.theta_hat[0] / g.theta_hat[1])
    assert lead == pytest.approx(np.sign(speed) * np.pi / 2, abs=1e-6)
    assert g.speed == pytest.approx(speed, rel=1e-9)


def test_smr_printed_power_amplitude_is_a_misprint():
    """The printed alpha = sqrt(a_c) sqrt(1 + 1/d_c) misses the constraint; ours meets it."""
    c, d, a, speed = 1.0, 0.5, 0.2, 1.0
    ref = closed_form('power', speed, c, d, a)
    ac, dc = a / c, d / c
    printed = np.sqrt(ac) * np.sqrt(1 + 1 / dc)
    model = smr_model(0.1, c, d, a)
    rho = lambda alpha: alpha * np.array([1.0, -1j])  # noqa: E731
    assert steady_speed(model, rho(ref['alpha']), ref['omega']) == pytest.approx(speed)
    assert abs(steady_speed(model, rho(printed), ref['omega']) - speed) > 0.1


@pytest.mark.parametrize('seed', range(6))
@pytest.mark.parametrize('objective', ['power', 'torque', 'shape_rate', 'torque_rate'])
def test_bases_against_high_precision_reference(seed, objective):
    """
    Both parametrizations against Lemma 1 evaluated in 40 digits (mpmath).

    The shape basis must match to 1e-9 relative (double precision with the
    conditioning of these models); the printed Lemma-1 basis forms
    P = Z^-1 B explicitly and loses accuracy when X is ill-conditioned (seen
    here: cond(X) ~ 1e12 costs ~1e-7), so it is held to 1e-5.
    """
    from mp_reference import mp_lambda
    model = random_model(n=4, ell=3 if seed % 2 else 4, seed=seed)
    r1 = solve_optimal_gait(model, objective, 0.3, basis='shape')
    r2 = solve_optimal_gait(model, objective, 0.3, basis='input')
    assert r1.status == r2.status
    if r1.status != 'ok':
        return
    w = r1.gait.omega
    ref = mp_lambda(model, make_objective(objective).pi(model, [w])[0], 0.3, w)
    assert r1.gait.cost == pytest.approx(ref, rel=1e-9)
    c2, _ = cost_curve(model, objective, 0.3, [w], basis='input')
    assert c2[0] == pytest.approx(ref, rel=1e-5)
    assert r2.gait.cost == pytest.approx(ref, rel=1e-5)


def _pi_of(objective, model):
    obj = make_objective(objective)
    return lambda w: obj.pi(model, [w])[0]


@pytest.mark.parametrize('seed', range(4))
@pytest.mark.parametrize('objective', ['power', 'torque', 'shape_rate'])
def test_speed_constraint_and_cost_consistent(seed, objective):
    """The gait meets (4.10) at the requested speed and its cost is its phasors' cost."""
    model = random_model(n=5, ell=4, seed=10 + seed)
    for speed in (0.4, -0.4):
        res = solve_optimal_gait(model, objective, speed)
        assert res.status == 'ok', res.message
        g = res.gait
        cost, v, th = direct_cost(model, _pi_of(objective, model), g.omega, g.u_hat, speed)
        assert v == pytest.approx(speed, rel=1e-8)
        assert g.speed == pytest.approx(speed, rel=1e-8)
        assert cost == pytest.approx(g.cost, rel=1e-8)
        assert th == pytest.approx(g.theta_hat, rel=1e-7, abs=1e-12)


@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('objective', ['power', 'torque'])
def test_global_search_beats_dense_brute_force(seed, objective):
    """No frequency of a dense grid (4000 points) beats the refined optimum."""
    model = random_model(n=4, ell=4, seed=20 + seed)
    res = solve_optimal_gait(model, objective, 0.5)
    assert res.status == 'ok'
    lo, hi = res.frequency_range
    grid = np.geomspace(lo, hi, 4000)
    cost, _ = cost_curve(model, objective, 0.5, grid)
    finite = np.isfinite(cost)
    assert res.gait.cost <= cost[finite].min() * (1 + 1e-9) + 1e-15
    k = np.argmin(np.where(finite, cost, np.inf))
    assert res.gait.omega == pytest.approx(grid[k], rel=0.01)


def _random_rectifier(n, seed):
    """Return a benchmark random rectifier (bench/planner_cases.py): multimodal curves."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                    'bench'))
    try:
        from planner_cases import random_rectifier
    finally:
        sys.path.pop(0)
    return random_rectifier(n, seed)


@pytest.mark.parametrize('n, seed', [(18, 1), (36, 0)])
def test_global_search_finds_the_deepest_of_close_minima(n, seed):
    """
    Multimodal cost curves: the search must not stop in the wrong one of two close minima.

    These models have a lower minimum hidden inside one interval of the
    8-points-per-decade grid: two minima 0.06 decades apart (n = 36; the
    search without densification ended 1.2 % high), and a dip 0.04 decades
    wide between two grid points of nearly equal cost (n = 18; with half the
    curvature safety factor the densified search still ended 0.73 % high).  The
    reference is an independent scan of 3000 frequencies refined by bounded
    Brent; the search must match it to 1e-9 (the refinement's tolerance on a
    smooth minimum is far below that).
    """
    model = _random_rectifier(n, seed)
    res = solve_optimal_gait(model, 'power', 1.0)
    assert res.status == 'ok'
    grid = np.geomspace(*res.frequency_range, 3000)
    cost = np.concatenate([cost_curve(model, 'power', 1.0, grid[i:i + 250])[0]
                           for i in range(0, grid.size, 250)])
    cost = np.where(np.isfinite(cost), cost, np.inf)
    inner = (cost[1:-1] <= cost[:-2]) & (cost[1:-1] <= cost[2:]) & np.isfinite(cost[1:-1])
    minima = np.sort(cost[1:-1][inner])
    assert minima.size >= 2 and minima[1] < minima[0] * 1.02     # the case is hard
    k = int(np.argmin(cost))
    ref = optimize.minimize_scalar(
        lambda w: cost_curve(model, 'power', 1.0, [w])[0][0], method='bounded',
        bounds=(grid[k - 1], grid[k + 1]), options={'xatol': 1e-12 * grid[k]})
    best = min(float(ref.fun), float(cost[k]))
    assert res.gait.cost <= best * (1 + 1e-9)
    assert res.gait.omega == pytest.approx(float(ref.x), rel=1e-4)


def _local_optimum(model, pi, speed, x0, harmonics=1):
    """
    SLSQP over (log omega, Fourier coefficients of u) with the speed constraint.

    With h harmonics the cost and the averaged speed constraint add over k
    (Lemma 6 and the proof of Lemma 1).
    """
    ell = model.n_actuators
    lam = model.Lambda[0]

    def parts(x):
        w = np.exp(x[0])
        c = x[1:].reshape(harmonics, 2, ell)
        cost, num, den = 0.0, 0.0, 2 * model.a1
        for k in range(harmonics):
            u = c[k, 0] + 1j * c[k, 1]
            wk = (k + 1) * w
            Z = speed * lam + model.K + 1j * wk * model.D - wk ** 2 * model.J
            th = np.linalg.solve(Z, model.B @ u)
            xi = np.concatenate((th, u))
            cost += 0.5 * np.real(np.vdot(xi, pi(wk) @ xi))
            num += np.real(np.vdot(th, 1j * wk * 0.5 * (lam - lam.T) @ th))
            den += np.real(np.vdot(th, model.Qd @ th))
        return cost, num - speed * den

    res = optimize.minimize(lambda x: parts(x)[0], x0, method='SLSQP',
                            constraints=[{'type': 'eq', 'fun': lambda x: parts(x)[1]}],
                            options={'maxiter': 500, 'ftol': 1e-12})
    cost, gap = parts(res.x)
    return cost, abs(gap), res.success


@pytest.mark.parametrize('seed', range(4))
def test_multistart_local_optimizer_never_beats_solver(seed):
    """Global optimality: 8-start SLSQP over single-harmonic inputs never wins."""
    model = random_model(n=3, ell=3, seed=40 + seed)
    speed = 0.3
    res = solve_optimal_gait(model, 'torque', speed)
    assert res.status == 'ok'
    pi = _pi_of('torque', model)
    rng = np.random.default_rng(seed)
    converged = 0
    for _ in range(8):
        x0 = np.concatenate(([np.log(res.gait.omega) + rng.normal(scale=1.5)],
                             rng.normal(size=2 * model.n_actuators)))
        cost, gap, _ = _local_optimum(model, pi, speed, x0)
        if gap < 1e-6:
            converged += 1
            assert cost >= res.gait.cost * (1 - 1e-6)
    # How often the local search stalls above the optimum is reported by bench/.
    assert converged >= 1, 'no local run met the speed constraint'


@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('harmonics', [2, 3])
def test_lemma3_more_harmonics_never_beat_one(seed, harmonics):
    """Lemma 3: optimizing over 2-3 harmonics never beats the single sinusoid."""
    model = random_model(n=3, ell=3, seed=60 + seed)
    speed = -0.25
    res = solve_optimal_gait(model, 'power', speed)
    assert res.status == 'ok'
    pi = _pi_of('power', model)
    rng = np.random.default_rng(100 + seed)
    best = np.inf
    for _ in range(6 if harmonics == 2 else 3):
        x0 = np.concatenate(([np.log(res.gait.omega) + rng.normal(scale=0.7)],
                             rng.normal(size=2 * model.n_actuators * harmonics)))
        cost, gap, _ = _local_optimum(model, pi, speed, x0, harmonics)
        if gap < 1e-6:
            best = min(best, cost)
            assert cost >= res.gait.cost * (1 - 1e-6) - 1e-12
    assert np.isfinite(best), 'the multi-harmonic search never met the constraint'


def test_fixed_frequency_is_the_curve_value():
    model = random_model(n=4, seed=3)
    res = solve_optimal_gait(model, 'torque', 0.5, frequency=2.0)
    assert res.status == 'ok'
    assert res.gait.omega == 2.0
    cost, _ = cost_curve(model, 'torque', 0.5, [2.0])
    assert res.gait.cost == pytest.approx(cost[0], rel=1e-12)
    assert res.n_evaluations == 1


def test_infeasible_without_anisotropy():
    """Symmetric Lambda_1 (no skew part): no thrust, Y has no positive eigenvalue."""
    model = random_model(n=4, seed=5, skew=0.0)
    res = solve_optimal_gait(model, 'power', 0.2)
    assert res.status == 'infeasible'
    assert 'no positive eigenvalue' in res.message
    assert res.gait is None
    with pytest.raises(InfeasibleError):
        res.raise_for_status()


def test_unbounded_objective_is_reported():
    model = random_model(n=3, seed=6)
    reward = PolynomialObjective(
        'negative_amplitude',
        lambda m: {0: np.diag(np.r_[-np.ones(m.n), np.zeros(m.n_actuators)])})
    res = solve_optimal_gait(model, reward, 0.2, frequency=1.0)
    assert res.status == 'unbounded'
    with pytest.raises(UnboundedError):
        res.raise_for_status()


def test_boundary_optimum_is_reported_with_trend():
    model = smr_model(0.1, 1.0, 0.5, 0.2)
    res = solve_optimal_gait(model, 'power', 1.0, frequency_range=(3.0, 10.0))
    assert res.status == 'boundary'
    assert res.boundary == 'lower'
    assert 'decreasing toward lower' in res.trend
    assert res.gait.omega == pytest.approx(3.0)
    with pytest.raises(BoundaryOptimumError) as exc:
        res.raise_for_status()
    assert exc.value.result is res


def test_amplitude_bound_through_beta():
    model = smr_model(0.1, 1.0, 0.5, 0.2)
    free = solve_optimal_gait(model, 'power', 1.0)
    bound = 0.5 * free.gait.shape_amplitude
    res = solve_optimal_gait(model, 'power', 1.0, max_amplitude=bound)
    assert res.status == 'ok'
    assert 0 < res.beta < 1
    assert res.gait.shape_amplitude <= bound * (1 + 1e-9)
    assert res.gait.shape_amplitude == pytest.approx(bound, rel=1e-6)
    assert res.gait.speed == pytest.approx(1.0, rel=1e-9)
    # The objective's own cost rises when the amplitude is bounded.
    assert res.gait.cost > free.gait.cost
    loose = solve_optimal_gait(model, 'power', 1.0, max_amplitude=10 * bound)
    assert loose.beta == 1.0


def test_amplitude_bound_too_tight_is_infeasible():
    """At a fixed frequency the amplitude needed for the speed has a floor (alpha(omega))."""
    model = smr_model(0.1, 1.0, 0.5, 0.2)
    res = solve_optimal_gait(model, 'power', 1.0, frequency=2.0, max_amplitude=1e-4)
    assert res.status == 'infeasible'
    assert 'amplitude bound' in res.message


@pytest.mark.parametrize('bad, match', [
    ({'speed': 0.0}, 'speed must be nonzero'),
    ({'speed': float('nan')}, 'finite'),
    ({'frequency_range': (5.0, 1.0)}, 'empty or reversed'),
    ({'frequency_range': (1.0, 1.0)}, 'empty or reversed'),
    ({'frequency_range': (-1.0, 1.0)}, 'positive'),
    ({'frequency': -2.0}, 'positive'),
    ({'objective': 'nope'}, 'unknown objective'),
    ({'objective': {'power': -1.0}}, '>= 0'),
    ({'max_amplitude': -1.0}, 'positive'),
    ({'amplitude_measure': 'loudness'}, 'amplitude_measure'),
])
def test_invalid_arguments_are_named(bad, match):
    model = smr_model()
    kwargs = {'objective': 'power', 'speed': 1.0}
    kwargs.update(bad)
    with pytest.raises(InvalidArgumentError, match=match):
        solve_optimal_gait(model, **kwargs)


def test_pencil_indefinite_x_not_largest_real_eigenvalue():
    """The largest real generalized eigenvalue can lie outside L = {X - lam Y >= 0}."""
    X = np.diag([1.0, -1.0, 2.0])
    Y = np.diag([1.0, -2.0, 0.5])
    # Real eigenvalues of (X, Y): 1, 0.5, 4; X - lam Y >= 0 iff 0.5 <= lam <= 1.
    sol = pencil.max_lambda(X, Y)
    assert sol.status[0] == pencil.OK
    assert sol.lam[0] == pytest.approx(1.0, rel=1e-12)
    z = sol.z[0]
    assert np.real(np.vdot(z, Y @ z)) == pytest.approx(1.0)
    assert np.real(np.vdot(z, X @ z)) == pytest.approx(1.0)


def test_pencil_matches_brute_force_on_random_hermitian_pairs():
    rng = np.random.default_rng(7)
    for _ in range(30):
        m = 4
        a = rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m))
        b = rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m))
        X = a @ a.conj().T - 0.3 * np.eye(m)     # often indefinite
        Y = b + b.conj().T
        sol = pencil.max_lambda(X, Y)
        lams = np.linspace(-50, 50, 200001)
        f = np.array([np.linalg.eigvalsh(X - lam * Y)[0] for lam in lams[::100]])
        feasible = lams[::100][f >= 0]
        if sol.status[0] == pencil.OK:
            # Brute force on a 0.05 grid brackets the exact lambda_o.
            assert feasible.size and feasible.max() <= sol.lam[0] + 1e-9
            assert sol.lam[0] - feasible.max() < 0.051
            assert np.linalg.eigvalsh(X - sol.lam[0] * Y)[0] > -1e-9
        elif sol.status[0] == pencil.UNBOUNDED:
            assert feasible.size == 0


def _pencil_reference(X, Y):
    """L = [lo, hi] from the real generalized eigenvalues that keep X - lam Y PSD (or None)."""
    from scipy import linalg
    lam = linalg.eigvals(X, Y)
    lam = np.sort(lam[np.isfinite(lam) & (np.abs(lam.imag) < 1e-8)].real)
    tol = 1e-9 * np.linalg.norm(X)
    inside = [v for v in lam if np.linalg.eigvalsh(X - v * Y)[0] >= -tol]
    return (inside[0], inside[-1]) if inside else None


@pytest.mark.parametrize('m', [6, 40])
def test_pencil_paths_agree_with_the_generalized_eigenvalues(m):
    """
    Newton, the Cholesky path and its cost-only variant give the same lambda_o.

    m = 40 runs the per-pencil LAPACK paths (potrf + hegst, MRRR subsets),
    m = 6 the batched ones.  The reference is the straightforward one: the
    real generalized eigenvalues that keep X - lam Y semidefinite (1e-9).
    """
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(12):
        a = rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m))
        b = rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m))
        Y = (b + b.conj().T) / np.sqrt(m) + 0.5 * np.eye(m)
        # -1 is inside L; X is indefinite, so shift 0 fails and Newton runs.
        X = a @ a.conj().T / m + 0.05 * np.eye(m) - Y
        ref = _pencil_reference(X, Y)
        if ref is None or ref[0] == ref[1]:
            continue
        lo, hi = ref
        newton = pencil.max_lambda(X, Y)
        chol = pencil.max_lambda(X, Y, shift=hi - 0.25 * (hi - lo))
        grid = pencil.max_lambda(X, Y, shift=hi - 0.25 * (hi - lo), vectors=False, polish=False)
        for sol in (newton, chol, grid):
            assert sol.status[0] == pencil.OK
            assert sol.lam[0] == pytest.approx(hi, rel=1e-8, abs=1e-10)
        for sol in (newton, chol):
            z = sol.z[0]
            assert np.real(np.vdot(z, Y @ z)) == pytest.approx(1.0, rel=1e-9)
            assert np.real(np.vdot(z, X @ z)) == pytest.approx(hi, rel=1e-7, abs=1e-10)
        assert grid.lower[0] == pytest.approx(lo, rel=1e-7, abs=1e-10)
        checked += 1
    assert checked >= 6


def test_pencil_repeated_eigenvalue_on_the_large_path():
    """A doubly repeated lambda_o at m = 40: the eigenvector maximizing z* Y z is returned."""
    m = 40
    X = np.eye(m)
    Y = np.diag(np.r_[1.0, 1.0, -np.linspace(0.5, 2.0, m - 2)])
    rng = np.random.default_rng(3)
    U, _ = np.linalg.qr(rng.normal(size=(m, m)) + 1j * rng.normal(size=(m, m)))
    X, Y = U @ X @ U.conj().T, U @ Y @ U.conj().T
    for sol in (pencil.max_lambda(X, Y), pencil.max_lambda(X, Y, shift=0.5)):
        assert sol.status[0] == pencil.OK
        assert sol.lam[0] == pytest.approx(1.0, rel=1e-10)
        z = sol.z[0]
        assert np.real(np.vdot(z, Y @ z)) == pytest.approx(1.0, rel=1e-9)


def test_pencil_repeated_eigenvalue_and_semidefinite_x():
    # Repeated lambda_o = 1: eigenspace of X - Y is 2-D, one vector has z^* Y z < 0.
    X = np.eye(3)
    Y = np.diag([1.0, 1.0, -1.0])
    sol = pencil.max_lambda(X, Y)
    assert sol.lam[0] == pytest.approx(1.0)
    z = sol.z[0]
    assert np.real(np.vdot(z, Y @ z)) == pytest.approx(1.0)
    # Singular X with Y positive on its null space: the minimum is 0.
    X = np.diag([0.0, 1.0])
    Y = np.diag([1.0, -1.0])
    sol = pencil.max_lambda(X, Y)
    assert sol.status[0] == pencil.OK
    assert abs(sol.lam[0]) < 1e-12
    # No positive eigenvalue of Y: infeasible.
    sol = pencil.max_lambda(np.eye(2), -np.eye(2))
    assert sol.status[0] == pencil.INFEASIBLE


def test_model_validation_names_the_field():
    good = smr_model()
    fields = {k: getattr(good, k) for k in good.__dataclass_fields__}
    from rectifier_ros.core.errors import InvalidModelError
    cases = [
        ('J', np.array([[1.0, 2.0], [0.0, 1.0]]), 'J must be symmetric'),
        ('D', np.full((2, 2), np.nan), 'D must be finite'),
        ('K', np.zeros((3, 3)), 'K has shape'),
        ('m', -1.0, 'm must be > 0'),
        ('B', np.zeros((2, 2)), 'full column rank'),
        ('Q0', [[0.0]], 'a_1 must be positive'),
        ('Lambda', np.zeros((1, 3, 3)), 'Lambda has shape'),
        ('J', -np.eye(2), 'positive semidefinite'),
    ]
    for field, value, match in cases:
        kw = fields.copy()
        kw[field] = value
        with pytest.raises(InvalidModelError, match=match):
            BilinearRectifier(**kw)


def test_shape_is_the_shape_derivative_as_section_3_2_2_names_it():
    """'shape' (16.0 rad/s for the leech in the reference) is the shape derivative."""
    model = random_model(n=4, ell=3, seed=2)
    w = [0.7, 3.0]
    assert np.array_equal(make_objective('shape').pi(model, w),
                          make_objective('shape_rate').pi(model, w))
    magnitude = make_objective('shape_magnitude').pi(model, w)
    assert np.allclose(magnitude[0], magnitude[1])   # no omega dependence


@pytest.mark.parametrize('seed', range(3))
def test_one_reflector_complement_matches_the_qr_factorization(seed):
    """The closed-form single reflector (larfg) gives LAPACK's basis and sandwiches."""
    from rectifier_ros.core.reflectors import Complement
    rng = np.random.default_rng(seed)
    K, n = 5, 7
    C = rng.standard_normal((K, n, 1)) + 1j * rng.standard_normal((K, n, 1))
    C[0] *= 1e-200                               # scaled columns: the same reflector
    C[1, 0, 0] = -abs(C[1, 0, 0])                # both signs of the leading entry
    comp = Complement(C)
    Q = np.linalg.qr(C, mode='complete')[0]     # LAPACK's reflectors, explicitly
    V = comp.basis()
    np.testing.assert_allclose(V, Q[:, :, 1:], atol=1e-14)
    np.testing.assert_allclose(np.conj(np.swapaxes(V, 1, 2)) @ C, 0, atol=1e-14 * abs(C).max())
    A = rng.standard_normal((3, K, n, n)) + 1j * rng.standard_normal((3, K, n, n))
    VH = np.conj(np.swapaxes(V, 1, 2))
    np.testing.assert_allclose(comp.sandwich(A), VH @ A @ V, atol=1e-13)
    np.testing.assert_allclose(comp.sandwich(A[0]), VH @ A[0] @ V, atol=1e-13)


@pytest.mark.parametrize('objective', ['power', 'shape_rate', 'perturbation',
                                       {'power': 1.0, 'shape': 0.3}])
def test_shape_coefficients_are_the_quadratic_form(objective):
    """The objective's polynomial X over all shapes equals quadratic() at every omega."""
    model = random_model(n=5, ell=3, seed=4)
    obj = make_objective(objective)
    rng = np.random.default_rng(1)
    tu = [rng.standard_normal((3, 5)) + 1j * rng.standard_normal((3, 5)) for _ in range(3)]
    coefficients = obj.shape_coefficients(model, tu)
    omega = np.array([0.3, 1.0, 7.5])
    Tu = sum(omega[:, None, None] ** i * T for i, T in enumerate(tu))
    expected = obj.quadratic(model, omega, None, Tu)
    got = sum(omega[:, None, None] ** p * C for p, C in coefficients.items())
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * abs(expected).max())


def test_shape_coefficients_leave_input_weights_to_the_quadratic_form():
    """Objectives that weigh the input (T_u^* M_uu T_u) have no polynomial form here."""
    model = random_model(n=5, ell=3, seed=4)
    tu = [np.ones((3, 5), complex)] * 3
    for objective in ('torque', 'torque_rate', {'power': 1.0, 'torque': 0.1}):
        assert make_objective(objective).shape_coefficients(model, tu) is None
