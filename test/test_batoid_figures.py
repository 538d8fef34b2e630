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

"""``rectifier-gait figures`` for batoid scenarios: files, JSON, and the drawn data."""

import json
from pathlib import Path

import numpy as np
import pytest

from rectifier_ros import cli
from rectifier_ros.commands.batoid_figures import curve_frequencies
from rectifier_ros.models.batoid import analyses as an
from rectifier_ros.models.batoid import figure_data
from rectifier_ros.models.registry import build_model
from rectifier_ros.plots import batoid as pb
from rectifier_ros.plots.figure import plt
from rectifier_ros.scenarios import load_scenario

PNG = b'\x89PNG\r\n\x1a\n'
TAGS = ('cost_curves', 'optimal_contours', 'gait_comparison')


@pytest.fixture(scope='module')
def atlantic_sym():
    """Atlantic rectangular grid, symmetric reduction (n = 100)."""
    return build_model('batoid', {'species': 'atlantic', 'reduction': 'symmetric'})


def _figures(capsys, *argv):
    rc = cli.main(['figures', *argv, '--json'])
    return rc, json.loads(capsys.readouterr().out)


def _assert_small_pngs(paths, directory, name):
    assert paths == [str(directory / f'{name}_{tag}.png') for tag in TAGS]
    for p in paths:
        data = Path(p).read_bytes()
        assert data[:8] == PNG
        assert 5_000 < len(data) < 150_000      # drawn, and small enough for the docs


def test_figures_subcommand_writes_the_comparison_figures(tmp_path, capsys):
    # A 4 x 6 high-aspect wing (symmetric half) at 10 rad/s with a 1 cm tip bound: the
    # unbounded optima there have tips of 1.1-1.5 cm, so the bound acts on every objective.
    sets = {'simple_rows': 4, 'simple_columns': 6, 'reduction': 'symmetric'}
    argv = ['wing_high_aspect', '--frequency', '10', '--max-amplitude', '0.01']
    for name, value in sets.items():
        argv += ['--set', f'{name}={value}']
    rc, out = _figures(capsys, *argv, '--out', str(tmp_path))
    assert rc == 0 and out['status'] == 'ok'
    _assert_small_pngs(out['figures'], tmp_path, 'wing_high_aspect')
    assert out['objective'] == 'power'
    assert out['frequency'] == 10.0 and out['max_tip'] == 0.01
    assert out['frequency_range'] == [0.5, 100.0]          # the scenario's search range
    assert set(out['optimal']) == set(an.OBJECTIVES)
    for row in out['optimal'].values():
        assert row['status'] == 'ok' and row['frequency'] == pytest.approx(10.0, rel=1e-12)
        # bisection tolerance of bounded_optimal: [(1 - 1e-3) bound, bound]
        assert 0.01 * (1 - 1e-3) <= row['tip_amplitude'] <= 0.01 * (1 + 1e-12)
        assert row['beta'] < 1.0
    assert set(out['comparison']) == {'optimal', 'basic'}     # no observed gait (Table 4.4)
    assert out['comparison']['optimal'] == out['optimal']['power']        # solved once
    assert set(out['comparison']['basic']) == {'tip_amplitude', 'phase_lag'}
    # the cost curves span the search range, ten frequencies per decade
    bundle = load_scenario('wing_high_aspect', sets).bundle
    omega = curve_frequencies((0.5, 100.0))
    assert omega.size == 24 and omega[0] == 0.5 and omega[-1] == pytest.approx(100.0)
    curves = figure_data.normalized_cost_curves(bundle, omega=omega, speed=0.1)
    for obj, best in curves['minimum'].items():
        assert out['cost_minimum'][obj] == pytest.approx(best, rel=1e-12)


def test_a_bound_other_than_the_tip_is_refused(tmp_path, capsys):
    rc = cli.main(['figures', 'atlantic_rect', '--amplitude-measure', 'shape_norm',
                   '--out', str(tmp_path)])
    assert rc == 2
    assert 'tip amplitude only' in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_link_chain_figures_are_the_plan_figures(tmp_path, capsys):
    rc, out = _figures(capsys, 'smr', '--out', str(tmp_path))
    assert rc == 0 and set(out) == {'scenario', 'status', 'message', 'figures'}
    assert out['figures'] and all(Path(p).read_bytes()[:8] == PNG for p in out['figures'])


