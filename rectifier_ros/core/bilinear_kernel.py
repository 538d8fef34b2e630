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
Compiled (numba) right-hand side and fused RK4 steps of the bilinear rectifier (2.6).

Same equations as :meth:`BilinearPlant.accelerations
<rectifier_ros.core.plant.BilinearPlant.accelerations>`, with
:math:`\vartheta = \theta - \eta` and :math:`\ell_k = \Lambda_k\vartheta` (the
columns of :math:`L(\vartheta)`) computed once and used twice:

.. math::

    \ddot\theta = J^{-1}\big(Bu - D\dot\theta - K\vartheta - \textstyle\sum_k v_k\ell_k\big),
    \qquad
    \dot v_a = -\big((A_0^\top\dot\theta)_a + \ell_a^\top\dot\theta
    + \textstyle\sum_b Q(\vartheta)_{ab}v_b\big)/m,

:math:`Q(\vartheta) = Q_0 + Q_1\vartheta + \vartheta^\top Q_2\vartheta`.
Importing this module raises ImportError without numba (:mod:`.jit`).
"""

import math

import numpy as np

from .jit import kernel


@kernel
def rhs(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m, x, u, out, L, r, Q, th):
    """
    Write ``dx/dt`` of (2.6) into ``out``.

    ``L`` (p, n), ``r`` (n), ``Q`` (p, p) and ``th`` (n) are scratch.
    """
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


@kernel
def rk4_run(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m, x, h, U, G, count, u_out):
    """
    Advance ``x`` in place by up to ``count`` RK4 steps; contract of the link chain's.

    See :func:`rectifier_ros.models.link_chain_kernel.rk4_run` (held or staged
    inputs ``U``, affine feedback ``G``, returns the number of finite steps).
    """
    n = Jinv.shape[0]
    p = Q0.shape[0]
    size = x.shape[0]
    ell_u = U.shape[1]
    held = U.shape[0] == 1
    feedback = G.shape[0] > 0
    L = np.empty((p, n))
    r = np.empty(n)
    Q = np.empty((p, p))
    th = np.empty(n)
    Ks = np.empty((4, size))
    xs = np.empty(size)
    us = np.empty(ell_u)
    for step in range(count):
        for stage in range(4):
            if stage == 0:
                for i in range(size):
                    xs[i] = x[i]
            else:
                a = h if stage == 3 else 0.5 * h
                for i in range(size):
                    xs[i] = x[i] + a * Ks[stage - 1, i]
            row = 0
            if not held:
                row = 2 * step + (0 if stage == 0 else (2 if stage == 3 else 1))
            for j in range(ell_u):
                e = U[row, j]
                if feedback:
                    for i in range(G.shape[1]):
                        e -= G[j, i] * xs[i]
                us[j] = e
            rhs(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m, xs, us, Ks[stage], L, r, Q, th)
        finite = True
        for i in range(size):
            xs[i] = x[i] + (h / 6.0) * (Ks[0, i] + 2.0 * (Ks[1, i] + Ks[2, i]) + Ks[3, i])
            if not math.isfinite(xs[i]):
                finite = False
        if not finite:
            return step
        for i in range(size):
            x[i] = xs[i]
        for j in range(ell_u):
            u_out[j] = us[j]
    return count
