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
More planner-core cases (the ``planner`` section) on top of ``bench_planner.py``'s list.

Prints one JSON object like ``bench_planner.py``: random bilinear rectifiers of
n = 36, 72, 144 (input power), the largest shipped batoid grid (by n), and a
check that the n = 144 link chain's, random model's and batoid's global optima
are the true ones (:func:`optimum_check`: an independent scan of the same
frequency range must not find a lower cost, ``cost_ratio`` >= 1 - 1e-6).  The
8-start SLSQP baseline runs for n <= 72 (beyond, one start takes minutes).
``--quick`` runs two small cases without baselines (the leech, input power, and
the random n = 36 model).
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from baselines import largest_lambda, Lemma1Pencil  # noqa: E402
from bench_planner import bench_case, chain, machine  # noqa: E402
import numpy as np  # noqa: E402
from rectifier_ros.core.model import BilinearRectifier  # noqa: E402
from rectifier_ros.core.objectives import make_objective  # noqa: E402
from rectifier_ros.core.solver import solve_optimal_gait  # noqa: E402
from rectifier_ros.core.threads import limit_blas_threads  # noqa: E402
from rectifier_ros.scenarios import available_scenarios, load_scenario  # noqa: E402
from scipy import optimize  # noqa: E402


def random_rectifier(n, seed=0):
    """
    Return a random rectifier of n shape variables (l = n, p = 1) that can swim.

    PD inertia and damping, PSD stiffness, Lambda with a skew part (thrust) and
    Q2 >= Lambda^T D^-1 Lambda, so that the drag Gram matrix of (2.4) stays PSD and
    the input power is bounded below on the speed constraint.
    """
    rng = np.random.default_rng(seed)
    a, b, k = (rng.normal(size=(n, n)) for _ in range(3))
    J = 0.1 * (a @ a.T / n + np.eye(n))
    D = b @ b.T / n + 2.0 * np.eye(n)
    K = 0.5 * k @ k.T / n
    s = rng.normal(size=(n, n))
    w = rng.normal(size=(n, n))
    lam = 0.3 * 0.5 * (s + s.T) + 0.7 * 0.5 * (w - w.T)
    q = rng.normal(size=(n, n))
    Q2 = np.zeros((1, 1, n, n))
    Q2[0, 0] = lam.T @ np.linalg.solve(D, lam) + 0.05 * q @ q.T / n
    return BilinearRectifier(J=J, D=D, K=K, B=rng.normal(size=(n, n)), Lambda=lam[None],
                             Q0=np.eye(1), Q2=Q2, m=1.5, name=f'random(n={n}, seed={seed})')


def largest_batoid():
    """Return ``(name, scenario)`` of the shipped batoid scenario with the largest n."""
    best = None
    for name in available_scenarios():
        sc = load_scenario(name)
        if sc.family == 'batoid' and (best is None or sc.model.n > best[1].model.n):
            best = (name, sc)
    return best


def optimum_check(name, model, objective, speed, points=40):
    """
    Check that the global search found the global optimum, against an independent scan.

    The reference cost at each of ``points`` log-spaced frequencies of the solver's
    range is the straightforward Lemma 1 pencil (shape basis) with general
    ``scipy.linalg.eig`` (``baselines.largest_lambda``); should that baseline find
    nothing anywhere, the solver's own fixed-frequency solve (Lemma 2) is the
    reference, which still checks that the frequency search misses no lower
    minimum.  The best grid point is refined by bounded Brent (at most 25
    evaluations).  OK when nothing beats the solver's
    cost by more than 1e-6 (relative).
    """
    t0 = time.perf_counter()
    res = solve_optimal_gait(model, objective, speed)
    if res.gait is None:
        return {'case': name, 'status': res.status}
    obj = make_objective(objective)

    pencil = Lemma1Pencil(model, obj, speed)

    def eig_cost(w):
        return largest_lambda(*pencil(w))

    def lemma2_cost(w):
        r = solve_optimal_gait(model, objective, speed, frequency=w)
        return r.gait.cost if r.gait is not None else np.inf

    grid = np.geomspace(*res.frequency_range, points)
    reference, fn = 'eig_loop', eig_cost
    costs = np.array([fn(w) for w in grid])
    if not np.any(np.isfinite(costs)):
        reference, fn = 'fixed_frequency_solves', lemma2_cost
        costs = np.array([fn(w) for w in grid])
    k = int(np.argmin(costs))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, points - 1)]
    ref = optimize.minimize_scalar(fn, bounds=(lo, hi), method='bounded',
                                   options={'xatol': 1e-9 * lo, 'maxiter': 25})
    best = min(float(ref.fun), float(costs[k]))
    return {'case': name, 'n': model.n, 'omega': res.gait.omega, 'cost': res.gait.cost,
            'reference': reference, 'reference_points': points + int(ref.nfev),
            'reference_omega': float(ref.x), 'reference_cost': best,
            'cost_ratio': best / res.gait.cost,
            'optimum_ok': bool(best >= res.gait.cost * (1 - 1e-6)),
            'seconds': time.perf_counter() - t0}


def main(argv=None):
    """Print the extra cases as one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='one small case (CI)')
    parser.add_argument('--repeat', type=int, default=None)
    args = parser.parse_args(argv)
    limit_blas_threads(1)
    repeat = args.repeat or (1 if args.quick else 9)
    cases, checks = [], []
    sizes = [36] if args.quick else [36, 72, 144]
    if args.quick:
        # The smoke version of bench_planner.py's first case (its baselines take ~20 s).
        leech = load_scenario('leech')
        cases.append(bench_case('leech/power', leech.model, 'power', leech.planning['speed'],
                                3, baselines=False))
    for n in sizes:
        model = random_rectifier(n)
        cases.append(bench_case(f'random_{n}/power', model, 'power', 1.0,
                                max(1, repeat // 3), baselines=not args.quick and n <= 72))
    if not args.quick:
        name, sc = largest_batoid()
        obj, speed = sc.planning['objective'], sc.planning['speed']
        case = bench_case(f'batoid_{name}/{obj}', sc.model, obj, speed, max(1, repeat // 3),
                          baselines=False)
        case['grid_points'] = sc.model.n
        cases.append(case)
        checks.append(optimum_check('link_chain_144/shape_rate', chain(144), 'shape_rate',
                                    load_scenario('leech').planning['speed']))
        checks.append(optimum_check('random_144/power', random_rectifier(144), 'power', 1.0))
        checks.append(optimum_check(f'batoid_{name}/{obj}', sc.model, obj, speed))
    print(json.dumps({'benchmark': 'planner_extra', 'machine': machine(), 'cases': cases,
                      'optimum_checks': checks}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