def test_drawn_cost_curves_are_the_figure_data(atlantic_sym):
    omega = np.array([0.5, 2.0, 8.0, 32.0, 128.0])
    curves = figure_data.normalized_cost_curves(atlantic_sym, omega=omega)
    fig = pb.normalized_cost_figure(curves, observed_frequency=15.7)
    lines = {ln.get_gid(): ln for ln in fig.axes[0].get_lines() if ln.get_gid()}
    assert set(lines) == set(an.OBJECTIVES)
    for obj, line in lines.items():
        c = curves['curves'][obj]
        ok = np.isfinite(c)
        np.testing.assert_array_equal(line.get_xdata(), omega[ok])
        np.testing.assert_array_equal(line.get_ydata(), c[ok])
        assert np.min(line.get_ydata()) == 1.0              # normalized by its minimum
    plt.close(fig)


def test_drawn_contours_are_the_figure_data(atlantic_sym):
    wing = atlantic_sym.extras['grid'].right
    opt = figure_data.optimal_contours(atlantic_sym, ('power', 'actuation'), frequency=15.7)
    fig = pb.optimal_contours_figure(wing, opt)
    for k, obj in enumerate(opt):
        c, met = opt[obj]['contours'], opt[obj]['metrics']
        amp_ax, phase_ax = fig.axes[k], fig.axes[len(opt) + k]
        for ax, values in ((amp_ax, 100 * c['amplitude']),
                           (phase_ax, pb.display_phase(wing, c))):
            points = ax.collections[-1].get_offsets()
            np.testing.assert_array_equal(points, 100 * np.column_stack((c['x'], c['y'])))
            levels = ax.collections[0].levels
            step = levels[1] - levels[0]
            assert levels[0] <= values.min() < levels[0] + step
            assert levels[-1] - step < values.max() <= levels[-1]
        assert f"tip {100 * met['tip_amplitude']:.1f} cm" in amp_ax.get_title()
        assert f"lag {met['phase_lag']:.2f} rad" in amp_ax.get_title()
    plt.close(fig)


def test_displayed_phase_unwraps_a_travelling_wave_of_more_than_a_cycle(atlantic_sym):
    # The observed Atlantic gait (Table 4.4): phase linear in y with an 8 rad lag, more than a
    # cycle; neighbouring joints differ by far less than half a cycle, so the unwrapped
    # display must recover the linear phase exactly (round-off), relative to the largest joint.
    grid = atlantic_sym.extras['grid']
    _, zr = an.observed_wing(atlantic_sym)
    y = grid.right.joints[:, 1]
    exact = 8.0 * (y - y.min()) / (y.max() - y.min()) / (2 * np.pi)
    c = {'x': grid.right.joints[:, 0], 'y': y, 'amplitude': np.abs(zr),
         'phase': np.angle(zr * np.conj(zr[np.argmax(np.abs(zr))])) / (2 * np.pi)}
    assert np.ptp(exact) > 1.0 and np.ptp(c['phase']) < 1.0 + 1e-12   # the data wraps
    shown = pb.display_phase(grid.right, c)
    np.testing.assert_allclose(shown, exact - exact[np.argmax(np.abs(zr))], atol=1e-12)


def test_basic_gait_shape_does_not_depend_on_frequency():
    # The comparison figure shows the basic gait without a frequency: its thrust is linear in
    # omega and its curvature measure independent of it, so (2.8) gives one shape.
    params = {'species': 'cownose'}
    _, g1, m1 = an.basic(params, 1.0)
    _, g2, m2 = an.basic(params, 15.7)
    a, b = g1.gait.theta_hat, g2.gait.theta_hat
    assert abs(np.vdot(a, b)) == pytest.approx(np.linalg.norm(a) * np.linalg.norm(b), rel=1e-9)
    assert m2['thrust_ratio'] == pytest.approx(15.7 * m1['thrust_ratio'], rel=1e-9)


def test_comparison_figure_shows_optimal_basic_and_observed(atlantic_sym):
    wing = atlantic_sym.extras['grid'].right
    cmp_ = figure_data.gait_comparison(atlantic_sym, 'power', frequency=15.7)
    fig = pb.gait_comparison_figure(wing, cmp_)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 3
    assert titles[0].startswith('optimal: min power\n15.7 rad/s')
    assert 'independent of' in titles[1] and 'tip 3.0 cm' in titles[1]   # observed tip
    assert titles[2].startswith('observed gait') and 'lag 8.00 rad' in titles[2]
    for k, kind in enumerate(('optimal', 'basic', 'observed')):
        c = cmp_[kind]['contours']
        points = fig.axes[k].collections[-1].get_offsets()
        np.testing.assert_array_equal(points, 100 * np.column_stack((c['x'], c['y'])))
    plt.close(fig)
