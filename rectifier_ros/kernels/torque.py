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

"""A plant's compiled right-hand side and fused RK4 steps in torque mode, behind one interface."""

import time

import numpy as np

from .arrays import as_f64, is_f64
from .errors import KernelArgumentError


class TorqueKernel:
    """
    Compiled right-hand side and fused RK4 steps of one plant in torque mode.

    Binds a plant's kernel ``data`` (its constants and scratch: a tuple for
    numba, a :class:`~.cbinding.Binding` for C; :attr:`backend`) to two
    compiled functions with the contract of the RK4 drivers (:mod:`.rk4`):
    ``rk4_run(data, x, h, U, G, count, u_out) -> steps taken`` and
    ``rhs(data, x, u, out)``.  Construction compiles both (or loads them from
    the on-disk cache) by a warm-up call; :attr:`compile_seconds` is how long
    that took (with the C build, when :func:`~.backends.build_kernel` made it).
    Instances are not thread-safe (the right-hand side's scratch is shared).
    """

    def __init__(self, rk4_run, rhs, data, size, n_inputs, backend='numba'):
        self._run = rk4_run
        self._rhs = rhs
        self._data = data
        self.size = int(size)
        self.n_inputs = int(n_inputs)
        self.backend = str(backend)
        #: A (0, size) gain: no state feedback.
        self.no_feedback = np.zeros((0, self.size))
        start = time.perf_counter()
        x = np.zeros(self.size)
        self.rhs(x, np.zeros(self.n_inputs))
        self.run(x, 1e-3, np.zeros((1, self.n_inputs)), self.no_feedback, 0,
                 np.zeros(self.n_inputs))
        self.compile_seconds = time.perf_counter() - start

    def rhs(self, x, u):
        """Return ``dx/dt`` (a new array) at state ``x`` under input ``u``."""
        x, u = as_f64(x), as_f64(u)
        if x.shape != (self.size,) or u.shape != (self.n_inputs,):
            raise KernelArgumentError(f'kernel rhs: x must be ({self.size},) and u '
                                      f'({self.n_inputs},), got {x.shape} and {u.shape}')
        out = np.empty(self.size)
        self._rhs(self._data, x, u, out)
        return out

    def run(self, x, h, U, G, count, u_out):
        """
        Advance ``x`` (float64, C-contiguous, writeable) in place; see the class docstring.

        ``U`` is (1, l) (held) or (2 count + 1, l) (inputs at t, t + h/2, t + h,
        ...), ``G`` (l, m) with ``u = U[row] - G @ x[:m]`` or :attr:`no_feedback`;
        ``u_out`` (l,) receives the last stage's input.  Returns the number of
        steps taken (fewer than ``count`` if the next state was not finite).
        Shapes are checked (the compiled code trusts them).
        """
        count = int(count)
        ell = self.n_inputs
        if not (is_f64(x, (self.size,)) and is_f64(u_out, (ell,)) and is_f64(U) and is_f64(G)
                and U.shape[1] == ell and U.shape[0] in (1, 2 * count + 1)
                and (G.shape[0] == 0 or (G.shape[0] == ell and G.shape[1] <= self.size))):
            raise KernelArgumentError(
                f'kernel run: x ({self.size},), U (1 or 2 count + 1, {ell}), G (0 or {ell}, '
                f'<= {self.size}), u_out ({ell},) float64 C-contiguous writeable; got '
                f'{np.shape(x)}, {np.shape(U)}, {np.shape(G)}, {np.shape(u_out)}')
        return int(self._run(self._data, x, float(h), U, G, count, u_out))
