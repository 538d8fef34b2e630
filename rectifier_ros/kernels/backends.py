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
Which compiled backend a plant's kernel comes from, and building it.

A plant's fused RK4 kernel exists in two compiled forms of the same algorithm:
C (built with the system compiler, :mod:`.cbuild`; adds ~1 MB to a process)
and numba (:mod:`.jit`; adds ~100 MB).  :func:`backend_order` says which to
try: ``RECTIFIER_KERNEL`` = ``auto`` (default: C, then numba), ``c``,
``numba`` or ``numpy`` (none: the plant integrates in numpy, the same
equations).  ``RECTIFIER_NUMBA=0`` also rules numba out.  The plants import
their kernel modules only inside the builders they give :func:`build_kernel`,
so a process that never steps a plant (the planner) never builds or imports them.
"""

import os
import time

from .errors import KernelArgumentError
from .jit import numba_allowed
from .torque import TorqueKernel

#: Values of ``RECTIFIER_KERNEL`` and the backends each tries, in order.
BACKENDS = {'auto': ('c', 'numba'), 'c': ('c',), 'numba': ('numba',), 'numpy': ()}


def backend_order(requested=None):
    """
    Return the compiled backends to try, in order, for ``requested`` (default: the env).

    ``requested`` is a key of :data:`BACKENDS`; None reads ``RECTIFIER_KERNEL``
    (``auto`` when unset).  An unknown value raises KernelArgumentError naming it.
    """
    name = requested or os.environ.get('RECTIFIER_KERNEL', 'auto').strip().lower() or 'auto'
    if name not in BACKENDS:
        raise KernelArgumentError(
            f'RECTIFIER_KERNEL must be one of {", ".join(BACKENDS)}, got {name!r}')
    order = BACKENDS[name]
    if not numba_allowed():
        order = tuple(b for b in order if b != 'numba')
    return order


def build_kernel(builders, size, n_inputs, backend=None):
    """
    Return ``(TorqueKernel or None, problems)`` from the first backend that builds.

    ``builders`` maps ``'c'`` / ``'numba'`` to a function returning ``(rk4_run,
    rhs, data)`` (the :class:`~.torque.TorqueKernel` contract), raising
    ImportError when its backend is unavailable; the order comes from
    :func:`backend_order` (``backend``: one of its keys, default the
    ``RECTIFIER_KERNEL`` environment).  ``problems`` lists why each backend
    tried before failed.
    """
    problems = []
    for name in backend_order(backend):
        start = time.perf_counter()
        try:
            parts = builders[name]()
        except ImportError as exc:
            problems.append(f'{name}: {exc}')
            continue
        kern = TorqueKernel(*parts, size, n_inputs, backend=name)
        kern.compile_seconds = time.perf_counter() - start
        return kern, problems
    return None, problems
