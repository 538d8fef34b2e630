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

"""Summary and figure of a sweep: cost and optimal frequency against each swept parameter."""

from collections import Counter
import math
import os


def _numeric(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(
        value)


def summarize(rows, inputs):
    """JSON-able summary: status counts, the cheapest case, best cost per swept value."""
    ok = [r for r in rows if r.get('status') == 'ok' and _numeric(r.get('cost'))]
    best = min(ok, key=lambda r: r['cost'], default=None)
    per_value = {}
    for name in inputs:
        values = {}
        for r in ok:
            key = r.get(name)
            if key not in values or r['cost'] < values[key]['cost']:
                values[key] = {'cost': r['cost'], 'frequency': r['frequency'], 'case': r['case']}
        if len(values) <= 12:
            per_value[name] = [{'value': k, **v} for k, v in sorted(
                values.items(), key=lambda kv: (str(type(kv[0])), kv[0]))]
    return {'cases': len(rows), 'status_counts': dict(Counter(r.get('status') for r in rows)),
            'best': None if best is None else {k: best.get(k) for k in
                                               list(inputs) + ['case', 'frequency', 'cost']},
            'best_per_value': per_value}


def summary_text(summary, scenario):
    counts = ', '.join(f'{n} {s}' for s, n in sorted(summary['status_counts'].items()))
    lines = [f'{scenario}: {summary["cases"]} cases ({counts})']
    best = summary['best']
    if best:
        inputs = ', '.join(f'{k}={v}' for k, v in best.items()
                           if k not in ('case', 'frequency', 'cost'))
        lines.append(f'  cheapest: case {best["case"]} ({inputs}): cost {best["cost"]:.6g} '
                     f'at {best["frequency"]:.4g} rad/s')
    for name, entries in summary['best_per_value'].items():
        lines.append(f'  {name}:')
        for e in entries:
            lines.append(f'    {e["value"]!s:>12}  cost {e["cost"]:.6g}  '
                         f'frequency {e["frequency"]:.4g} rad/s')
    return '\n'.join(lines)


def plot_sweep(rows, inputs, scenario, out_dir):
    """Cost (log) and optimal frequency against each numeric swept parameter; return paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    ok = [r for r in rows if r.get('status') == 'ok' and _numeric(r.get('cost'))]
    names = [n for n in inputs if any(_numeric(r.get(n)) for r in ok)]
    if not names:
        return []
    os.makedirs(out_dir, exist_ok=True)
    fig, axes = plt.subplots(2, len(names), figsize=(3.6 * len(names), 5.6), squeeze=False)
    for k, name in enumerate(names):
        pts = [(r[name], r['cost'], r['frequency']) for r in ok if _numeric(r.get(name))]
        x, cost, freq = zip(*pts)
        axes[0, k].scatter(x, cost, s=12)
        if min(cost) > 0:
            axes[0, k].set_yscale('log')
        axes[0, k].set_ylabel('cost (cycle average)')
        axes[1, k].scatter(x, freq, s=12, color='tab:orange')
        axes[1, k].set_ylabel('optimal frequency (rad/s)')
        axes[1, k].set_xlabel(name)
    fig.suptitle(f'{scenario}: sweep of {len(rows)} cases ({len(ok)} ok)')
    fig.tight_layout()
    path = os.path.join(out_dir, f'sweep_{scenario}.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]
