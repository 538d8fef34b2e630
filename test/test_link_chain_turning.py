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

"""Turning gaits of the body-frame link chain: planned yaw rate against bilinear simulation."""

import json
from pathlib import Path

import numpy as np
import pytest
from rectifier_ros.core import simulate as sim
from rectifier_ros.core.plant import BilinearPlant
from rectifier_ros.models.link_chain import LinkChain
from rectifier_ros.models.link_chain.body_bilinear import body_bilinearize
from rectifier_ros.models.link_chain.turning import average_velocity, plan_turn
from rectifier_ros.scenarios import load_scenario

SPEED = -0.157          # the leech scenario, head first


@pytest.fixture(scope='module')
def leech():
    sc = load_scenario('leech', {'link_chain.frame': 'body'})
    return sc.bundle.extras['chain'], sc.solve_kwargs()


def _two_body_lengths(chain):
    return abs(SPEED) / (2 * chain.length)


@pytest.mark.parametrize('rate', [0.5, -0.5, 'two_lengths'])
def test_planned_yaw_rate_against_bilinear_simulation(leech, rate):
    # Issue targets: yaw rate within 5 %, forward speed within 2 % (shape input, 8 periods,
    # the last 4 averaged: the velocity transient decays in m / a_1 ~ 0.05 s << 4 periods).
    chain, kwargs = leech
    yaw = _two_body_lengths(chain) if rate == 'two_lengths' else rate
    tp = plan_turn(chain, np.zeros(chain.n), SPEED, yaw, kwargs)
    assert tp.result.status == 'ok'
    assert abs(tp.yaw_rate_predicted - yaw) < 1e-6 * abs(yaw)
    run = sim.simulate(BilinearPlant(tp.model), tp.result.gait, periods=8, mode='shape')
    avg = run.average_velocity()
    assert abs(avg[2] / tp.yaw_radius / yaw - 1) < 0.05
    assert abs(avg[0] / SPEED - 1) < 0.02
    # A positive yaw rate (counter-clockwise in the model's axes) needs a negative curvature
    # bias when swimming head first (towards -x); the leech is symmetric, so -rate mirrors it.
    assert np.sign(tp.curvature) == -np.sign(yaw)


def test_average_velocity_matches_the_simulated_straight_gait(leech):
    # The first-harmonic correction of the average (module docstring of turning) predicts the
    # bilinear simulation far better than (3.3) alone: within 0.5 % at the straight optimum.
    chain, kwargs = leech
    model = body_bilinearize(chain)
    g = plan_turn(chain, np.zeros(chain.n), SPEED, 0.0, kwargs).result.gait
    xi = average_velocity(model, g.theta_hat, g.omega)
    run = sim.simulate(BilinearPlant(model), g, periods=8, mode='shape')
    assert abs(run.average_velocity()[0] / xi[0] - 1) < 5e-3
    assert abs(xi[2]) < 1e-12


def test_yaw_rate_out_of_reach_is_an_error():
    chain = LinkChain.uniform(6, 0.0011, 0.1073, 0.8, 0.1)
    with pytest.raises(Exception, match='not reached'):
        plan_turn(chain, np.zeros(6), -0.05, 1e3, {'objective': 'power'})


def test_cli_plan_and_simulate_with_yaw_rate(capsys, tmp_path):
    from rectifier_ros import cli
    assert cli.main(['plan', 'leech', '--yaw-rate', '0.5', '--json', '--compact']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['yaw_rate_target'] == 0.5
    assert abs(out['yaw_rate_predicted'] - 0.5) < 1e-6
    assert out['curvature'] < 0 and out['speed_target'] == SPEED
    rc = cli.main(['simulate', 'leech', '--yaw-rate', '0.5', '--speed', '-0.1',
                   '--dynamics', 'bilinear', '--input', 'shape', '--periods', '8', '--json',
                   '--compact', '--plot', str(tmp_path)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert abs(out['yaw_rate_average'] / 0.5 - 1) < 0.05
    assert abs(out['speed_average'] / -0.1 - 1) < 0.02
    assert all(Path(p).is_file() for p in out['figures'])
    assert cli.main(['plan', 'smr', '--yaw-rate', '0.5', '--json']) == 2
