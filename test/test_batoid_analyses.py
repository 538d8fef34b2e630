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

"""Batoid analyses of section 4.2: reductions, modes, basic, observed and optimal gaits."""

import json

import numpy as np
import pytest

from rectifier_ros.core import simulate as sim
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.core.solver import solve_optimal_gait
from rectifier_ros.models.batoid import analyses as an
from rectifier_ros.models.registry import build_model

RADIAL = {'species': 'atlantic', 'grid': 'radial'}


@pytest.fixture(scope='module')
def bundles():
    """Atlantic radial grid: full model and both reductions (n = 167, 83, 83)."""
    return {red: build_model('batoid', {**RADIAL, 'reduction': red})
            for red in ('full', 'symmetric', 'antisymmetric')}


@pytest.fixture(scope='module')
def atlantic_sym():
    """Atlantic rectangular grid, symmetric reduction (n = 100)."""
    return build_model('batoid', {'species': 'atlantic', 'reduction': 'symmetric'})


# -- full model = better of the two reductions (section 3.1.2) ------------------------------------
@pytest.mark.parametrize('objective', an.OBJECTIVES)
def test_full_optimum_is_the_better_reduction_at_the_observed_frequency(bundles, objective):
    w, v = 15.7, 0.4
    res = {k: solve_optimal_gait(b.bilinear, objective, v, frequency=w)
           for k, b in bundles.items()}
    assert all(r.status == 'ok' for r in res.values())
    best = min(('symmetric', 'antisymmetric'), key=lambda k: res[k].gait.cost)
    # same problem restricted to invariant subspaces: equal up to eigen-solver round-off
    assert res['full'].gait.cost == pytest.approx(res[best].gait.cost, rel=1e-7)
    kind, _ = an.symmetry(bundles['full'], res['full'].gait.theta_hat)
    assert kind == best
    # the reduced gait, expanded, is the full one up to a phase
    full = an.expand(bundles['full'], res['full'].gait.theta_hat)
    red = an.expand(bundles[best], res[best].gait.theta_hat)
    phase = np.vdot(red, full) / abs(np.vdot(red, full))
    np.testing.assert_allclose(full, phase * red, atol=1e-6 * np.abs(full).max())


def test_full_optimum_is_the_better_reduction_over_frequency():
    small = {'grid': 'simple', 'simple_rows': 3, 'simple_columns': 6}
    res = {red: solve_optimal_gait(build_model('batoid', {**small, 'reduction': red}).bilinear,
                                   'power', 0.06, frequency_range=(0.5, 100.0))
           for red in ('full', 'symmetric', 'antisymmetric')}
    best = min(res['symmetric'].gait.cost, res['antisymmetric'].gait.cost)
    assert res['full'].status == 'ok'
    assert res['full'].gait.cost == pytest.approx(best, rel=1e-6)


# -- natural modes (appendix 6.4) -----------------------------------------------------------------
def test_modes_of_the_full_model_are_those_of_both_reductions(bundles):
    listing, nm = an.modes(bundles['full'], 10)
    assert nm.rigid == 3                      # yaw, roll, pitch of the free body
    freqs = np.array([m['frequency'] for m in listing])
    assert freqs.size == 10 and np.all(freqs > 0) and np.all(np.diff(freqs) >= 0)
    sym = an.modes(bundles['symmetric'], 10)[1].frequencies
    anti = an.modes(bundles['antisymmetric'], 10)[1].frequencies
    np.testing.assert_allclose(freqs, np.sort(np.concatenate((sym, anti)))[:10], rtol=1e-8)
    assert listing[0]['symmetry'] == 'symmetric'      # the first mode flaps both wings
    assert {m['symmetry'] for m in listing} == {'symmetric', 'antisymmetric'}


# -- basic gaits (section 4.2.2) ------------------------------------------------------------------
def test_high_aspect_wing_flaps_low_aspect_wing_undulates():
    simple = {'grid': 'simple', 'twist_weight': 0.0}
    _, _, high = an.basic({**simple, 'aspect': 'high'}, 10.0)
    _, _, low = an.basic({**simple, 'aspect': 'low'}, 10.0)
    assert high['speed_direction'] == low['speed_direction'] == 1.0   # swims toward +y
    assert 0 < high['phase_lag'] < 0.6 * low['phase_lag']             # 1.9 vs 4.2 rad


