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
Compiled right-hand sides and fused RK4 steps of the plants, and the machinery that builds them.

A leaf package: it imports nothing else of rectifier_ros (numpy and the
standard library only; numba and a C compiler when present).  The plants
(:mod:`rectifier_ros.core.plant`, the link chain in :mod:`rectifier_ros.models`)
hand their constants to it and get a :class:`TorqueKernel` back.

* :mod:`.backends`: which backend (``RECTIFIER_KERNEL``); :func:`build_kernel`;
* :mod:`.torque`: :class:`TorqueKernel`, one interface to a compiled pair;
* :mod:`.rk4`: the fused RK4 driver, a C template and a numba factory;
* :mod:`.bilinear_c`, :mod:`.bilinear_numba`: the bilinear rectifier (2.6);
* :mod:`.link_chain_c`, :mod:`.link_chain_numba`: the link chain (2.3), O(n);
* :mod:`.cbuild`: compile and load C with the system compiler (ctypes);
* :mod:`.cbinding`: call a compiled C pair through preallocated buffers;
* :mod:`.cache`: the private directory compiled C kernels are kept in;
* :mod:`.jit`: numba, when it is there, and its decorators;
* :mod:`.arrays`: the array layout kernels take;
* :mod:`.errors`: KernelArgumentError, KernelUnavailable.

Importing this package imports numpy only: the C build and numba are loaded
when a plant first asks for a kernel.
"""

from .arrays import as_f64
from .backends import backend_order, BACKENDS, build_kernel
from .errors import KernelArgumentError, KernelUnavailable
from .torque import TorqueKernel

__all__ = ['as_f64', 'backend_order', 'BACKENDS', 'build_kernel', 'KernelArgumentError',
           'KernelUnavailable', 'TorqueKernel']
