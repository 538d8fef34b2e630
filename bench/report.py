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
Markdown tables from a suite report: ``python bench/report.py [bench/results/latest.json]``.

Prints the targets next to the measurements and one detail table per section
(what ``bench/RESULTS.md`` holds above its hand-written notes on the gaps).
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def _f(value, digits=3):
    if value is None:
        return 'n/a'
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, (int, float)):
        return f'{value:.{digits}g}'
    return str(value)


def table(header, rows):
    """Return a markdown table."""
    out = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    out += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(out)


def targets(report):
    """Return the targets table."""
    mark = {True: 'met', False: '**missed**', None: 'n/a'}
    rows = [(r['target'], r['limit'], f'{_f(r["measured"], 4)} {r["unit"]}', mark[r['met']],
             r.get('note', '')) for r in report.get('targets', [])]
    return table(('target', 'limit', 'measured', 'verdict', 'details'), rows)


def planner(sec):
    """Return the planner table."""
    rows = []
    for part in ('bench_planner', 'extra'):
        for c in (sec.get(part) or {}).get('cases', []) or []:
            e, s = c.get('eig_loop') or {}, c.get('slsqp_8_starts') or {}
            rows.append((c['case'], c.get('n'), _f(1e3 * c['fixed_frequency_solve_s']),
                         _f(1e3 * c['global_search_s']), c.get('frequency_evaluations'),
                         _f(e.get('time_ratio')), _f(e.get('cost_ratio'), 6),
                         _f(s.get('time_ratio')), _f(s.get('cost_ratio'), 4),
                         s.get('starts_stalled_above_1pct', 'n/a')))
    out = table(('case', 'n', 'fixed-ω solve (ms)', 'global search (ms)', 'ω evaluations',
                 'eig loop / ours (time)', 'eig loop / ours (cost)', 'SLSQP×8 / ours (time)',
                 'SLSQP×8 / ours (cost)', 'SLSQP starts stalled > 1 %'), rows)
    checks = (sec.get('extra') or {}).get('optimum_checks') or []
    if checks:
        out += '\n\n' + table(('optimum check', 'n', 'reference', 'points', 'cost ratio',
                               'ok'), [(c['case'], c.get('n'), c.get('reference'),
                                        c.get('reference_points'), _f(c.get('cost_ratio'), 8),
                                        c.get('optimum_ok')) for c in checks])
    return out


def plant(sec):
    """Return the plant tables (in process per backend, and node)."""
    rows = []
    for r in sec.get('in_process', []):
        for b in ('numpy', 'c', 'numba'):
            if f'step_{b}_us' not in r:
                continue
            rows.append((r['n'], r['dynamics'], b, _f(r.get(f'rhs_{b}_us')),
                         _f(r[f'step_{b}_us']), _f(r[f'step_batch10_{b}_us']),
                         _f(r[f'step_servo_batch10_{b}_us']), _f(r[f'rtf_{b}']),
                         _f(r.get(f'speedup_step_batch10_{b}'))))
    out = table(('n', 'dynamics', 'backend', 'RHS (µs)', 'RK4 step, 1/call (µs)',
                 'RK4 step, 10/call (µs)', 'servo step, 10/call (µs)',
                 'real-time factor (1 step/call)', 'speed-up vs numpy (10/call)'), rows)
    load = sec.get('kernel_load') or {}
    if load:
        out += '\n\n' + table(('backend / cache', 'link chain (s)', 'bilinear (s)',
                               'RSS before (MB)', 'RSS after (MB)'),
                              [(k, _f(v.get('nonlinear_s')), _f(v.get('bilinear_s')),
                                _f(v.get('rss_before_mb')), _f(v.get('rss_after_mb')))
                               for k, v in load.items()])
    nodes = sec.get('node') or []
    if nodes:
        out += '\n\n' + table(('plant_sim node: n', 'dynamics', 'backend', 'RTF achieved',
                               'RTF capacity', 'CPU share', 'peak RSS (MB)'),
                              [(r.get('n'), r.get('dynamics'), r.get('backend'),
                                _f(r.get('rtf_achieved')), _f(r.get('rtf_capacity')),
                                _f(r.get('cpu_share')), _f(r.get('peak_rss_mb')))
                               for r in nodes])
    return out


