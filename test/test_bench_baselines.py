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
The eig-loop baseline of ``bench/baselines.py`` equals the solver at fixed frequencies.

The straightforward loop (general ``scipy.linalg.eig`` of the Lemma 1 pencil,
then the largest eigenvalue with X - lambda Y >= 0) must give the solver's
fixed-frequency cost (Lemma 2) to 1e-6 relative: on the leech for the three
objectives, at frequencies where picking the eigenvalue without the X - lambda Y >= 0
test gives negative shape-rate costs, and on the 72-link chain, which that selection
declares infeasible everywhere.
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                'bench'))

from baselines import eig_cost  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from rectifier_ros.core.objectives import make_objective  # noqa: E402
from rectifier_ros.core.solver import solve_optimal_gait  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402


@pytest.fixture(scope='module')
def leech():
    sc = load_scenario('leech')
    return sc.model, sc.planning['speed']


def _solver_cost(model, objective, speed, w):
    res = solve_optimal_gait(model, objective, speed, frequency=w)
    assert res.status == 'ok', res.message
    return res.gait.cost


@pytest.mark.parametrize('objective', ['power', 'torque', 'shape_rate'])
@pytest.mark.parametrize('w', [20.458, 22.961])
def test_eig_loop_equals_solver_on_the_leech(leech, objective, w):
    model, speed = leech
    ref = _solver_cost(model, objective, speed, w)
    got = eig_cost(model, make_objective(objective), speed, w)
    assert got == pytest.approx(ref, rel=1e-6)
    if objective == 'shape_rate':
        assert got > 0


def test_eig_loop_agrees_where_the_leech_cannot_swim(leech):
    model, speed = leech
    res = solve_optimal_gait(model, 'shape_rate', speed, frequency=8.0)
    assert res.status == 'infeasible'
    assert eig_cost(model, make_objective('shape_rate'), speed, 8.0) == np.inf


def test_eig_loop_equals_solver_on_the_72_link_chain():
    sc = load_scenario('leech', {'n_links': 72})
    speed = sc.planning['speed']
    ref = _solver_cost(sc.model, 'shape_rate', speed, 16.0)
    got = eig_cost(sc.model, make_objective('shape_rate'), speed, 16.0)
    assert got == pytest.approx(ref, rel=1e-6)
