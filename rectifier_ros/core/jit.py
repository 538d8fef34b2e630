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
Compiled kernels of the plants: which backend, and optional numba compilation.

A plant's fused RK4 kernel exists in two compiled forms with the same
algorithm: C (built with the system compiler, :mod:`.cbuild`; adds ~1 MB to a
process) and numba (adds ~100 MB: numba, LLVM and its typing context).
:func:`backend_order` says which to try: ``RECTIFIER_KERNEL`` = ``auto``
(default: C, then numba), ``c``, ``numba`` or ``numpy`` (none: every plant
integrates in numpy, the same equations, 5-10x slower at n = 18).
``RECTIFIER_NUMBA=0`` also rules numba out.  Kernel modules are imported
lazily by the plants, so a process that never steps a plant (the planner)
never builds or imports them.

:func:`numba_module` returns numba, or ``None`` when it is not importable or
ruled out; numba kernel modules decorate with :func:`kernel`.

Compiled code is cached on disk (``cache=True``: next to the module, or in the
user cache directory when that is read-only; ``NUMBA_CACHE_DIR`` overrides).
Kernels may reassociate sums and fuse multiply-adds (:data:`FASTMATH`) but
make no finite-math assumption, so a diverging state is still seen as NaN/Inf.
"""

import os

from .errors import InvalidArgumentError

_OFF = ('0', 'false', 'no', 'off')
#: Values of ``RECTIFIER_KERNEL`` and the backends each tries, in order.
BACKENDS = {'auto': ('c', 'numba'), 'c': ('c',), 'numba': ('numba',), 'numpy': ()}


def backend_order(requested=None):
    """
    Return the compiled backends to try, in order, for ``requested`` (default: the env).

    ``requested`` is a key of :data:`BACKENDS`; None reads ``RECTIFIER_KERNEL``
    (``auto`` when unset).  An unknown value raises InvalidArgumentError naming it.
    """
    name = requested or os.environ.get('RECTIFIER_KERNEL', 'auto').strip().lower() or 'auto'
    if name not in BACKENDS:
        raise InvalidArgumentError(
            f'RECTIFIER_KERNEL must be one of {", ".join(BACKENDS)}, got {name!r}')
    order = BACKENDS[name]
    if os.environ.get('RECTIFIER_NUMBA', '1').strip().lower() in _OFF:
        order = tuple(b for b in order if b != 'numba')
    return order


def numba_module():
    """Return the numba module, or None (not installed, or ``RECTIFIER_NUMBA=0``)."""
    if os.environ.get('RECTIFIER_NUMBA', '1').strip().lower() in _OFF:
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba


#: LLVM flags: reassociation and contraction (vectorized sums, FMA) but no
#: finite-math assumptions, so NaN and Inf still propagate and are detected.
FASTMATH = frozenset(('reassoc', 'contract'))


def kernel(function):
    """
    Compile ``function`` with ``numba.njit(cache=True, nogil=True)`` and :data:`FASTMATH`.

    Raises ImportError when numba is unavailable: kernel modules are imported
    inside ``try`` by the plants, which then fall back to numpy.
    """
    numba = numba_module()
    if numba is None:
        raise ImportError('numba is not available (not installed or RECTIFIER_NUMBA=0)')
    return numba.njit(cache=True, nogil=True, error_model='numpy',
                      fastmath=set(FASTMATH))(function)
