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

"""Shared helpers of the benchmark suite: timing, statistics, machine facts, local DDS."""

import os
import platform
import statistics
import time

import numpy as np
from rectifier_ros.testing import dds

#: The source tree the benchmarks run from (node processes start from it).
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def check_local_dds():
    """
    Complete the environment of a run (rectifier_ros.testing.dds); refuse non-local DDS.

    Missing variables get the values of ``scripts/env.sh``; values that would let DDS leave
    the machine raise ``RuntimeError``.
    """
    dds.run_environment(os.environ)
    dds.require_local(os.environ)


def machine():
    """Facts about the machine and the moment the figures come from (load included)."""
    info = {'platform': platform.platform(), 'python': platform.python_version(),
            'cpus': os.cpu_count(), 'cpu_model': _cpu_model(),
            'load_average': [round(x, 2) for x in os.getloadavg()],
            'numpy': np.__version__,
            'openblas_threads': os.environ.get('OPENBLAS_NUM_THREADS'),
            'ros_domain_id': os.environ.get('ROS_DOMAIN_ID'),
            'time': time.strftime('%Y-%m-%dT%H:%M:%S%z')}
    try:
        import scipy
        info['scipy'] = scipy.__version__
    except ImportError:
        pass
    from rectifier_ros.kernels.jit import numba_module
    numba = numba_module()
    info['numba'] = None if numba is None else numba.__version__
    return info


def speed_probe(repeat=7):
    """
    Time a fixed workload (ms, median of ``repeat``): the VM's speed drifts ~2x in a day.

    ``eig``: a batched Hermitian eigenproblem of the leech's size (41 complex 17 x 17
    matrices, the planner's grid pass); ``python``: an interpreter loop (per-call
    overhead).  Taken at the start and the end of a run, it says how a run's absolute
    figures compare with another's.
    """
    rng = np.random.default_rng(0)
    a = rng.standard_normal((41, 17, 17)) + 1j * rng.standard_normal((41, 17, 17))
    a = a + np.conj(np.swapaxes(a, 1, 2))

    def eig():
        for _ in range(20):
            np.linalg.eigvalsh(a)

    def python():
        total = 0
        for i in range(200_000):
            total += i % 7
        return total

    return {name: round(1e3 * median_of(fn, repeat)[0], 3)
            for name, fn in (('eig', eig), ('python', python))}


def _cpu_model():
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def per_call(fn, calls, repeat):
    """Median over ``repeat`` runs of the mean wall time of one of ``calls`` calls (s)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def median_of(fn, repeat):
    """Median over ``repeat`` runs of the wall time of ``fn()`` (s), and its last result."""
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def distribution(values, scale=1.0, digits=4):
    """p50 / p99 / max / mean of ``values`` times ``scale`` (None when empty)."""
    v = np.asarray(values, dtype=float) * scale
    if v.size == 0:
        return None
    return {'p50': round(float(np.percentile(v, 50)), digits),
            'p99': round(float(np.percentile(v, 99)), digits),
            'max': round(float(np.max(v)), digits),
            'mean': round(float(np.mean(v)), digits), 'count': int(v.size)}


def median_dict(runs):
    """Key-wise median of a list of flat dicts of numbers (other values from the first run)."""
    if not runs:
        return {}
    out = {}
    for key, first in runs[0].items():
        vals = [r.get(key) for r in runs]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[key] = statistics.median(vals)
        else:
            out[key] = first
    return out
