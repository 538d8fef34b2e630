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
Evaluate sweep cases: one plan per case, in this process, a local process pool or Dask.

Every executor runs the same :func:`evaluate_case` on the same inputs, so their rows agree
(up to ``solve_time``).  A case that cannot be planned becomes a row with its status and
message; nothing a case does stops the sweep.  Workers pin BLAS to one thread.
"""

import concurrent.futures
import contextlib
import dataclasses
import json
import math
import multiprocessing
import os
import signal
import threading
import time

import numpy as np

from .batches import batched, BatchSizer
from ..core.errors import RectifierValueError

#: Output columns of a row, after the case's inputs.
OUTPUT_COLUMNS = ('case', 'status', 'message', 'objective', 'frequency', 'period', 'cost',
                  'speed_target', 'speed_predicted', 'phase_lag', 'amplitude_max',
                  'amplitudes', 'solve_time')
#: Models kept per worker (a sweep over planning parameters rebuilds no model).
MODEL_CACHE_SIZE = 8

_MODELS = {}
_PINNED = []


def pin_blas():
    """Limit this process's BLAS / OpenMP pools to one thread (once per process)."""
    if not _PINNED:
        for name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
            os.environ[name] = '1'
        from ..core.threads import limit_blas_threads
        limit_blas_threads(1)
        _PINNED.append(True)


@contextlib.contextmanager
def workers_ignore_sigint():
    """
    Start worker processes with SIGINT ignored: Ctrl-C reaches only this process.

    A terminal sends SIGINT to the whole process group; the sweep stops its workers itself
    (and keeps the finished rows), so the workers must not die printing tracebacks.  The
    ignored disposition is inherited by the processes started inside the block.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def prepare_worker():
    """Pin BLAS and import the planning code, so that a worker's first case is not slower."""
    pin_blas()
    from .. import scenarios  # noqa: F401
    from ..core import solver  # noqa: F401


def input_column(name):
    """Column of a swept input: its name, or ``NAME_set`` where an output has that name."""
    return f'{name}_set' if name in OUTPUT_COLUMNS else name


def _scenario(scenario, overrides):
    from ..scenarios import load_scenario
    loaded = load_scenario(scenario, overrides)
    key = (loaded.family, json.dumps(loaded.model_parameters, sort_keys=True, default=repr))
    bundle = _MODELS.get(key)
    if bundle is None:
        bundle = loaded.bundle
        if len(_MODELS) >= MODEL_CACHE_SIZE:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[key] = bundle
    return dataclasses.replace(loaded, _bundle=bundle)


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else float('nan')


def evaluate_case(scenario, base_overrides, case, index):
    """
    Plan one case; return its row (a flat dict of JSON-able scalars).

    ``scenario`` is a shipped name or a file, ``base_overrides`` the sweep's fixed
    ``--set`` values and ``case`` the swept values (they win).  ``solve_time`` is the wall
    time of the case in its worker, model build included.
    """
    pin_blas()
    row = {input_column(k): v for k, v in case.items()}
    row.update(dict.fromkeys(OUTPUT_COLUMNS))
    row['case'] = int(index)
    t0 = time.perf_counter()
    try:
        loaded = _scenario(scenario, {**base_overrides, **case})
        result = loaded.plan()
        summary = result.summary()
        row['status'], row['message'] = summary['status'], summary['message']
        row['objective'] = loaded.planning['objective']
        row['speed_target'] = _finite(loaded.planning['speed'])
        if result.gait is not None:
            amps = np.abs(result.gait.phi_hat)
            row.update(frequency=_finite(summary['frequency']),
                       period=_finite(summary['period']), cost=_finite(summary['cost']),
                       speed_predicted=_finite(summary['speed_predicted']),
                       phase_lag=_finite(summary['phase_lag']),
                       amplitude_max=_finite(amps.max()),
                       amplitudes=json.dumps([round(float(a), 12) for a in amps]))
    except RectifierValueError as exc:
        row['status'], row['message'] = 'invalid', str(exc)
    except Exception as exc:  # noqa: B902 - a failed case is a row, never a crashed sweep
        row['status'], row['message'] = 'error', f'{type(exc).__name__}: {exc}'
    row['solve_time'] = time.perf_counter() - t0
    return row


