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

"""Calls into a compiled C kernel pair through preallocated buffers (ctypes)."""

import ctypes

import numpy as np


class Binding:
    """
    Call a compiled kernel pair through preallocated buffers.

    The pair is ``rk4(handle, x, h, U, rows, G, g_rows, g_cols, count, u_out)``
    (:func:`~.rk4.c_driver`) and ``rhs(handle, x, u, out, scratch)``.
    Reading an array's address (``ndarray.ctypes.data``) costs about as much as a
    small kernel call, so the arrays the C code reads and writes live in buffers
    whose addresses are computed once; arguments are copied in and results out.
    ``keep`` holds whatever ``handle`` points into (the model struct and its
    arrays).  :meth:`parts` gives the ``(rk4_run, rhs, data)`` that
    :class:`~.torque.TorqueKernel` takes.  Not thread-safe.
    """

    def __init__(self, rk4, rhs, handle, keep, size, n_inputs, scratch_size, name):
        self._rk4, self._rhs, self._handle, self._keep = rk4, rhs, handle, keep
        self.name = name
        self.size, self.ell = int(size), int(n_inputs)
        self._x = np.zeros(self.size)
        self._u = np.zeros(self.ell)
        self._out = np.zeros(self.size)
        self._uo = np.zeros(self.ell)
        self._G = np.zeros((self.ell, self.size))
        self._S = np.zeros(max(int(scratch_size), 1))
        self._U = np.zeros((0, self.ell))
        names = ('_x', '_u', '_out', '_uo', '_G', '_S')
        self._addr = {k: getattr(self, k).ctypes.data for k in names}
        self._U_addr = 0
        self._h = ctypes.cast(handle, ctypes.c_void_p).value

    def _stage_inputs(self, U):
        rows = U.shape[0]
        if rows > self._U.shape[0]:
            self._U = np.zeros((max(rows, 2 * self._U.shape[0]), self.ell))
            self._U_addr = self._U.ctypes.data
        self._U[:rows] = U
        return rows

    def run(self, x, h, U, G, count, u_out):
        """Advance ``x`` in place (the TorqueKernel contract); return the steps taken."""
        a = self._addr
        self._x[:] = x
        self._uo[:] = u_out
        rows = self._stage_inputs(U)
        g_rows, g_cols = G.shape
        if g_rows:
            self._G[:, :g_cols] = G
            self._G[:, g_cols:] = 0.0
        done = self._rk4(self._h, a['_x'], h, self._U_addr, rows, a['_G'], g_rows, self.size,
                         count, a['_uo'])
        if done < 0:
            raise MemoryError(f'{self.name}: out of memory')
        x[:] = self._x
        u_out[:] = self._uo
        return done

    def rhs(self, x, u, out):
        """Write ``dx/dt`` at ``x``, ``u`` into ``out``."""
        a = self._addr
        self._x[:] = x
        self._u[:] = u
        self._rhs(self._h, a['_x'], a['_u'], a['_out'], a['_S'])
        out[:] = self._out

    def parts(self):
        """Return ``(rk4_run, rhs, data)`` for TorqueKernel: the unbound methods and self."""
        return Binding.run, Binding.rhs, self
