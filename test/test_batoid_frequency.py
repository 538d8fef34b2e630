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

"""What sets the batoid's free-frequency optimum (docs/batoid.md), and the default tip bound."""

import json

import numpy as np
import pytest

from rectifier_ros.core.solver import cost_curve, solve_optimal_gait
from rectifier_ros.models.batoid import analyses as an
from rectifier_ros.models.batoid import figure_data
from rectifier_ros.models.registry import build_model
from rectifier_ros.scenarios import load_scenario

BATOID_SCENARIOS = ('atlantic_rect', 'atlantic_radial', 'butterfly_rect', 'cownose_rect',
                    'cownose_radial', 'cownose_radial_shifted', 'wing_high_aspect',
                    'wing_low_aspect')


@pytest.fixture(scope='module')
def atlantic_sym():
    """Atlantic rectangular grid, symmetric reduction (n = 100)."""
    return build_model('batoid', {'species': 'atlantic', 'reduction': 'symmetric'})


def _drag_split(model):
    """Null space N and range (R, q) of the quadratic drag Q_1 of (3.3)."""
    q, V = np.linalg.eigh(model.Qd)
    null = np.abs(q) <= 1e-9 * q.max()
    return V[:, null], V[:, ~null], q[~null]


def test_spanwise_flaps_add_no_drag(atlantic_sym):
    # Q_1 = (c_n - c_t) S_y^T S_y: a wing whose columns move as one (s_y = 0 at every point)
    # adds no drag to the forward motion; on the rectangular grid these are the column flaps.
    grid = atlantic_sym.extras['grid']
    cols = grid.right.col
    m = atlantic_sym.bilinear
    null, _, _ = _drag_split(m)
    for j in np.unique(cols):
        flap = np.zeros(m.n)
        flap[:grid.right.size] = (cols == j)
        assert flap @ m.Qd @ flap == pytest.approx(0.0, abs=1e-12 * np.abs(m.Qd).max())
    # plus one body pitch with wing heights that undo its slope: s_y = 0 in the inertial frame
    assert null.shape[1] == np.unique(cols).size + 1


def test_speed_constraint_is_feasible_at_every_frequency_and_grows_like_omega_squared(
        atlantic_sym):
    # Second-order perturbation of jwS - nu Q_1 about the drag-free flaps N (S_NN = 0):
    # lambda_max = (w^2 / nu) lambda_max(S_NR Q_R^-1 S_NR^T) + O(w^4); no feasibility edge,
    # unlike the leech, whose Q_1 has no drag-free shape.
    m = atlantic_sym.bilinear
    nu = atlantic_sym.info['speed_nominal']
    null, rng, q = _drag_split(m)
    S = m.skew
    assert np.abs(null.T @ S @ null).max() < 1e-9 * np.abs(S).max()
    cross = null.T @ S @ rng
    predicted = np.linalg.eigvalsh(cross @ np.diag(1.0 / q) @ cross.T).max() / nu
    for w in (0.3, 1.0):
        lam = np.linalg.eigvalsh(1j * w * S - nu * m.Qd).max()
        assert lam / w ** 2 == pytest.approx(predicted, rel=1e-2)
    _, st = cost_curve(m, 'power', nu, [0.3])
    assert st == ['ok']
    leech = load_scenario('leech').model
    _, st = cost_curve(leech, 'power', -0.157, [2.0, 30.0])
    assert st == ['infeasible', 'ok']


def test_without_inertia_the_optimal_frequency_is_proportional_to_the_speed(atlantic_sym):
    # With J = 0, Z = nu (Lambda + j (w / nu) D) + K (K has no body rows) and
    # Y = (j (w / nu) S - Q_1) / (2 a_1): the costs of power and curvature rate are
    # nu^2 h(w / nu), so the optimum is w* = nu g*: the reduced frequency w L / nu sets it.
    nu = atlantic_sym.info['speed_nominal']
    light = atlantic_sym.bilinear.replace(J=1e-4 * atlantic_sym.bilinear.J)
    w = np.array([1.0, 3.0, 10.0])
    for obj in ('power', 'curvature_rate'):
        c1, _ = cost_curve(light, obj, nu, w)
        c2, _ = cost_curve(light, obj, 2 * nu, 2 * w)
        np.testing.assert_allclose(c2, 4 * c1, rtol=2e-3)     # J x 1e-4 is not exactly 0
        slow = solve_optimal_gait(light, obj, nu, frequency_range=(0.3, 300.0))
        fast = solve_optimal_gait(light, obj, 2 * nu, frequency_range=(0.3, 300.0))
        assert slow.status == fast.status == 'ok'
        # the cost curves are flat near the optimum: its location is resolved to ~1 %
        assert fast.gait.omega / slow.gait.omega == pytest.approx(2.0, rel=0.03)
        assert an.tip_amplitude(atlantic_sym, fast.gait.theta_hat) == pytest.approx(
            an.tip_amplitude(atlantic_sym, slow.gait.theta_hat), rel=0.03)
        assert slow.gait.omega < 5.0                        # reduced frequency w L / nu ~ 1