def test_basic_gait_phase_lag_decreases_from_atlantic_to_cownose():
    lags = [an.basic({'species': s}, 10.0)[2]['phase_lag']
            for s in ('atlantic', 'butterfly', 'cownose')]
    assert lags[0] > lags[1] > lags[2] > 0


def test_basic_gait_is_degenerate_with_the_body_fixed():
    """Footnote 1 of 4.2.2: wings are independent, symmetric = antisymmetric thrust ratio."""
    ratios = []
    for red in ('symmetric', 'antisymmetric'):
        b = build_model('batoid', {**RADIAL, 'body_dof': 'surge', 'reduction': red})
        from rectifier_ros.core.analysis import basic_gait
        ratios.append(basic_gait(b.bilinear, 10.0, weight='curvature').thrust_ratio)
    assert ratios[0] == pytest.approx(ratios[1], rel=1e-10)


# -- observed and perturbed gait (section 4.2.1) --------------------------------------------------
def test_observed_gait_speed_and_minimum_perturbation(atlantic_sym):
    r = an.observed_analysis(atlantic_sym)
    obs, pert = r['observed'], r['perturbed']
    assert obs['tip_amplitude'] == pytest.approx(0.03, rel=1e-12)
    assert obs['phase_lag'] == pytest.approx(8.0, rel=1e-9)
    # the reference finds about half of 0.4 m/s; this model gives 0.35 m/s: below target
    assert 0.1 < obs['speed'] < 0.4
    assert pert['speed'] == pytest.approx(0.4, rel=1e-9)
    assert pert['symmetry'] == 'symmetric'
    # small change of the gait: tip 3 -> 3.3 cm here (3.5 cm in the reference)
    assert 0.03 < pert['tip_amplitude'] < 0.04
    assert pert['distance'] < 0.5 * pert['observed_norm']


def test_steady_speed_formula_agrees_with_simulation(atlantic_sym):
    """
    Check (4.10) against the bilinear dynamics with the observed shape imposed.

    RK4 with 100 steps per period; the averaging of (3.3) neglects the speed ripple: 1 %.
    """
    m = atlantic_sym.bilinear
    r = an.observed_analysis(atlantic_sym)
    w, v = r['frequency'], r['observed']['speed']
    gait = Gait(omega=w, u_hat=np.zeros(m.n_actuators), theta_hat=r['theta_observed'],
                eta=m.eta, B=m.B)
    plant = BilinearPlant(m)
    run = sim.simulate(plant, gait, periods=8, mode='shape', dt=gait.period / 100,
                       x0=plant.initial_state(v=[v, 0.0]), transient_periods=2)
    avg = run.average_velocity()
    assert avg[0] == pytest.approx(v, rel=1e-2)
    assert abs(avg[1]) < 1e-6 * v        # symmetric gait: no net heave


# -- optimal gaits (section 4.2.3) ----------------------------------------------------------------
def test_minimum_curvature_reports_the_boundary():
    """Curvature falls toward zero as omega grows: no interior optimum."""
    b = build_model('batoid', {**RADIAL, 'reduction': 'symmetric'})
    res, met = an.optimal(b, 'curvature', frequency_range=(1.0, 100.0))
    assert res.status == 'boundary' and res.boundary == 'upper'
    finite = np.isfinite(res.cost_grid)
    assert np.all(np.diff(res.cost_grid[finite]) < 0)
    assert res.cost_grid[finite][-1] < 1e-2 * res.cost_grid[finite][0]
    assert met['frequency'] == pytest.approx(100.0, rel=1e-6)


def test_curvature_optimum_is_independent_of_stiffness():
    """
    Section 4.1.3: with curvature as the objective the stiffness drops out exactly.

    Full actuation, and the passive body rows of Z carry no stiffness.
    """
    gaits = []
    for k in (9.2e-8, 9.2e-7, 9.2e-6):
        b = build_model('batoid', {**RADIAL, 'reduction': 'symmetric',
                                   'stiffness_coefficient': k})
        gaits.append(an.optimal(b, 'curvature', frequency=15.7)[1])
    for g in gaits[1:]:
        assert g['cost'] == pytest.approx(gaits[0]['cost'], rel=1e-8)
        assert g['tip_amplitude'] == pytest.approx(gaits[0]['tip_amplitude'], rel=1e-6)