def parse_executor(spec):
    """``local`` -> ('local', None); ``dask`` / ``dask://HOST:PORT`` -> ('dask', address)."""
    spec = (spec or 'local').strip()
    if spec == 'local':
        return 'local', None
    if spec == 'dask':
        return 'dask', None
    if spec.startswith('dask://'):
        address = spec[len('dask://'):]
        if not address:
            raise RectifierValueError('--executor dask:// needs a scheduler address')
        return 'dask', 'tcp://' + address if '://' not in address else address
    raise RectifierValueError(
        f'--executor must be local, dask or dask://SCHEDULER, got {spec!r}')


def run_inline(scenario, base_overrides, jobs):
    """Evaluate ``jobs`` ((index, case) pairs) in this process; yield rows in order."""
    for index, case in jobs:
        yield evaluate_case(scenario, base_overrides, case, index)


def evaluate_batch(scenario, base_overrides, jobs):
    """Rows of ``jobs`` ((index, case) pairs) in order: one executor task (see batches)."""
    return [evaluate_case(scenario, base_overrides, case, index) for index, case in jobs]


class LocalPool:
    """A pool of ``workers`` spawned processes (BLAS pinned), reusable across sweeps."""

    def __init__(self, workers):
        self.workers = int(workers)
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context('spawn'),
            initializer=prepare_worker)

    def rows(self, scenario, base_overrides, jobs):
        """Evaluate ``jobs`` ((index, case) pairs) in batches; yield rows as they finish."""
        sizer = BatchSizer(self.workers)
        queue = batched(list(jobs), sizer)
        pending = set()

        def submit():
            batch = next(queue, None)
            if batch is not None:
                pending.add(self._pool.submit(evaluate_batch, scenario, base_overrides, batch))
            return batch is not None

        with workers_ignore_sigint():  # the first submissions start the processes
            while len(pending) < 2 * self.workers and submit():
                pass
        try:
            while pending:
                done, pending = concurrent.futures.wait(
                    pending, return_when=concurrent.futures.FIRST_COMPLETED)
                for future in done:
                    rows = future.result()
                    sizer.observe(rows)
                    yield from rows
                    submit()
        finally:
            for future in pending:
                future.cancel()

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def run_local(scenario, base_overrides, jobs, workers):
    """Evaluate on a new pool of ``workers`` processes; yield rows as they finish."""
    jobs = list(jobs)
    if not jobs:
        return
    with LocalPool(workers) as pool:
        yield from pool.rows(scenario, base_overrides, jobs)


def dask_client(address=None, workers=2):
    """Connect a distributed Client to ``address``, or to a new LocalCluster of ``workers``."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise RectifierValueError(
            "the dask executor needs the optional extra: pip install 'rectifier_ros[dask]'"
        ) from None
    if address:
        client, cluster = Client(address), None
    else:
        with workers_ignore_sigint():
            cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   env={'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1'})
        client = Client(cluster)
        client.wait_for_workers(int(workers))
    client.run(prepare_worker)
    return client, cluster


def run_dask(scenario, base_overrides, jobs, client):
    """Evaluate on a Dask ``client`` in batches; yield rows as they finish."""
    from distributed import as_completed
    jobs = list(jobs)
    if not jobs:
        return
    workers = max(1, sum(client.nthreads().values()))
    sizer = BatchSizer(workers)
    queue = batched(jobs, sizer)
    live = set()

    def submit():
        batch = next(queue, None)
        if batch is None:
            return None
        future = client.submit(evaluate_batch, scenario, base_overrides, batch, pure=False)
        live.add(future)
        return future

    first = [f for f in (submit() for _ in range(2 * workers)) if f is not None]
    finished = as_completed(first)
    try:
        for future in finished:
            live.discard(future)
            rows = future.result()
            sizer.observe(rows)
            yield from rows
            more = submit()
            if more is not None:
                finished.add(more)
    finally:
        client.cancel([f for f in live if not f.done()])
