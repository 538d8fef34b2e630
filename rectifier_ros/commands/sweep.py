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
``rectifier-gait sweep``: plan every case of a grid or a Latin hypercube, one row each.

    rectifier-gait sweep leech --grid n_links=12,18,24 --grid speed=-0.1,-0.157 \
        --out out/leech.parquet --plot out/
    rectifier-gait sweep leech --samples 200 --grid speed=-0.3:-0.05 --executor dask \
        --out out/lhs.csv
"""

import math
import time

from . import progress
from ..core.errors import RectifierValueError
from ..sweep import grid as grids
from ..sweep import report
from ..sweep import results
from ..sweep import run


def build_cases(args):
    """(index, case) pairs of the sweep described by the arguments."""
    if args.samples is not None:
        cases = grids.latin_hypercube(grids.parse_ranges(args.grid), args.samples, args.seed)
    else:
        if not args.grid:
            raise RectifierValueError('sweep needs --grid NAME=V1,V2,... or --samples N')
        cases = grids.cartesian(grids.parse_grid(args.grid))
    return list(enumerate(cases))


def _same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(
            a, bool) and not isinstance(b, bool):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


def check_resumed(rows, cases, out):
    """Refuse to resume rows whose inputs are not this sweep's case of the same number."""
    for row in rows:
        case = cases.get(row.get('case'))
        if case is None or not all(_same(row.get(run.input_column(k)), v)
                                   for k, v in case.items()):
            raise RectifierValueError(
                f'--resume: {out} holds case {row.get("case")} with other inputs than this '
                f'sweep; use the same --grid/--samples/--seed, or another --out')


def command(args, scenario, out):
    """Run the sweep; the scenario argument checks the base parameters before any case."""
    if args.workers < 1:
        raise RectifierValueError('--workers must be at least 1')
    kind, address = run.parse_executor(args.executor)
    jobs = build_cases(args)
    inputs = list(jobs[0][1]) if jobs else []
    base = dict(args.overrides)
    if args.resume:
        check_resumed(results.read_rows(args.out), dict(jobs), args.out)
    journal = results.Journal(args.out, resume=args.resume)
    done = {r['case'] for r in journal.rows}
    todo = [(i, c) for i, c in jobs if i not in done]
    bar = progress.bar(len(jobs), f'sweep {scenario.name}',
                       progress.wanted(getattr(args, 'json', False)))
    bar.update(len(jobs) - len(todo))
    client = cluster = None
    interrupted = False
    t0 = time.perf_counter()
    try:
        if kind == 'dask':
            client, cluster = run.dask_client(address, args.workers)
            rows = run.run_dask(args.scenario, base, todo, client)
        else:
            rows = run.run_local(args.scenario, base, todo, args.workers)
        for row in rows:
            journal.append(row)
            bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        wall = time.perf_counter() - t0
        bar.close()
        journal.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    table = results.write_table(args.out, journal.rows)
    if not interrupted:
        results.remove_journal(args.out)
    summary = report.summarize(journal.rows, [run.input_column(n) for n in inputs])
    figures = []
    if args.plot and not interrupted:
        figures = report.plot_sweep(journal.rows, [run.input_column(n) for n in inputs],
                                    scenario.name, args.plot)
    finished = len(journal.rows) - (len(jobs) - len(todo))
    payload = {'scenario': scenario.name, 'executor': args.executor, 'workers': args.workers,
               'out': table, 'cases_total': len(jobs), 'cases_skipped': len(jobs) - len(todo),
               'cases_run': finished, 'interrupted': interrupted, 'wall_time': wall,
               'plans_per_second': finished / wall if wall > 0 else None,
               'figures': figures, **summary}
    text = report.summary_text(summary, scenario.name)
    text += f'\n  {finished} run, {payload["cases_skipped"]} resumed, {wall:.1f} s; ' \
            f'table: {table}'
    if interrupted:
        text += ' (interrupted: --resume continues)'
    if figures:
        text += '\n  figures: ' + ', '.join(figures)
    out.emit(payload, text)
    return 130 if interrupted else 0
