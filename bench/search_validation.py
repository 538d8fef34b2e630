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
Global optimality of the frequency search against an independent dense scan.

For each model the global search (:func:`solve_optimal_gait`, automatic range)
is compared with a scan of the same range -- ``points`` log-spaced fixed
frequencies, the best refined by bounded Brent -- and a *miss* is a scan cost
below the search's by more than 1e-7 (relative).  Models: the test suite's
small random rectifiers (n = 6 fully actuated, n = 10 with 4 actuators; power,
torque, shape rate) and the benchmark's random rectifiers of n = 12 ... 144
(input power, multimodal curves); the full set adds every shipped scenario
(leech, bow, SMR: power, torque, shape rate; the batoids, n = 153-215: power
and curvature rate on a 300-point scan).  Prints one JSON object; ``--quick``
runs 21 models (~10 s), the full set takes ~10 minutes on 2 cores.
"""

import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), 'test'))

from core_models import random_model  # noqa: E402
import numpy as np  # noqa: E402
from planner_cases import random_rectifier  # noqa: E402
from rectifier_ros.core.solver import cost_curve, solve_optimal_gait  # noqa: E402
from rectifier_ros.core.threads import limit_blas_threads  # noqa: E402
from rectifier_ros.scenarios import available_scenarios, load_scenario  # noqa: E402
from scipy import optimize  # noqa: E402


def cases(quick):
    """Yield ``(name, model, objective, speed, scan_points)``."""
    small = 4 if quick else 20
    for seed in range(small):
        m = random_model(n=6, seed=seed)
        for obj in ('power', 'torque', 'shape_rate'):
            yield f'random_model(6, {seed})/{obj}', m, obj, 0.3, 3000
    for seed in range(2 if quick else 10):
        m = random_model(n=10, ell=4, seed=100 + seed)
        for obj in ('power', 'torque', 'shape_rate'):
            yield f'random_model(10, l=4, {100 + seed})/{obj}', m, obj, 0.3, 3000
    sizes = [(18, 2, 3000), (36, 1, 2000)] if quick else [
        (12, 40, 3000), (18, 30, 3000), (30, 12, 2000), (36, 4, 2000), (72, 4, 1000),
        (144, 2, 600)]
    for n, count, points in sizes:
        for seed in range(count):
            yield f'random_rectifier({n}, {seed})/power', random_rectifier(n, seed), 'power', \
                1.0, points
    if not quick:
        for name in available_scenarios():
            sc = load_scenario(name)
            objectives = ('power', 'torque', 'shape_rate') if sc.model.n <= 100 else \
                ('power', 'curvature_rate')
            for obj in objectives:
                yield f'{name}/{obj}', sc.model, obj, sc.planning['speed'], \
                    1500 if sc.model.n <= 100 else 300


def check(model, objective, speed, points):
    """Return the search's and the scan's (omega, cost)."""
    res = solve_optimal_gait(model, objective, speed)
    if res.gait is None:
        return res.status, None, None
    grid = np.geomspace(*res.frequency_range, points)
    cost = np.concatenate([cost_curve(model, objective, speed, grid[i:i + 100])[0]
                           for i in range(0, grid.size, 100)])
    cost = np.where(np.isfinite(cost), cost, np.inf)
    k = int(np.argmin(cost))
    ref = optimize.minimize_scalar(
        lambda w: cost_curve(model, objective, speed, [w])[0][0], method='bounded',
        bounds=(grid[max(k - 1, 0)], grid[min(k + 1, points - 1)]),
        options={'xatol': 1e-10 * grid[k]})
    best = (float(ref.x), float(ref.fun)) if ref.fun < cost[k] else (grid[k], float(cost[k]))
    return 'ok', (res.gait.omega, res.gait.cost), best


def main(argv=None):
    """Print the validation as one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='a handful of models')
    args = parser.parse_args(argv)
    limit_blas_threads(1)
    t0 = time.perf_counter()
    rows, misses, worst = [], [], 1.0
    for name, model, objective, speed, points in cases(args.quick):
        status, ours, scan = check(model, objective, speed, points)
        if ours is None:
            rows.append({'case': name, 'status': status})
            continue
        ratio = scan[1] / ours[1] if ours[1] > 0 else 1.0
        worst = min(worst, ratio)
        miss = scan[1] < ours[1] - 1e-7 * abs(ours[1])
        rows.append({'case': name, 'omega': ours[0], 'cost': ours[1], 'scan_omega': scan[0],
                     'scan_cost': scan[1], 'cost_ratio': ratio, 'miss': bool(miss)})
        if miss:
            misses.append(name)
    print(json.dumps({'benchmark': 'search_validation', 'models': len(rows),
                      'misses': misses, 'worst_cost_ratio': worst,
                      'seconds': time.perf_counter() - t0, 'cases': rows}, indent=2))
    return 1 if misses else 0


if __name__ == '__main__':
    sys.exit(main())