def test_hessian_drag_reproduces_the_atlantic_optima():
    # Reference section 4.2.3, Atlantic rectangular grid: curvature rate 9-12 rad/s,
    # 6 cm, 1 rad; power 17-21 rad/s, 3 cm, 2 rad; the observed gait swims at roughly half
    # of 0.4 m/s (section 4.2.1).  Targets of the issue: +-30 % on the frequency range,
    # a factor 1.5 on the tip amplitude.
    b = build_model('batoid', {'species': 'atlantic', 'reduction': 'symmetric',
                               'quadratic_drag': 'hessian'})
    for obj, (lo, hi), tip in (('curvature_rate', (9.0, 12.0), 0.06),
                               ('power', (17.0, 21.0), 0.03)):
        res, met = an.optimal(b, obj)
        assert res.status == 'ok'
        assert 0.7 * lo <= met['frequency'] <= 1.3 * hi
        assert tip / 1.5 <= met['tip_amplitude'] <= 1.5 * tip
    assert 0.15 < an.observed_analysis(b)['observed']['speed'] < 0.25
    taylor = build_model('batoid', {'species': 'atlantic', 'reduction': 'symmetric'})
    assert an.optimal(taylor, 'power')[1]['frequency'] < 3.0


def test_hessian_drag_with_printed_ratios_reproduces_the_atlantic_radial_optima():
    # Reference section 4.2.3, Atlantic radial grid: curvature rate 4 rad/s with 20 cm and
    # 0.25-0.5 rad, power 10 rad/s with 8 cm; targets +-40 % and a factor 1.5.  The printed
    # x/y ratios of (4.6) (with the reference's radial stiffness) make the curvature depend
    # on the row angles, which is how the reference explains the change from the rectangular
    # grid; the local frame does not (12.3 and 17.5 rad/s there).
    b = build_model('batoid', {'species': 'atlantic', 'grid': 'radial', 'reduction': 'symmetric',
                               'quadratic_drag': 'hessian', 'curvature_frame': 'xy'})
    for obj, ref, tip in (('curvature_rate', 4.0, 0.20), ('power', 10.0, 0.08)):
        res, met = an.optimal(b, obj)
        assert res.status == 'ok'
        assert 0.6 * ref <= met['frequency'] <= 1.4 * ref
        assert tip / 1.5 <= met['tip_amplitude'] <= 1.5 * tip
    _, met = an.optimal(b, 'curvature_rate')
    assert 0.2 <= met['phase_lag'] <= 0.5


REPORTED_POWER = {('atlantic', 'rect'): (17.0, 21.0), ('butterfly', 'rect'): (17.0, 21.0),
                  ('cownose', 'rect'): (17.0, 21.0), ('atlantic', 'radial'): (10.0, 10.0),
                  ('cownose', 'radial'): (17.0, 21.0),
                  ('cownose', 'radial_shifted'): (17.0, 21.0)}


@pytest.mark.parametrize('species, grid', sorted(REPORTED_POWER))
def test_reported_power_frequencies_lie_on_the_flat_bottom_of_the_hessian_cost(species, grid):
    # To leading order the power cost does not depend on omega (docs/batoid.md); under the
    # Hessian reading the reference's reported optimum costs at most 2 % more than the
    # minimum on every ray grid (measured 0.0-1.9 %), so the unreported details (body mass
    # and inertia move the optimum by up to 2x, table in docs/batoid.md) decide where on
    # that bottom the optimum falls.
    b = build_model('batoid', {'species': species, 'grid': grid, 'reduction': 'symmetric',
                               'quadratic_drag': 'hessian'})
    nu = b.info['speed_nominal']
    res = solve_optimal_gait(b.bilinear, 'power', nu, frequency_range=(0.3, 300.0))
    assert res.status == 'ok'
    lo, hi = REPORTED_POWER[(species, grid)]
    cost, _ = cost_curve(b.bilinear, 'power', nu, np.geomspace(lo, hi, 3))
    assert res.gait.cost <= cost.min() <= 1.02 * res.gait.cost


