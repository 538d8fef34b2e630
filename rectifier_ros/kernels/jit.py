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
numba, when it is there: the decorators of the numba kernels.

numba is optional (it adds ~100 MB to a process: numba, LLVM and its typing
context).  ``RECTIFIER_NUMBA=0`` rules it out.  :func:`kernel` compiles an
entry point (``numba.njit(cache=True, nogil=True)``); :func:`inline`
registers a function that compiled code calls (compiled into each caller, so a
caller's on-disk cache holds it).  Both raise ImportError without numba: the
numba kernel modules are imported inside ``try`` (:mod:`.backends`).

Compiled code is cached on disk (next to the module, or in the user cache
directory when that is read-only; ``NUMBA_CACHE_DIR`` overrides).  Kernels may
reassociate sums and fuse multiply-adds (:data:`FASTMATH`) but make no
finite-math assumption, so a diverging state is still seen as NaN/Inf.
"""

import os

_OFF = ('0', 'false', 'no', 'off')
#: LLVM flags: reassociation and contraction (vectorized sums, FMA) but no
#: finite-math assumptions, so NaN and Inf still propagate and are detected.
FASTMATH = frozenset(('reassoc', 'contract'))


def numba_allowed():
    """Return False when ``RECTIFIER_NUMBA`` rules numba out (0, false, no, off)."""
    return os.environ.get('RECTIFIER_NUMBA', '1').strip().lower() not in _OFF


def numba_module():
    """Return the numba module, or None (not installed, or ``RECTIFIER_NUMBA=0``)."""
    if not numba_allowed():
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba


def _numba():
    numba = numba_module()
    if numba is None:
        raise ImportError('numba is not available (not installed or RECTIFIER_NUMBA=0)')
    return numba


def kernel(function):
    """
    Compile ``function`` with ``numba.njit(cache=True, nogil=True)`` and :data:`FASTMATH`.

    Raises ImportError when numba is unavailable.
    """
    return _numba().njit(cache=True, nogil=True, error_model='numpy',
                         fastmath=set(FASTMATH))(function)


def inline(function):
    """
    Register ``function`` for calls from compiled code (same flags as :func:`kernel`).

    Returns ``function`` itself (a Python function, so a closure that holds it
    pickles by name: numba's cache key of that closure is stable across
    processes).  Raises ImportError when numba is unavailable.
    """
    _numba()
    from numba.extending import register_jitable
    return register_jitable(error_model='numpy', fastmath=set(FASTMATH))(function)