def test_optimal_gait_metrics_at_the_observed_frequency(atlantic_sym):
    for obj in ('curvature', 'power', 'actuation'):
        res, met = an.optimal(atlantic_sym, obj, frequency=15.7)
        assert res.status == 'ok' and met['speed'] == pytest.approx(0.4, rel=1e-8)
        # flapping gaits of a few cm with a head-to-tail wave (reference: 4-4.5 cm)
        assert 0.01 < met['tip_amplitude'] < 0.1
        assert 0 < met['phase_lag'] < 8.0
        assert met['symmetry'] == 'symmetric'
    assert atlantic_sym.extras['gait_metrics'](res.gait)['tip_amplitude'] == met['tip_amplitude']


def test_tip_bound_through_beta(atlantic_sym):
    """Fig. 4.27: minimum actuation rate with the tip bounded to 3 cm on the Atlantic ray."""
    free, fmet = an.optimal(atlantic_sym, 'actuation_rate', frequency_range=(2.0, 60.0))
    assert fmet['tip_amplitude'] > 0.1                 # unbounded: large, slow flapping
    res, met = an.bounded_optimal(atlantic_sym, 'actuation_rate', 0.03,
                                  frequency_range=(2.0, 60.0), points_per_decade=6)
    assert 0.03 * (1 - 1e-3) <= met['tip_amplitude'] <= 0.03
    assert 0 < met['beta'] < 1
    assert met['frequency'] > 3 * fmet['frequency']   # bounded: faster (reference: 10 rad/s)
    assert met['speed'] == pytest.approx(0.4, rel=1e-8)
    assert met['cost'] > fmet['cost']
    with pytest.raises(ValueError, match='tip amplitude'):
        an.bounded_optimal(atlantic_sym, 'actuation_rate', 1e-5, frequency=15.7)


# -- command line and figures ---------------------------------------------------------------------
def _cli(capsys, *argv):
    from rectifier_ros.cli import main
    rc = main(list(argv) + ['--json'])
    return rc, json.loads(capsys.readouterr().out)


def test_cli_serves_batoid_scenarios(capsys):
    rc, out = _cli(capsys, 'modes', 'atlantic_radial', '--count', '4')
    assert rc == 0 and len(out['frequencies']) == 4 and out['rigid_modes_skipped'] == 3
    rc, out = _cli(capsys, 'plan', 'wing_high_aspect', '--frequency-range', '1', '30',
                   '--set', 'simple_columns=6', '--set', 'reduction=symmetric')
    assert rc == 0 and out['status'] == 'ok'
    assert out['joints'][0]['name'] == 'sym_r01_c01'
    assert out['speed_predicted'] == pytest.approx(0.1, rel=1e-8)
    rc, out = _cli(capsys, 'basic', 'wing_low_aspect', '--frequency', '10',
                   '--set', 'simple_rows=6')
    assert rc == 0 and out['status'] == 'ok'


def test_figures(tmp_path):
    from rectifier_ros.plots import batoid as pb
    b = build_model('batoid', {'grid': 'simple', 'simple_rows': 4, 'simple_columns': 6,
                               'reduction': 'symmetric'})
    res, _ = an.optimal(b, 'power', frequency=10.0, speed=0.08)
    paths = [pb.wing_contours(b, res.gait.theta_hat, tmp_path / 'c.png'),
             pb.gait_snapshots(b, res.gait, tmp_path / 's.png'),
             pb.cost_vs_frequency(b, tmp_path / 'f.png', omega=np.geomspace(1, 50, 8),
                                  speed=0.08),
             pb.mode_shapes(b, tmp_path / 'm.png', count=4)]
    for p in paths:
        with open(p, 'rb') as fh:
            head = fh.read(8)
        assert head == b'\x89PNG\r\n\x1a\n'
        assert (tmp_path / p.split('/')[-1]).stat().st_size > 10_000


# -- choices where the reference is silent: sensitivity (docs/batoid.md) --------------------------
def _at_observed(params, objectives=('curvature', 'power', 'actuation')):
    b = build_model('batoid', params)
    return {o: an.optimal(b, o, frequency=15.7)[1] for o in objectives}


