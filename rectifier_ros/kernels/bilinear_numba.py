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

r"""
The bilinear rectifier's (2.6) right-hand side and fused RK4 steps, compiled with numba.

Same equations as ``BilinearPlant.accelerations`` (:mod:`rectifier_ros.core.plant`),
with :math:`\vartheta = \theta - \eta` and :math:`\ell_k = \Lambda_k\vartheta`
(the columns of :math:`L(\vartheta)`) computed once and used twice:

.. math::

    \ddot\theta = J^{-1}\big(Bu - D\dot\theta - K\vartheta - \textstyle\sum_k v_k\ell_k\big),
    \qquad
    \dot v_a = -\big((A_0^\top\dot\theta)_a + \ell_a^\top\dot\theta
    + \textstyle\sum_b Q(\vartheta)_{ab}v_b\big)/m,

:math:`Q(\vartheta) = Q_0 + Q_1\vartheta + \vartheta^\top Q_2\vartheta`.
The kernel data is the tuple ``(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m, L,
r, Q, th)``: the model's arrays and mass, then scratch ``L`` (p, n), ``r``
(n), ``Q`` (p, p), ``th`` (n) (:func:`make_kernel`).  The RK4 steps are the
driver of :mod:`.rk4`.  Importing this module raises ImportError without
numba (:mod:`.jit`).
"""

import numpy as np

from .arrays import as_f64
from .jit import inline, kernel
from .rk4 import numba_driver


@inline
def _rhs(data, x, u, out):
    """Write ``dx/dt`` of (2.6) into ``out`` (``data`` as in the module docstring)."""
    Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m, L, r, Q, th = data
    n = Jinv.shape[0]
    p = Q0.shape[0]
    ell = B.shape[1]
    v0 = 2 * n + p
    for j in range(n):
        th[j] = x[j] - eta[j]
    for k in range(p):
        for i in range(n):
            e = 0.0
            for j in range(n):
                e += Lam[k, i, j] * th[j]
            L[k, i] = e
    for i in range(n):
        e = 0.0
        for j in range(ell):
            e += B[i, j] * u[j]
        for j in range(n):
            e -= D[i, j] * x[n + j] + K[i, j] * th[j]
        for k in range(p):
            e -= L[k, i] * x[v0 + k]
        r[i] = e
    for i in range(n):
        e = 0.0
        for j in range(n):
            e += Jinv[i, j] * r[j]
        out[n + i] = e
        out[i] = x[n + i]
    for a in range(p):
        for b in range(p):
            e = Q0[a, b]
            for i in range(n):
                f = Q1[a, b, i]
                for j in range(n):
                    f += Q2[a, b, i, j] * th[j]
                e += f * th[i]
            Q[a, b] = e
    for a in range(p):
        e = 0.0
        for i in range(n):
            e += (A0[i, a] + L[a, i]) * x[n + i]
        for b in range(p):
            e += Q[a, b] * x[v0 + b]
        out[2 * n + a] = x[v0 + a]
        out[v0 + a] = -e / m


#: ``rhs(data, x, u, out)``: dx/dt of (2.6), callable from Python.
rhs = kernel(_rhs)
#: ``rk4_run(data, x, h, U, G, count, u_out)``: the fused RK4 steps (:mod:`.rk4`).
rk4_run = numba_driver(_rhs)


def make_kernel(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m):
    """
    Return ``(rk4_run, rhs, data)`` for ``TorqueKernel`` (the C form takes the same arguments).

    ``Jinv`` is :math:`J^{-1}` (n, n), ``Lam`` (p, n, n), ``Q1`` (p, p, n), ``Q2``
    (p, p, n, n), the rest as in the model; ``m`` the mass.
    """
    arrays = tuple(as_f64(a) for a in (Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta))
    n, p = arrays[0].shape[0], arrays[6].shape[0]
    scratch = (np.zeros((p, n)), np.zeros(n), np.zeros((p, p)), np.zeros(n))
    return rk4_run, rhs, arrays + (float(m),) + scratch
