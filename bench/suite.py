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
The benchmark suite in one command: JSON to a file, a short summary on stdout.

Sections (each a median over repeated runs, ratios against baselines run in
the same process, the machine and its load average noted):

1. ``planner``: ``bench_planner.py`` (the lead's cases and baselines) and
   ``planner_cases.py`` (random models, the largest batoid grid, optimum checks),
   each in its own process;
2. ``service``: ``~/plan_gait`` round trip and throughput (``bench_ros.service``);
3. ``stream``: the oscillator at 100 / 250 / 500 / 1000 Hz with the plant
   running, EventsExecutor vs SingleThreadedExecutor (``bench_ros.stream``);
4. ``plant``: RHS and RK4 step cost vs n, numpy vs compiled, and the plant
   node's real-time factor (``bench_plant``);
5. ``memory``: peak RSS of every node process seen in 2-4;
6. ``sweep``: ``rectifier-gait sweep`` throughput per executor (``bench_sweep.py``; not
   in ``--quick``);
7. ``markers``: body markers and path messages against the plant's capacity
   (``bench_markers.py``; not in ``--quick``);
8. ``soak`` (``--soak`` only): the closed loop for 10 minutes.

``--quick`` is the CI smoke version (well under a minute: one rate, short
windows, n = 18 only).  Node processes are always stopped (SIGINT, then
SIGKILL), also on errors and Ctrl-C.  DDS stays on this machine
(``scripts/env.sh``); the suite refuses to run otherwise.
"""

import argparse
import json
import os
import signal
import subprocess
import sys
import time
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_plant  # noqa: E402
import bench_ros  # noqa: E402
from common import check_local_dds, machine, ROOT, speed_probe  # noqa: E402
from rectifier_ros.testing.processes import peak_rss_mb, ProcessGroup  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, 'results', 'latest.json')
SECTIONS = ('planner', 'plant', 'service', 'stream', 'sweep', 'markers', 'soak')


def run_script(name, args, timeout):
    """Run a bench script that prints one JSON object; return it (or an error dict)."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([ROOT, env.get('PYTHONPATH', '')]).rstrip(os.pathsep)
    t0 = time.monotonic()
    try:
        proc = subprocess.run([sys.executable, os.path.join(HERE, name), *args], env=env,
                              capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {'error': f'{name} exceeded {timeout} s'}
    if proc.returncode != 0:
        return {'error': f'{name} exited {proc.returncode}',
                'stderr': proc.stderr.strip().splitlines()[-12:]}
    out = json.loads(proc.stdout)
    out['elapsed_s'] = time.monotonic() - t0
    return out


def planner_section(quick):
    """
    Planner core: the lead's cases plus the extra ones, in fresh processes.

    Quick: only ``planner_cases.py --quick`` (bench_planner.py's SLSQP baselines alone
    take ~20 s, too long for the CI smoke run).
    """
    if quick:
        return {'extra': run_script('planner_cases.py', ['--quick'], 300)}
    return {'bench_planner': run_script('bench_planner.py', [], 3600),
            'extra': run_script('planner_cases.py', [], 3600)}


def memory_section(results):
    """Peak RSS per node (largest seen in any section) and of this probe process."""
    peaks = {}

    def add(name, value):
        if value:
            peaks.setdefault(name, []).append(value)
    add('gait_planner', (results.get('service') or {}).get('peak_rss_mb'))
    for name, value in ((results.get('stream') or {}).get('peak_rss_mb') or {}).items():
        add(name, value)
    for res in (results.get('plant') or {}).get('node', []):
        if res.get('n') == 18:
            add(f'plant_sim ({res.get("backend")} kernel, not in the loop)',
                res.get('peak_rss_mb'))
    for name, value in ((results.get('soak') or {}).get('peak_rss_mb') or {}).items():
        add(name, value)
    out = {name: {'peak_rss_mb': max(v), 'processes': len(v)} for name, v in peaks.items()}
    out['bench_probe'] = {'peak_rss_mb': peak_rss_mb(os.getpid()), 'processes': 1}
    return out


def main(argv=None):
    """Run the suite; exit 0 when every section ran (targets met or not)."""
    parser = argparse.ArgumentParser(description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='CI smoke version (< 1 min)')
    parser.add_argument('--soak', action='store_true', help='also the 10 minute soak')
    parser.add_argument('--soak-seconds', type=float, default=600.0)
    parser.add_argument('--sections', default=None,
                        help='comma list of: ' + ', '.join(SECTIONS) + ' (default: all but '
                        'soak; --quick: also not sweep, markers)')
    parser.add_argument('--out', default=DEFAULT_OUT, help='JSON output file')
    args = parser.parse_args(argv)
    if args.sections is None:
        skip = ('soak', 'sweep', 'markers') if args.quick else ('soak',)
        args.sections = ','.join(s for s in SECTIONS if s not in skip)
    sections = [s.strip() for s in args.sections.split(',') if s.strip()]
    if args.soak and 'soak' not in sections:
        sections.append('soak')
    unknown = [s for s in sections if s not in SECTIONS]
    if unknown:
        parser.error(f'unknown section(s): {", ".join(unknown)}')
    check_local_dds()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    started = time.monotonic()
    report = {'suite': 'rectifier_ros benchmarks', 'quick': args.quick,
              'machine': machine(), 'sections': {}}
    report['machine']['speed_probe_ms'] = speed_probe()
    results = report['sections']
    args.results = results
    failed = []
    from rosprobe import Probe
    probe = Probe()
    try:
        with ProcessGroup(root=ROOT) as group:
            for name in sections:
                t0 = time.monotonic()
                print(f'suite: {name} ...', file=sys.stderr, flush=True)
                try:
                    results[name] = run_section(name, args, group, probe)
                except Exception:  # noqa: B902 - record it, run the other sections
                    results[name] = {'error': traceback.format_exc().strip().splitlines()[-6:]}
                group.stop_all()
                if isinstance(results[name], dict):
                    results[name]['section_elapsed_s'] = round(time.monotonic() - t0, 2)
                    if results[name].get('error') or _nested_error(results[name]):
                        failed.append(name)
        results['memory'] = memory_section(results)
    finally:
        probe.close()
    from targets import evaluate, summary_lines
    report['machine_end'] = {'load_average': [round(x, 2) for x in os.getloadavg()],
                             'speed_probe_ms': speed_probe()}
    report['elapsed_s'] = round(time.monotonic() - started, 2)
    report['targets'] = evaluate(results)
    report['failed_sections'] = failed
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, 'w') as f:
        json.dump(report, f, indent=1, default=_jsonable)
        f.write('\n')
    for line in summary_lines(report):
        print(line)
    print(f'suite: JSON written to {args.out}')
    return 1 if failed else 0


def run_section(name, args, group, probe):
    """Run one section."""
    quick = args.quick
    if name == 'planner':
        return planner_section(quick)
    if name == 'plant':
        return bench_plant.run(quick, group, probe)
    if name == 'service':
        return bench_ros.service(group, probe, 20 if quick else 200)
    if name == 'stream':
        rates = (500,) if quick else (100, 250, 500, 1000)
        return bench_ros.stream(group, probe, rates, 2.0 if quick else 15.0, 1 if quick else 2)
    if name == 'sweep':
        return run_script('bench_sweep.py', ['--quick'] if quick else [], 900)
    if name == 'markers':
        return run_script('bench_markers.py', [], 300)
    if name == 'soak':
        # The better executor of this run's stream section, else the oscillator's default.
        best = (args.results.get('stream') or {}).get('best_executor') or 'events'
        return bench_ros.soak(group, probe, 30.0 if quick else args.soak_seconds, 500, best)
    raise ValueError(name)


def _nested_error(section):
    return any(isinstance(v, dict) and v.get('error') for v in section.values())


def _jsonable(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return str(value)


if __name__ == '__main__':
    sys.exit(main())