REPORTED_TIPS = {'atlantic': (0.06, 0.03), 'butterfly': (0.05, 0.03), 'cownose': (0.05, 0.03)}


@pytest.mark.parametrize('species, tips', sorted(REPORTED_TIPS.items()))
def test_hessian_gaits_at_the_reported_frequencies_have_the_reported_tips(species, tips):
    # Where the free optimum misses (Butterfly, Cownose curvature rate), the gait at the
    # reference's frequency (middle of 9-12 and 17-21 rad/s) still has the reported tip
    # amplitude (6 / 5 / 5 cm and 3 / 2.5-3.5 / 2.5-3.5 cm, section 4.2.3), within 1.5x.
    b = build_model('batoid', {'species': species, 'reduction': 'symmetric',
                               'quadratic_drag': 'hessian'})
    for obj, omega, tip in (('curvature_rate', 10.5, tips[0]), ('power', 19.0, tips[1])):
        res, met = an.optimal(b, obj, frequency=omega)
        assert res.status == 'ok'
        assert tip / 1.5 <= met['tip_amplitude'] <= 1.5 * tip


def test_scenarios_carry_the_default_tip_bound():
    for name in BATOID_SCENARIOS:
        sc = load_scenario(name)
        assert sc.planning['amplitude_measure'] == 'tip'
        bound = an.default_tip_bound(sc.bundle)
        assert 0.0 <= bound - sc.planning['max_amplitude'] < 1e-4
        assert bound == pytest.approx(an.TIP_BOUND_FRACTION * sc.bundle.info['half_span'])


@pytest.mark.parametrize('objective', an.OBJECTIVES)
def test_default_plans_respect_the_tip_bound(objective):
    sc = load_scenario('atlantic_rect')
    bound = sc.planning['max_amplitude']
    res, met = an.optimal(sc.bundle, objective, frequency=sc.planning['frequency'],
                          max_tip=bound)
    assert res.status == 'ok'
    assert met['tip_amplitude'] <= bound * (1 + 1e-9)
    assert met['speed'] == pytest.approx(sc.planning['speed'], rel=1e-8)


def test_cli_default_plan_is_bounded_and_the_bound_can_be_removed(capsys):
    from rectifier_ros.cli import main
    rc = main(['plan', 'cownose_rect', '--set', 'reduction=symmetric', '--json'])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out['status'] == 'ok'
    assert out['metrics']['tip_amplitude'] <= 0.048 * (1 + 1e-9)
    assert out['metrics']['amplitude_bound_active'] is True and out['beta'] < 1
    rc = main(['plan', 'cownose_rect', '--set', 'reduction=symmetric', '--frequency', '0',
               '--max-amplitude', '0', '--json'])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out['status'] == 'ok'
    assert out['metrics']['amplitude_bound_active'] is False
    assert out['metrics']['tip_amplitude'] > 0.2          # the unbounded slow, large flap


def test_figure_data(atlantic_sym):
    curves = figure_data.normalized_cost_curves(atlantic_sym, omega=[1.0, 4.0, 16.0])
    for obj in an.OBJECTIVES:
        c = curves['curves'][obj]
        assert c.shape == (3,) and np.nanmin(c) == pytest.approx(1.0)
    assert curves['minimum']['power']['omega'] == 4.0        # flat near 2 rad/s
    assert curves['minimum']['curvature']['omega'] == 16.0   # falls with omega
    cmp_ = figure_data.gait_comparison(atlantic_sym, 'power', frequency=15.7)
    assert set(cmp_) == {'optimal', 'basic', 'observed'}
    assert cmp_['observed']['tip_amplitude'] == pytest.approx(0.03, rel=1e-9)
    assert cmp_['basic']['tip_amplitude'] == pytest.approx(0.03, rel=1e-9)
    opt = figure_data.optimal_contours(atlantic_sym, ('power', 'curvature'), frequency=15.7)
    assert opt['power']['metrics']['tip_amplitude'] == pytest.approx(
        cmp_['optimal']['tip_amplitude'], rel=1e-9)
    assert opt['curvature']['contours']['amplitude'].shape == (atlantic_sym.info['n_actuators'],)
    c = cmp_['optimal']['contours']
    assert c['amplitude'].max() == pytest.approx(np.abs(c['amplitude']).max())
    assert np.all(np.abs(c['phase']) <= 0.5 + 1e-12)
