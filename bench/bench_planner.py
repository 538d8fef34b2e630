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
Planner-core benchmark: prints one JSON object (the suite's ``planner`` section).

For each case: median time of one fixed-frequency solve and of the global
search, frequency evaluations, and, run in the same process, the ratio to a
straightforward ``scipy.linalg.eig`` loop and to 8-start SLSQP (``baselines``),
with the cost each reached, and per SLSQP start its cost, constraint violation
and whether it converged or stalled (:func:`slsqp_summary`).  ``--quick`` runs
a small smoke version (CI).
"""

import argparse
import json
import os
import platform
import sys

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from baselines import eig_loop, multistart_slsqp  # noqa: E402
from common import median_of as median_time  # noqa: E402
import numpy as np  # noqa: E402
from rectifier_ros.core.objectives import make_objective  # noqa: E402
from rectifier_ros.core.solver import solve_optimal_gait  # noqa: E402
from rectifier_ros.core.threads import limit_blas_threads  # noqa: E402
from rectifier_ros.models.registry import build_model  # noqa: E402
from rectifier_ros.scenarios import load_scenario  # noqa: E402
import scipy  # noqa: E402


def machine():
    """Facts about the machine the figures come from."""
    return {'platform': platform.platform(), 'python': platform.python_version(),
            'cpus': os.cpu_count(), 'numpy': np.__version__, 'scipy': scipy.__version__,
            'openblas_threads': os.environ.get('OPENBLAS_NUM_THREADS')}


def bench_case(name, model, objective, speed, repeat, baselines=True):
    """Figures of one (model, objective, speed) case."""
    res = solve_optimal_gait(model, objective, speed)
    if res.gait is None:
        return {'case': name, 'status': res.status, 'message': res.message}
    w = res.gait.omega
    t_fixed, _ = median_time(lambda: solve_optimal_gait(model, objective, speed, frequency=w),
                             repeat)
    t_global, res = median_time(lambda: solve_optimal_gait(model, objective, speed), repeat)
    out = {'case': name, 'objective': objective, 'n': model.n, 'status': res.status,
           'omega': res.gait.omega, 'cost': res.gait.cost,
           'fixed_frequency_solve_s': t_fixed, 'global_search_s': t_global,
           'frequency_evaluations': res.n_evaluations}
    if baselines:
        obj = make_objective(objective)
        # The eig loop: median of up to 3 runs (1 for n > 36); SLSQP: one run.
        t_e, e = median_time(lambda: eig_loop(model, obj, speed, res.frequency_range),
                             3 if model.n <= 36 else 1)
        out['eig_loop'] = dict(e, seconds=t_e, time_ratio=t_e / t_global,
                               cost_ratio=e['cost'] / res.gait.cost)
        s = multistart_slsqp(model, obj, speed, res.gait.omega, res.frequency_range)
        out['slsqp_8_starts'] = slsqp_summary(s, res.gait.cost, t_global)
        for r in out['slsqp_8_starts']['per_start']:
            # Best cost at the frequency where the start stopped: near 1 = a local
            # minimum in omega; far below the start's own cost_ratio = stalled in u.
            at = solve_optimal_gait(model, objective, speed, frequency=r['omega'])
            r['omega_optimum_ratio'] = (at.gait.cost / res.gait.cost
                                        if at.gait is not None else None)
    return out


def slsqp_summary(run, cost, t_global):
    """
    Summarize :func:`baselines.multistart_slsqp` against the global optimum ``cost``.

    A start *reached* the optimum when it meets the speed constraint (relative
    error <= ``speed_tol``) at a cost within 1 % of ``cost``; every other start
    *stalled* (stopped above 1 %, or at a point that misses the constraint).
    ``converged``: SLSQP reported success with the constraint met.
    """
    starts = run['starts']
    tol = run['speed_tol']

    def reached(r):
        return r['constraint_violation'] <= tol and r['cost'] <= cost + 0.01 * abs(cost)

    n_reached = sum(1 for r in starts if reached(r))
    return {'seconds': run['seconds'], 'best_cost': run['best_cost'],
            'time_ratio': run['seconds'] / t_global,
            'cost_ratio': run['best_cost'] / cost, 'speed_tol': tol,
            'starts': len(starts), 'converged': sum(1 for r in starts if r['converged']),
            'starts_feasible_at_start': sum(1 for r in starts if r['start_feasible']),
            'reached_within_1pct': n_reached,
            'starts_stalled_above_1pct': len(starts) - n_reached,
            'per_start': [dict(r, cost_ratio=r['cost'] / cost) for r in starts]}


def chain(n):
    """Straight leech-like chain of n links with the leech's total mass and length."""
    return load_scenario('leech', {'n_links': n}).model


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='small smoke version')
    parser.add_argument('--repeat', type=int, default=None)
    args = parser.parse_args(argv)
    limit_blas_threads(1)
    repeat = args.repeat or (3 if args.quick else 15)
    cases = []
    leech = load_scenario('leech')
    speed = leech.planning['speed']
    objectives = ['power'] if args.quick else ['power', 'torque', 'shape_rate']
    for obj in objectives:
        cases.append(bench_case(f'leech/{obj}', leech.model, obj, speed, repeat))
    sizes = [36] if args.quick else [36, 72, 144]
    for n in sizes:
        cases.append(bench_case(f'link_chain_{n}/shape_rate', chain(n), 'shape_rate', speed,
                                max(1, repeat // 3), baselines=not args.quick and n <= 72))
    smr = build_model('smr').bilinear
    cases.append(bench_case('smr/power', smr, 'power', 1.0, repeat))
    print(json.dumps({'benchmark': 'planner', 'machine': machine(), 'cases': cases}, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
