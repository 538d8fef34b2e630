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
installed), each on the same cases.  Pools and clusters are started and warmed up (one case
per worker) before the clock starts, so the figures are the steady throughput of a long
sweep; pool start-up is reported separately.  Prints one JSON object.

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
    return grid.latin_hypercube({'speed': (0.2, 0.4)}, count, seed=1)


def _timed(rows_iter):
    t0 = time.perf_counter()
    rows = list(rows_iter)
    return rows, time.perf_counter() - t0


def measure(scenario, cases, warm_cases):
    """Plans per second of each executor on ``cases`` (after ``warm_cases`` per worker)."""
    jobs = list(enumerate(cases))
    out = {'scenario': scenario, 'cases': len(cases)}
    rows, wall = _timed(run.run_inline(scenario, {}, jobs))
    ok = sum(r['status'] == 'ok' for r in rows)
    out['loop'] = {'wall_s': wall, 'plans_per_s': len(jobs) / wall, 'ok': ok,
                   'median_case_ms': 1e3 * sorted(r['solve_time'] for r in rows)[len(rows) // 2]}
    reference = sorted((r['case'], r['cost']) for r in rows)
    for workers in (1, 2):
        t0 = time.perf_counter()
        with run.LocalPool(workers) as pool:
            list(pool.rows(scenario, {}, list(enumerate(warm_cases[:workers]))))
            start = time.perf_counter() - t0
            rows, wall = _timed(pool.rows(scenario, {}, jobs))
        assert sorted((r['case'], r['cost']) for r in rows) == reference
        out[f'local_{workers}'] = {'wall_s': wall, 'plans_per_s': len(jobs) / wall,
                                   'per_worker': len(jobs) / wall / workers,
                                   'startup_s': start}
    try:
        client, cluster = run.dask_client(None, 2)
    except Exception as exc:  # noqa: B902 - no distributed: report it, keep the rest
        out['dask_2'] = {'error': str(exc)}
    else:
        try:
            client.wait_for_workers(2)
            list(run.run_dask(scenario, {}, list(enumerate(warm_cases[:2])), client))
            rows, wall = _timed(run.run_dask(scenario, {}, jobs, client))
            assert sorted((r['case'], r['cost']) for r in rows) == reference
            out['dask_2'] = {'wall_s': wall, 'plans_per_s': len(jobs) / wall,
                             'per_worker': len(jobs) / wall / 2}
        finally:
            client.close()
            cluster.close()
    one, two = out['local_1']['plans_per_s'], out['local_2']['plans_per_s']
    out['speedup_2_vs_1'] = two / one
    out['scaling_efficiency_2'] = two / one / 2
    if 'plans_per_s' in out['dask_2']:
        out['dask_vs_local_2'] = out['dask_2']['plans_per_s'] / two
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='few cases (smoke run)')
    args = parser.parse_args(argv)
    run.pin_blas()
    n_leech, n_batoid = (24, 2) if args.quick else (160, 6)
    from planner_cases import largest_batoid
    batoid, _ = largest_batoid()
    report = {'machine': machine(), 'speed_probe_ms': speed_probe()}
    report['leech'] = measure('leech', leech_cases(n_leech), leech_cases(4))
    report['batoid'] = measure(batoid, batoid_cases(n_batoid), batoid_cases(2))
    report['load_average_end'] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(report, indent=1))


if __name__ == '__main__':
    main()
