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
The ``batoid-report`` subcommand: every analysis of section 4.2 for one batoid scenario.

``rectifier-gait batoid-report SCENARIO [--set NAME=VALUE] [--out DIR]
[--tip-bound 0.03] [--bench] [--json]`` prints natural modes, the basic gait,
the observed gait (4.10) and its minimum perturbation (Lemma 5), the optimal
gait of each objective at the observed and at the globally optimal
frequency, optionally the tip-bounded gait (3.2) and solver timings, and
writes the figures (:mod:`rectifier_ros.plots.batoid`) to DIR.
"""

import json
import math
import time

import numpy as np

from . import EXIT_OK
from ..core.errors import RectifierValueError
from ..models.batoid import analyses as an


def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items() if not k.startswith('theta')
                and k != 'gait'}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def benchmark(bundle, objective='power', frequency=None, frequency_range=(0.5, 100.0),
              repeats=5):
    """CPU time (s) of the model build, a fixed-frequency solve and a global search."""
    from ..models.registry import build_model
    params = bundle.info['parameters']
    t = time.process_time()
    fresh = build_model('batoid', params)
    build = time.process_time() - t
    an.reduced_bundles(fresh)
    w = frequency or (bundle.info.get('observed') or {}).get('frequency', 10.0)
    fixed = []
    for _ in range(repeats):
        t = time.process_time()
        an.optimal(fresh, objective, frequency=w)
        fixed.append(time.process_time() - t)
    t = time.process_time()
    res, _ = an.optimal(fresh, objective, frequency_range=frequency_range)
    search = time.process_time() - t
    return {'n': fresh.bilinear.n, 'objective': objective, 'build': build,
            'fixed_frequency_solve': float(np.median(fixed)), 'global_search': search,
            'evaluations': res.n_evaluations, 'clock': 'process_time, BLAS 1 thread'}


def run(scenario, out=None, tip_bound=None, tip_objective='actuation_rate', bench=False,
        objectives=an.OBJECTIVES, frequency_range=(0.3, 300.0)):
    """Run the analyses of a loaded scenario; return a JSON-able dict (figures if ``out``)."""
    bundle = scenario.bundle
    info = bundle.info
    speed = scenario.planning['speed']
    obs = info.get('observed')
    omega = obs['frequency'] if obs else (scenario.planning['frequency'] or 10.0)
    report = {'scenario': scenario.name, 'grid': info['grid'], 'n': info['n'],
              'speed': speed, 'frequency': omega, 'figures': []}
    listing, _ = an.modes(bundle, 10)
    report['modes'] = listing
    bb, bg, bmet = an.basic(dict(info['parameters']), omega)
    report['basic'] = bmet
    if obs:
        report['observed'] = an.observed_analysis(bundle, omega, speed)
    table = {}
    for obj in objectives:
        row = {}
        res, met = an.optimal(bundle, obj, frequency=omega, speed=speed)
        row['at_frequency'] = met or {'status': res.status, 'message': res.message}
        gres, gmet = an.optimal(bundle, obj, frequency_range=frequency_range, speed=speed)
        row['global'] = gmet or {'status': gres.status}
        row['global']['message'] = gres.message
        row['_gaits'] = (res.gait, gres.gait)
        table[obj] = row
    if tip_bound:
        res, met = an.bounded_optimal(bundle, tip_objective, tip_bound,
                                      frequency_range=(1.0, 100.0), speed=speed)
        report['tip_bounded'] = {'objective': tip_objective, 'bound': tip_bound, **met}
        report['_bounded_gait'] = res.gait
    if out:
        report['figures'] = _figures(bundle, bb, bg, report, table, out)
    report['optimal'] = {k: {kk: vv for kk, vv in v.items() if kk != '_gaits'}
                         for k, v in table.items()}
    report.pop('_bounded_gait', None)
    if bench:
        report['benchmark'] = benchmark(bundle)
    return _clean(report)


def _figures(bundle, bb, bg, report, table, out):
    from pathlib import Path
    from ..plots import batoid as pb
    out = Path(out)
    name = report['scenario']
    paths = [pb.mode_shapes(bundle, out / f'{name}_modes.png'),
             pb.wing_contours(bb, bg.gait.theta_hat, out / f'{name}_basic.png',
                              f'{name}: basic gait (2.8)'),
             pb.cost_vs_frequency(bundle, out / f'{name}_cost_vs_frequency.png',
                                  speed=report['speed'])]
    if 'observed' in report:
        obs = report['observed']
        paths.append(pb.wing_contours(bundle, obs['theta_observed'],
                                      out / f'{name}_observed.png', f'{name}: observed gait'))
        paths.append(pb.wing_contours(bundle, obs['gait'].theta_hat,
                                      out / f'{name}_perturbed.png',
                                      f'{name}: minimum perturbation (Lemma 5)'))
    for obj, row in table.items():
        for tag, gait in zip(('at_frequency', 'global'), row['_gaits']):
            if gait is None:
                continue
            title = f'{name}: min {obj} at {gait.omega:.3g} rad/s'
            paths.append(pb.wing_contours(bundle, gait.theta_hat,
                                          out / f'{name}_{obj}_{tag}_contours.png', title))
            paths.append(pb.gait_snapshots(bundle, gait, out / f'{name}_{obj}_{tag}_snap.png',
                                           title=title))
    if report.get('_bounded_gait') is not None:
        g = report['_bounded_gait']
        paths.append(pb.wing_contours(bundle, g.theta_hat, out / f'{name}_tip_bounded.png',
                                      f'{name}: tip-bounded gait at {g.omega:.3g} rad/s'))
    return paths


def command(args, scenario, output):
    """Run :func:`run` on a batoid scenario and print its report."""
    if scenario.family != 'batoid':
        raise RectifierValueError(f'{args.scenario} is not a batoid scenario')
    objectives = tuple(args.objectives) if args.objectives else an.OBJECTIVES
    report = run(scenario, args.out, args.tip_bound, args.tip_objective, args.bench,
                 objectives)
    output.emit(report, _text(report))
    return EXIT_OK


def _text(r):
    lines = [f"{r['scenario']} ({r['grid']}, n = {r['n']}), speed {r['speed']:g} m/s"]
    lines.append('natural frequencies [rad/s]: ' + ', '.join(
        f"{m['frequency']:.3g}{m['symmetry'][0]}" for m in r['modes']))
    b = r['basic']
    lines.append(f"basic gait: phase lag {b['phase_lag']:.2f} rad down the wing")
    if 'observed' in r:
        o, q = r['observed']['observed'], r['observed']['perturbed']
        lines.append(f"observed gait: speed {o['speed']:.3f} m/s (4.10); Lemma 5: tip "
                     f"{100 * q['tip_amplitude']:.2f} cm, lag {q['phase_lag']:.2f} rad")
    lines.append(f"{'objective':<16}{'omega':>8}{'tip cm':>8}{'lag':>7}  sym  | global: "
                 f"{'omega':>8}{'tip cm':>8}{'lag':>7}  status")
    for obj, row in r['optimal'].items():
        a, g = row['at_frequency'], row['global']

        def cell(m):
            if 'tip_amplitude' not in m:
                return f"{m.get('status', '?'):>23}"
            return (f"{m['frequency']:>8.3g}{100 * m['tip_amplitude']:>8.2f}"
                    f"{m['phase_lag']:>7.2f}")
        lines.append(f"{obj:<16}{cell(a)}  {a.get('symmetry', '')[:4]} | global: {cell(g)}  "
                     f"{g.get('status')} {g.get('symmetry', '')[:4]}")
    if 'tip_bounded' in r:
        t = r['tip_bounded']
        lines.append(f"tip-bounded {t['objective']}: omega {t['frequency']:.3g} rad/s, tip "
                     f"{100 * t['tip_amplitude']:.2f} cm, lag {t['phase_lag']:.2f} rad, "
                     f"beta {t['beta']:.3g}")
    if 'benchmark' in r:
        lines.append('benchmark (CPU s): ' + json.dumps(r['benchmark']))
    if r['figures']:
        lines.append('figures: ' + ', '.join(r['figures']))
    return '\n'.join(lines)
