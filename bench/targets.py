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
The benchmark targets and their evaluation against a suite report.

Each target becomes ``{'target', 'limit', 'measured', 'unit', 'met'}`` where
``met`` is True, False, or None when the section did not run (or errored).
"""

MB_LIMIT = 150.0


def _cases(results):
    planner = results.get('planner') or {}
    out = {}
    for part in ('bench_planner', 'extra'):
        for case in (planner.get(part) or {}).get('cases', []) or []:
            out[case.get('case')] = case
    checks = {c.get('case'): c for c in (planner.get('extra') or {}).get('optimum_checks', [])
              or []}
    return out, checks


def _row(target, limit, measured, unit, ok, note=''):
    met = None if measured is None else bool(ok(measured))
    return {'target': target, 'limit': limit, 'measured': measured, 'unit': unit, 'met': met,
            'note': note}


def _ms(seconds):
    return None if seconds is None else 1e3 * seconds


def evaluate(results):
    """Return the list of target rows for the sections in ``results``."""
    rows = []
    cases, checks = _cases(results)
    for obj in ('power', 'torque', 'shape_rate'):
        c = cases.get(f'leech/{obj}')
        if c is None:
            continue
        rows.append(_row(f'leech global search ({obj})', '<= 10 ms',
                         _ms(c.get('global_search_s')), 'ms', lambda v: v <= 10.0))
        s = c.get('slsqp_8_starts')
        if s:
            never_worse = s.get('cost_ratio', 0) >= 1 - 1e-9
            rows.append(_row(f'leech vs 8-start SLSQP ({obj}): speed-up, cost never worse',
                             '>= 100x, cost ratio >= 1', s.get('time_ratio'), 'x',
                             lambda v: v >= 100 and never_worse,
                             f'cost ratio {s.get("cost_ratio"):.4g}, '
                             f'{s.get("starts_stalled_above_1pct")} of 8 starts stalled > 1 %'))
        e = c.get('eig_loop')
        if e:
            rows.append(_row(f'leech vs eig loop ({obj})', '>= 10x', e.get('time_ratio'), 'x',
                             lambda v: v >= 10, f'cost ratio {e.get("cost_ratio"):.6g}'))
    for name in ('link_chain_144/shape_rate', 'random_144/power'):
        c = cases.get(name)
        if c is None:
            continue
        chk = checks.get(name, {})
        note = (f'optimum confirmed by {chk.get("reference")}' if chk.get('optimum_ok') else
                f'optimum NOT confirmed: {chk.get("reference")} finds cost ratio '
                f'{chk.get("cost_ratio", float("nan")):.6f} at omega '
                f'{chk.get("reference_omega", float("nan")):.4g} (ours '
                f'{chk.get("omega", float("nan")):.4g})' if chk else
                'optimum not checked (quick)')
        rows.append(_row(f'{name} global search', '<= 0.5 s, correct optimum',
                         c.get('global_search_s'), 's',
                         lambda v, ok=chk.get('optimum_ok', True): v <= 0.5 and ok, note))
    for name, c in cases.items():
        if name and name.startswith('batoid_'):
            rows.append(_row(f'largest batoid grid ({name}, n = {c.get("n")})', '<= 2 s',
                             c.get('global_search_s'), 's', lambda v: v <= 2.0))
    svc = results.get('service') or {}
    lat = svc.get('latency_ms') or {}
    if 'service' in results:
        rows.append(_row('~/plan_gait round trip p50 (leech)', '<= 20 ms', lat.get('p50'), 'ms',
                         lambda v: v <= 20.0, f'p99 {lat.get("p99")} ms, solver p50 '
                         f'{(svc.get("solve_time_ms") or {}).get("p50")} ms'))
    rows += _stream_rows(results.get('stream'))
    rows += _plant_rows(results.get('plant'), results.get('stream'))
    rows += _sweep_rows(results.get('sweep') or {})
    markers = results.get('markers') or {}
    if markers.get('body_30hz') and markers.get('path_100_at_30hz'):
        share = markers['body_30hz']['fraction'] + markers['path_100_at_30hz']['fraction']
        rows.append(_row('body markers + 100-pose path at 30 Hz: share of plant capacity',
                         '< 10 %', 100 * share, '%', lambda v: v < 10.0,
                         f'path at 2 Hz: {100 * markers["path_100_at_2hz"]["fraction"]:.1f} %'))
    for name, m in (results.get('memory') or {}).items():
        if name == 'bench_probe' or not isinstance(m, dict):
            continue
        rows.append(_row(f'{name} peak RSS', f'<= {MB_LIMIT:g} MB', m.get('peak_rss_mb'), 'MB',
                         lambda v: v <= MB_LIMIT))
    soak = results.get('soak')
    if soak and not soak.get('error'):
        growth = max((v.get('growth_mb_per_min', 0.0) for k, v in soak.items()
                      if k.startswith('rss_mb_') and isinstance(v, dict)), default=None)
        rows.append(_row(f'soak {soak.get("seconds"):g} s: rate held '
                         f'({soak.get("rate_hz_nominal")} Hz)',
                         '>= 99.8 % of nominal in every window', soak.get('rate_hz_min'),
                         'Hz', lambda v: v >= 0.998 * soak['rate_hz_nominal'],
                         f'median {soak.get("rate_hz_median", float("nan")):.1f} Hz; RSS '
                         f'growth <= {growth or 0.0:.3g} MB/min; speed median '
                         f'{soak.get("speed_m_s_median", float("nan")):.4f} m/s, spread '
                         f'{100 * (soak.get("speed_rel_spread") or 0.0):.0f} %'))
    return rows


def _stream_rows(stream):
    rows = []
    if not stream:
        return rows
    res = {(r['executor'], r['rate_hz_nominal']): r for r in stream.get('results', [])}
    for ex in ('events', 'single'):
        r = res.get((ex, 500))
        if r:
            ok = (r.get('rate_hz', 0) >= 499 and r.get('period_p99_ms', 1e9) <= 3.0)
            rows.append(_row(f'oscillator 500 Hz ({ex}): rate, p99 <= 1.5x, CPU',
                             '>= 499 Hz, p99 <= 3 ms, <= 15 % of a core', r.get('rate_hz'),
                             'Hz', lambda v, ok=ok, r=r: ok and r.get(
                                 'cpu_share_oscillator', 1) <= 0.15,
                             f'p99 {r.get("period_p99_ms"):.3g} ms, max '
                             f'{r.get("period_max_ms"):.3g} ms, CPU '
                             f'{100 * r.get("cpu_share_oscillator", 0):.1f} %, latency p99 '
                             f'{r.get("latency_p99_ms"):.3g} ms'))
        r = res.get((ex, 1000))
        if r:
            rows.append(_row(f'oscillator 1 kHz ({ex})', '>= 990 Hz', r.get('rate_hz'), 'Hz',
                             lambda v: v >= 990.0,
                             f'p99 {r.get("period_p99_ms"):.3g} ms, CPU '
                             f'{100 * r.get("cpu_share_oscillator", 0):.1f} %'))
    return rows


def _plant_rows(plant, stream):
    rows = []
    for r in (plant or {}).get('in_process', []):
        if r.get('n') == 18 and r.get('dynamics') == 'nonlinear':
            for backend in ('c', 'numba', 'numpy'):
                if f'rtf_{backend}' not in r:
                    continue
                rows.append(_row(f'plant: nonlinear leech RK4 at 1 kHz, in process ({backend})',
                                 '>= 20x real time', r.get(f'rtf_{backend}'), 'x',
                                 lambda v: v >= 20.0,
                                 f'{r.get(f"step_{backend}_us", float("nan")):.1f} us/step, '
                                 f'RHS {r.get(f"rhs_{backend}_us", float("nan")):.1f} us'))
    for r in (plant or {}).get('node', []):
        if r.get('n') == 18 and r.get('dynamics') == 'nonlinear':
            rows.append(_row(f'plant_sim node: nonlinear leech, 1 kHz step, as fast as it can '
                             f'({r.get("backend")})', '>= 20x real time', r.get('rtf_achieved'),
                             'x', lambda v: v >= 20.0,
                             f'capacity {r.get("rtf_capacity", float("nan")):.1f}x, peak RSS '
                             f'{r.get("peak_rss_mb") or float("nan"):.0f} MB'))
    for r in (stream or {}).get('results', []):
        if r.get('plant_rtf_capacity') is not None and r['rate_hz_nominal'] == 500:
            row = _row(f'plant_sim in the loop (500 Hz commands, {r["executor"]} oscillator):'
                       ' real-time capacity', 'no target (servo + messages included)',
                       r.get('plant_rtf_capacity'), 'x', lambda v: True,
                       f'CPU {100 * r.get("cpu_share_plant", 0):.0f} % of a core at 1x')
            row['met'] = None
            rows.append(row)
    return rows


def _sweep_rows(sweep):
    """Targets of ``rectifier-gait sweep`` (bench_sweep.py): throughput and scaling."""
    leech = sweep.get('leech')
    if not leech or sweep.get('error'):
        return []
    one = (leech.get('local_1') or {}).get('per_worker')
    rows = [_row('leech sweep throughput per worker (local, 1 worker)', '>= 100 plans/s', one,
                 'plans/s', lambda v: v >= 100.0),
            _row('leech sweep: 2 local workers vs 1', '>= 1.8x', leech.get('speedup_2_vs_1'),
                 'x', lambda v: v >= 1.8, f'load {sweep.get("machine", {}).get("load_average")}')]
    if leech.get('dask_vs_local_2') is not None:
        rows.append(_row('leech sweep: Dask LocalCluster (2 workers) vs local pool (2)',
                         'within 20 %', leech['dask_vs_local_2'], 'x', lambda v: v >= 0.8))
    return rows


def summary_lines(report):
    """Human summary: machine, load, each target with its measurement."""
    m = report.get('machine', {})
    lines = [f'suite: {m.get("cpu_model")} x{m.get("cpus")}, load {m.get("load_average")} -> '
             f'{report.get("machine_end", {}).get("load_average")}, numba {m.get("numba")}, '
             f'{report.get("elapsed_s")} s{" (quick)" if report.get("quick") else ""}']
    for row in report.get('targets', []):
        mark = {True: 'ok  ', False: 'MISS', None: 'n/a '}[row['met']]
        value = row['measured']
        text = 'n/a' if value is None else (f'{value:.4g}' if isinstance(value, float)
                                            else str(value))
        note = f'  ({row["note"]})' if row.get('note') else ''
        lines.append(f'  {mark} {row["target"]}: {text} {row["unit"]} [{row["limit"]}]{note}')
    for name in report.get('failed_sections', []):
        lines.append(f'  FAILED section {name}: see its "error" in the JSON')
    return lines