def test_sensitivity_to_body_mass_and_stiffness_placement():
    """
    Atlantic (rect, symmetric) at the observed frequency.

     Measured: body mass x0.5 / x2 moves the tip amplitude by <= 9 % for curvature and power, <= 8
    % for actuation; the stiffness location (midpoint of the two joints vs the point mass) by <= 1
    %; cutting the cross-row stiffness tenfold by <= 10 %.  Bounds below leave a small margin.
    """
    base_p = {'species': 'atlantic', 'reduction': 'symmetric'}
    base = _at_observed(base_p)
    mb = build_model('batoid', base_p).info['body']['mass']

    def change(variant, obj):
        return abs(variant[obj]['tip_amplitude'] / base[obj]['tip_amplitude'] - 1)
    for factor in (0.5, 2.0):
        v = _at_observed({**base_p, 'body_mass': factor * mb})
        assert max(change(v, o) for o in base) < 0.12
    v = _at_observed({**base_p, 'stiffness_at': 'point'})
    assert max(change(v, o) for o in base) < 0.02
    v = _at_observed({**base_p, 'column_stiffness': 0.1})
    assert change(v, 'curvature') == 0.0         # stiffness does not enter this objective
    assert max(change(v, o) for o in base) < 0.12


def test_largest_grid_full_body_solve():
    """
    Cownose rectangular grid, full 6-DOF body (n = 215): fixed-frequency solve.

    The full optimum equals the better of the two reductions.
    """
    full = build_model('batoid', {'species': 'cownose'})
    assert full.bilinear.n == 215 and full.bilinear.n_actuators == 212
    direct = solve_optimal_gait(full.bilinear, 'power', 0.3, frequency=7.85)
    split = an.solve_by_symmetry(full, 'power', frequency=7.85)     # what an.optimal uses
    assert direct.status == split.status == 'ok'
    assert split.gait.cost == pytest.approx(direct.gait.cost, rel=1e-7)
    assert an.symmetry(full, direct.gait.theta_hat)[0] == 'symmetric'
    assert an.tip_amplitude(full, split.gait.theta_hat) == pytest.approx(
        an.tip_amplitude(full, direct.gait.theta_hat), rel=1e-5)
    assert split.gait.joint_names == full.bilinear.actuator_names


def test_torque_driven_bilinear_plant_reaches_the_planned_speed():
    """
    Simulate u(t) of an optimal gait on the bilinear plant.

    BDF, because D2 = d2 K makes the fastest wing modes decay at ~1e5 1/s.  With one
    velocity axis (antisymmetric model) the average speed is the target within 0.5 %: the
    averaging of (3.3) is accurate.
    """
    b = build_model('batoid', {'grid': 'simple', 'simple_rows': 3, 'simple_columns': 5,
                               'reduction': 'antisymmetric'})
    m = b.bilinear
    res, _ = an.optimal(b, 'power', frequency=10.0, speed=0.06)
    g = res.gait
    plant = BilinearPlant(m)
    x0 = plant.initial_state(theta=g.theta_hat.real, theta_dot=(1j * g.omega * g.theta_hat).real,
                             v=[0.06])
    run = sim.simulate(plant, g, periods=8, mode='torque', x0=x0, method='BDF',
                       transient_periods=2)
    assert run.average_velocity()[0] == pytest.approx(0.06, rel=5e-3)


def test_report_runs_every_analysis(tmp_path, capsys):
    from rectifier_ros.cli import main
    rc = main(['batoid-report', 'atlantic_radial', '--objectives', 'power', '--set',
               'reduction=symmetric', '--json'])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and len(out['modes']) == 10
    assert out['observed']['perturbed']['speed'] == pytest.approx(0.4, rel=1e-8)
    assert out['optimal']['power']['at_frequency']['frequency'] == 15.7
    rc = main(['batoid-report', 'wing_high_aspect', '--objectives', 'power', '--out',
               str(tmp_path), '--set', 'simple_columns=5', '--set', 'reduction=antisymmetric'])
    assert rc == 0 and len(list(tmp_path.glob('*.png'))) == 7
    rc = main(['batoid-report', 'leech'])
    assert rc == 2                       # not a batoid scenario: refused with a reason
