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
Optional numba compilation of the plants' fused RK4 kernels.

numba is optional.  :func:`numba_module` returns it, or ``None`` when it is not
importable or ``RECTIFIER_NUMBA=0`` (then every plant integrates in numpy, the
same equations, about 5-10x slower at n = 18).  Kernel modules decorate with
:func:`kernel` and are imported lazily by the plants, so a process that never
steps a plant (the planner) never imports numba.

Compiled code is cached on disk (``cache=True``: next to the module, or in the
user cache directory when that is read-only; ``NUMBA_CACHE_DIR`` overrides).
Kernels may reassociate sums and fuse multiply-adds (:data:`FASTMATH`) but
make no finite-math assumption, so a diverging state is still seen as NaN/Inf.
"""

import os

_OFF = ('0', 'false', 'no', 'off')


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