def service(sec):
    """Return the service table."""
    lat, solve = sec.get('latency_ms') or {}, sec.get('solve_time_ms') or {}
    return table(('calls', 'round trip p50 / p99 / max (ms)', 'solver p50 (ms)',
                  'overhead p50 (ms)', 'sequential plans/s', 'pipelined plans/s (8 in flight)',
                  'planner CPU', 'peak RSS (MB)'),
                 [(sec.get('calls'), f'{_f(lat.get("p50"))} / {_f(lat.get("p99"))} / '
                   f'{_f(lat.get("max"))}', _f(solve.get('p50')), _f(sec.get('overhead_ms_p50')),
                   _f(sec.get('throughput_sequential_per_s')),
                   _f(sec.get('throughput_pipelined_per_s')), _f(sec.get('cpu_share_planner')),
                   _f(sec.get('peak_rss_mb')))])


def stream(sec):
    """Return the oscillator stream table."""
    rows = [(r['executor'], r['rate_hz_nominal'], r.get('windows'), _f(r.get('rate_hz'), 5),
             f'{_f(r.get("period_p50_ms"))} / {_f(r.get("period_p99_ms"))} / '
             f'{_f(r.get("period_max_ms"))}', _f(r.get('over_1_5x_fraction')),
             f'{_f(r.get("latency_p50_ms"))} / {_f(r.get("latency_p99_ms"))} / '
             f'{_f(r.get("latency_max_ms"))}', _f(r.get('cpu_share_oscillator')),
             _f(r.get('cpu_share_plant')), _f(r.get('plant_rtf_capacity')))
            for r in sec.get('results', [])]
    return table(('executor', 'nominal (Hz)', 'windows', 'achieved (Hz)',
                  'period p50 / p99 / max (ms)', 'periods > 1.5× nominal',
                  'stamp→receive p50 / p99 / max (ms)', 'oscillator CPU', 'plant CPU',
                  'plant RTF capacity'), rows) + \
        f'\n\nBetter executor in this run: **{sec.get("best_executor")}**.'


def memory(sec):
    """Return the memory table."""
    return table(('process', 'peak RSS (MB)', 'processes seen'),
                 [(k, _f(v.get('peak_rss_mb')), v.get('processes')) for k, v in sec.items()
                  if isinstance(v, dict)])


def soak(sec):
    """Return the soak table."""
    rows = [(w.get('t_s'), _f(w.get('rate_hz'), 5), _f(w.get('period_p99_ms')),
             _f(w.get('cpu_share_oscillator')), _f(w.get('speed_m_s')),
             _f(w.get('rss_mb_plant_sim')), _f(w.get('rss_mb_cpg_oscillator')),
             _f(w.get('rss_mb_gait_planner')), _f(w.get('load_1min')),
             w.get('plant_fault') or '')
            for w in sec.get('windows', [])]
    return table(('t (s)', 'rate (Hz)', 'period p99 (ms)', 'oscillator CPU', 'speed (m/s)',
                  'plant RSS (MB)', 'oscillator RSS (MB)', 'planner RSS (MB)', 'load (1 min)',
                  'plant fault'), rows)


def render(report):
    """Return the whole markdown text."""
    m = report.get('machine', {})
    head = (f'Machine: {m.get("cpu_model")} × {m.get("cpus")}, {m.get("platform")}, Python '
            f'{m.get("python")}, numpy {m.get("numpy")}, scipy {m.get("scipy")}, numba '
            f'{m.get("numba")}; load average {m.get("load_average")} at the start, '
            f'{report.get("machine_end", {}).get("load_average")} at the end; {m.get("time")}; '
            f'suite {report.get("elapsed_s")} s{" (quick)" if report.get("quick") else ""}.')
    probes = (m.get('speed_probe_ms'), report.get('machine_end', {}).get('speed_probe_ms'))
    if probes[0]:
        head += (f' Speed probe (ms; batched 17x17 eigvalsh / Python loop): {probes[0]} at '
                 f'the start, {probes[1]} at the end.')
    parts = [head, '### Targets', targets(report)]
    sections = report.get('sections', {})
    for name, fn in (('planner', planner), ('service', service), ('stream', stream),
                     ('plant', plant), ('memory', memory), ('soak', soak)):
        sec = sections.get(name)
        if sec and not sec.get('error'):
            parts += [f'### {name}', fn(sec)]
        elif sec:
            parts += [f'### {name}', f'error: `{sec.get("error")}`']
    return '\n\n'.join(parts) + '\n'


def main(argv=None):
    """Print the markdown of a report file."""
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else os.path.join(HERE, 'results', 'latest.json')
    with open(path) as f:
        print(render(json.load(f)), end='')
    return 0


if __name__ == '__main__':
    sys.exit(main())
