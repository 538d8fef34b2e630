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
Sweep throughput: plans per second for the leech and the largest batoid, per executor.

In one process and one run: a plain loop over ``evaluate_case`` (no pool), the local
process pool with 1 and 2 workers and a 2-worker Dask LocalCluster (when distributed is
installed), each on the same cases and taking turns in every round.  Pools and clusters
are started and warmed up (workers prepared, two cases per worker) before the clock
starts, so the figures are the steady throughput of a long sweep; start-up is reported
apart.  For the leech it also reports where a case's time goes in one process (load,
model build, search; :func:`per_case`).  Prints one JSON object.

    .venv/bin/python bench/bench_sweep.py [--quick]
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from common import machine, speed_probe  # noqa: E402
from rectifier_ros.sweep import grid, run  # noqa: E402


def leech_cases(count):
    """Leech cases: speeds spread over -0.25 .. -0.05 m/s (each one a new model)."""
    return grid.latin_hypercube({'speed': (-0.25, -0.05)}, count, seed=1)


def batoid_cases(count):
    """Batoid cases: global power searches (frequency 0) over speeds 0.2 .. 0.4 m/s."""
    return [{**c, 'frequency': 0.0, 'objective': 'power'}
            for c in grid.latin_hypercube({'speed': (0.2, 0.4)}, count, seed=1)]


def _timed(rows_iter):
    t0 = time.perf_counter()
    rows = list(rows_iter)
    return rows, time.perf_counter() - t0


class _Loop:
    workers = 1

    def rows(self, scenario, base, jobs):
        return run.run_inline(scenario, base, jobs)


class _Dask:
    workers = 2

    def __init__(self, client):
        self.client = client

    def rows(self, scenario, base, jobs):
        return run.run_dask(scenario, base, jobs, self.client)


def measure(scenario, cases, warm_cases, rounds):
    """
    Plans per second of each executor on ``cases``, best and median of ``rounds``.

    The executors take turns within each round, so that a change of the machine's load
    (other processes) hits all of them alike; the best round is the least disturbed.
    """
    jobs = list(enumerate(cases))
    executors = {'loop': _Loop()}
    t0 = time.perf_counter()
    executors['local_1'] = run.LocalPool(1)
    executors['local_2'] = run.LocalPool(2)
    startup = {'local': time.perf_counter() - t0}
    try:
        t0 = time.perf_counter()
        client, cluster = run.dask_client(None, 2)
        startup['dask'] = time.perf_counter() - t0
        executors['dask_2'] = _Dask(client)
    except Exception as exc:  # noqa: B902 - no distributed: report it, keep the rest
        client = cluster = None
        startup['dask_error'] = str(exc)
    out = {'scenario': scenario, 'cases': len(cases), 'rounds': rounds, 'startup_s': startup}
    try:
        for ex in executors.values():
            list(ex.rows(scenario, {}, list(enumerate(warm_cases[:2 * ex.workers]))))
        walls = {name: [] for name in executors}
        reference = None
        for _ in range(rounds):
            for name, ex in executors.items():
                rows, wall = _timed(ex.rows(scenario, {}, jobs))
                key = sorted((r['case'], r['status'], r['cost']) for r in rows)
                assert reference is None or key == reference, name
                reference = key
                walls[name].append(wall)
    finally:
        for name in ('local_1', 'local_2'):
            executors[name].close()
        if client is not None:
            client.close()
            cluster.close()
    for name, ex in executors.items():
        best, median = min(walls[name]), sorted(walls[name])[len(walls[name]) // 2]
        out[name] = {'plans_per_s': len(jobs) / best, 'per_worker': len(jobs) / best / ex.workers,
                     'plans_per_s_median': len(jobs) / median, 'walls_s': walls[name]}
    out['ok'] = sum(1 for k in reference if k[1] == 'ok')
    one, two = out['local_1']['plans_per_s'], out['local_2']['plans_per_s']
    out['speedup_2_vs_1'] = two / one
    out['scaling_efficiency_2'] = two / one / 2
    if 'dask_2' in out:
        out['dask_vs_local_2'] = out['dask_2']['plans_per_s'] / two
    return out


def per_case(scenario, cases, repeats=3):
    """
    Where one case's time goes, in this process: median ms per case and stage.

    ``load`` is :func:`load_scenario` (the parsed file is cached per process), ``build``
    the model (cached per process where only the nominal speed changes), ``plan`` the
    global search with the gait; ``case`` is :func:`run.evaluate_case` as a worker runs
    it (the row included).  Every case is timed ``repeats`` times; the best of each
    case's repeats, then the median over the cases.
    """
    import statistics

    from rectifier_ros.scenarios import load_scenario
    best = {k: [float('inf')] * len(cases) for k in ('load', 'build', 'plan', 'case')}
    evaluations = []
    for _ in range(repeats):
        for i, case in enumerate(cases):
            run._MODELS.clear()                  # every case builds its bundle
            t0 = time.perf_counter()
            loaded = load_scenario(scenario, case)
            t1 = time.perf_counter()
            loaded.bundle
            t2 = time.perf_counter()
            result = loaded.plan()
            t3 = time.perf_counter()
            run._MODELS.clear()
            row = run.evaluate_case(scenario, {}, case, i)
            for key, dt in (('load', t1 - t0), ('build', t2 - t1), ('plan', t3 - t2),
                            ('case', row['solve_time'])):
                best[key][i] = min(best[key][i], dt)
            evaluations.append(result.n_evaluations)
    out = {f'{k}_ms': round(1e3 * statistics.median(v), 3) for k, v in best.items()}
    out['evaluations_median'] = statistics.median(evaluations)
    out['cases'] = len(cases)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true',
                        help='12 leech cases per stage (48 swept), one round')
    parser.add_argument('--only', choices=('leech', 'batoid'), help='one scenario only')
    parser.add_argument('--rounds', type=int, help='rounds (default 3, quick 1)')
    args = parser.parse_args(argv)
    run.pin_blas()
    n_leech, rounds = (12, 1) if args.quick else (48, 3)
    rounds = args.rounds or rounds
    report = {'machine': machine(), 'speed_probe_ms': speed_probe(), 'quick': args.quick}
    if args.only != 'batoid':
        report['leech_per_case'] = per_case('leech', leech_cases(n_leech), 1 if args.quick else 3)
        # A sweep of a few seconds per executor: batches of cases reach their steady size.
        report['leech'] = measure('leech', leech_cases(4 * n_leech), leech_cases(4), rounds)
    if not args.quick and args.only != 'leech':  # the smoke run: the leech only
        from planner_cases import largest_batoid
        batoid, _ = largest_batoid()
        report['batoid'] = measure(batoid, batoid_cases(4), batoid_cases(4), rounds)
    report['load_average_end'] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
