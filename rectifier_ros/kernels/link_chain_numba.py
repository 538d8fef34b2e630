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
The nonlinear link chain's O(n) right-hand side and fused RK4 steps, compiled with numba.

The equations are those of ``LinkChainPlant.rhs_torque`` (:mod:`rectifier_ros.models`;
(2.3) with appendix 6.2 and the drag (3.11)); with :math:`z = e^{j\theta}`,
:math:`q = z\circ\dot\theta`,

.. math::

    \dot Z = -jFq + (v_x + jv_y), \quad b = \bar z\circ\dot Z, \quad
    f = z\circ(c_t\Re b + jc_n\Im b), \quad
    a + jb' = F^\top(f + MF(z\circ\dot\theta^2)),

    J(\theta)\ddot\theta = [-K,\ -(D + C_nL^2/3),\ B_a][\theta; \dot\theta; u]
    - (\sin\theta\circ a - \cos\theta\circ b'), \qquad m\dot v = -\textstyle\sum_i f_i,

using :math:`H = F^\top MF` (since :math:`F = M^{-1}BP^{-1}A^\top L`,
:math:`P = B^\top M^{-1}B`).  Nothing dense is formed; every product is a
sweep along the chain:

* :math:`Fq = -\Pi Y` with :math:`Y_1 = 0`, :math:`Y_{k+1} = Y_k + \ell_kq_k +
  \ell_{k+1}q_{k+1}` (the joint constraints of appendix 6.2) and
  :math:`\Pi = I - em^\top/m` (centre of mass at w), so
  :math:`F^\top g = -LAS^\top(g - m\,e^\top g/m)` with suffix sums :math:`S^\top`;
* :math:`J(\theta) = J_o + U\,\mathrm{diag}(P, P)^{-1}U^\top` with
  :math:`U = [\cos\theta\circ LA,\ \sin\theta\circ LA]`, so by the Woodbury identity
  :math:`J^{-1}r = J_o^{-1}(r - Uy)`, :math:`(\mathrm{diag}(P,P) + U^\top J_o^{-1}U)y
  = U^\top J_o^{-1}r`, a block-tridiagonal SPD system (2 x 2 blocks, one per
  joint) solved by block elimination.

Cost per right-hand side is linear in n.  The kernel data is the tuple
``(mass, ell, jo, ct, cn, lin_ptr, lin_idx, lin_val, m, W)`` (:func:`make_kernel`;
``W`` is (:data:`WORK_ROWS`, n) scratch); the RK4 steps are the driver of
:mod:`.rk4`.  Importing this module raises ImportError without numba (:mod:`.jit`).
"""

import math

import numpy as np

from .arrays import as_f64
from .jit import inline, kernel
from .rk4 import numba_driver

#: Rows of the scratch array (n columns each) used by :func:`rhs`.
WORK_ROWS = 24
(_C, _S, _QR, _QI, _FR, _FI, _CR, _CI, _TR, _TI, _AR, _AI, _R, _RHO,
 _D11, _D12, _D22, _G1, _G2, _Y1, _Y2, _E11, _E12, _E22) = range(WORK_ROWS)


@kernel
def f_apply(mass, ell, m, qr, qi, outr, outi):
    """Write ``F q`` (complex ``q = qr + j qi``) into ``outr + j outi`` by a sweep."""
    n = mass.shape[0]
    yr = 0.0
    yi = 0.0
    outr[0] = 0.0
    outi[0] = 0.0
    for k in range(n - 1):
        yr += ell[k] * qr[k] + ell[k + 1] * qr[k + 1]
        yi += ell[k] * qi[k] + ell[k + 1] * qi[k + 1]
        outr[k + 1] = yr
        outi[k + 1] = yi
    sr = 0.0
    si = 0.0
    for k in range(n):
        sr += mass[k] * outr[k]
        si += mass[k] * outi[k]
    sr /= m
    si /= m
    for k in range(n):
        outr[k] = sr - outr[k]
        outi[k] = si - outi[k]


@kernel
def ft_apply(mass, ell, m, gr, gi, outr, outi):
    """Write ``F^T g`` (complex) into ``outr + j outi`` by a sweep (suffix sums)."""
    n = mass.shape[0]
    sr = 0.0
    si = 0.0
    for k in range(n):
        sr += gr[k]
        si += gi[k]
    sr /= m
    si /= m
    # h = g - mass (e^T g) / m, p_i = sum_{k > i} h_k (p_{n-1} = 0), p_{i-1} = h_i + p_i,
    # out_i = -ell_i (p_{i-1} + p_i) with p_{-1} = 0.
    pr = 0.0
    pi = 0.0
    for i in range(n - 1, -1, -1):
        hr = gr[i] - mass[i] * sr
        hi = gi[i] - mass[i] * si
        left_r = hr + pr if i > 0 else 0.0
        left_i = hi + pi if i > 0 else 0.0
        outr[i] = -ell[i] * (left_r + pr)
        outi[i] = -ell[i] * (left_i + pi)
        pr += hr
        pi += hi


@kernel
def solve_inertia(mass, ell, jo, c, s, r, out, W):
    """
    Solve ``J(theta) out = r`` in O(n) (Woodbury + block-tridiagonal elimination).

    Returns False (``out`` untouched) if a pivot block is not positive definite.
    """
    n = mass.shape[0]
    rho = W[_RHO]
    d11, d12, d22 = W[_D11], W[_D12], W[_D22]
    g1, g2, y1, y2 = W[_G1], W[_G2], W[_Y1], W[_Y2]
    e11, e12, e22 = W[_E11], W[_E12], W[_E22]
    for i in range(n):
        rho[i] = r[i] / jo[i]
    nb = n - 1
    # Blocks: A_kk = P_kk I + sum_{i=k,k+1} l_i^2/Jo_i [c c, c s; c s, s s], E_k = A_k,k+1.
    for k in range(nb):
        a11 = 1.0 / mass[k] + 1.0 / mass[k + 1]
        a22 = a11
        a12 = 0.0
        b1 = 0.0
        b2 = 0.0
        for i in range(k, k + 2):
            w = ell[i] * ell[i] / jo[i]
            a11 += w * c[i] * c[i]
            a12 += w * c[i] * s[i]
            a22 += w * s[i] * s[i]
            b1 += ell[i] * c[i] * rho[i]
            b2 += ell[i] * s[i] * rho[i]
        if k < nb - 1:
            w = ell[k + 1] * ell[k + 1] / jo[k + 1]
            po = -1.0 / mass[k + 1]
            e11[k] = po + w * c[k + 1] * c[k + 1]
            e12[k] = w * c[k + 1] * s[k + 1]
            e22[k] = po + w * s[k + 1] * s[k + 1]
        if k > 0:
            # D_k = A_kk - E D^-1 E, g_k = b_k - E D^-1 g_{k-1} (E = E_{k-1}, symmetric).
            p, q, t = d11[k - 1], d12[k - 1], d22[k - 1]     # D_{k-1}^-1 (stored inverted)
            f11, f12, f22 = e11[k - 1], e12[k - 1], e22[k - 1]
            l11 = f11 * p + f12 * q
            l12 = f11 * q + f12 * t
            l21 = f12 * p + f22 * q
            l22 = f12 * q + f22 * t
            a11 -= l11 * f11 + l12 * f12
            a12 -= l11 * f12 + l12 * f22
            a22 -= l21 * f12 + l22 * f22
            b1 -= l11 * g1[k - 1] + l12 * g2[k - 1]
            b2 -= l21 * g1[k - 1] + l22 * g2[k - 1]
        det = a11 * a22 - a12 * a12
        if not (a11 > 0.0 and det > 0.0):
            return False
        d11[k] = a22 / det
        d12[k] = -a12 / det
        d22[k] = a11 / det
        g1[k] = b1
        g2[k] = b2
    for k in range(nb - 1, -1, -1):
        h1 = g1[k]
        h2 = g2[k]
        if k < nb - 1:
            h1 -= e11[k] * y1[k + 1] + e12[k] * y2[k + 1]
            h2 -= e12[k] * y1[k + 1] + e22[k] * y2[k + 1]
        y1[k] = d11[k] * h1 + d12[k] * h2
        y2[k] = d12[k] * h1 + d22[k] * h2
    for i in range(n):
        u1 = 0.0
        u2 = 0.0
        if i > 0:
            u1 += y1[i - 1]
            u2 += y2[i - 1]
        if i < nb:
            u1 += y1[i]
            u2 += y2[i]
        out[i] = rho[i] - ell[i] * (c[i] * u1 + s[i] * u2) / jo[i]
    return True


@inline
def _rhs(data, x, u, out):
    """
    Write ``dx/dt`` of (2.3) into ``out`` (``data`` as in the module docstring).

    ``lin_*`` is ``[-K, -(D + C_n L^2/3), B_a]`` (n x (2n + l)) in CSR form acting
    on ``[theta; theta_dot; u]``.  Returns False (``out`` all NaN) when J(theta)
    is not numerically positive definite, True otherwise.
    """
    mass, ell, jo, ct, cn, lin_ptr, lin_idx, lin_val, m, W = data
    n = mass.shape[0]
    vx = x[2 * n + 2]
    vy = x[2 * n + 3]
    c, s, qr, qi = W[_C], W[_S], W[_QR], W[_QI]
    fr, fi, cr, ci = W[_FR], W[_FI], W[_CR], W[_CI]
    tr, ti, ar, ai, r = W[_TR], W[_TI], W[_AR], W[_AI], W[_R]
    for i in range(n):
        c[i] = math.cos(x[i])
        s[i] = math.sin(x[i])
        td = x[n + i]
        qr[i] = c[i] * td
        qi[i] = s[i] * td
        cr[i] = qr[i] * td
        ci[i] = qi[i] * td
    # Link velocities Zdot = -j F q + v, link frame b = conj(z) Zdot, drag (3.11), world f.
    f_apply(mass, ell, m, qr, qi, tr, ti)
    fx = 0.0
    fy = 0.0
    for i in range(n):
        zr = ti[i] + vx
        zi = vy - tr[i]
        br = ct[i] * (c[i] * zr + s[i] * zi)
        bn = cn[i] * (c[i] * zi - s[i] * zr)
        fr[i] = c[i] * br - s[i] * bn
        fi[i] = s[i] * br + c[i] * bn
        fx += fr[i]
        fy += fi[i]
    # a + j b = F^T (f + M F (z o theta_dot^2)) = F^T f + H (z o theta_dot^2).
    f_apply(mass, ell, m, cr, ci, tr, ti)
    for i in range(n):
        tr[i] = fr[i] + mass[i] * tr[i]
        ti[i] = fi[i] + mass[i] * ti[i]
    ft_apply(mass, ell, m, tr, ti, ar, ai)
    for i in range(n):
        acc = 0.0
        for k in range(lin_ptr[i], lin_ptr[i + 1]):
            j = lin_idx[k]
            acc += lin_val[k] * (x[j] if j < 2 * n else u[j - 2 * n])
        r[i] = acc - (s[i] * ar[i] - c[i] * ai[i])
    if not solve_inertia(mass, ell, jo, c, s, r, out[n:2 * n], W):
        for i in range(out.shape[0]):
            out[i] = np.nan
        return False
    for i in range(n):
        out[i] = x[n + i]
    out[2 * n] = vx
    out[2 * n + 1] = vy
    out[2 * n + 2] = -fx / m
    out[2 * n + 3] = -fy / m
    return True


#: ``rhs(data, x, u, out)``: dx/dt of (2.3), callable from Python.
rhs = kernel(_rhs)
#: ``rk4_run(data, x, h, U, G, count, u_out)``: the fused RK4 steps (:mod:`.rk4`).
rk4_run = numba_driver(_rhs)


def make_kernel(masses, half_lengths, inertias, ct, cn, lin_ptr, lin_idx, lin_val, m,
                n_inputs):
    """
    Return ``(rk4_run, rhs, data)`` for ``TorqueKernel`` (the C form takes the same arguments).

    Per-link ``masses``, ``half_lengths``, ``inertias``, drag coefficients ``ct``,
    ``cn`` (n,); ``lin_ptr`` (n + 1), ``lin_idx``, ``lin_val``: the CSR form of
    ``[-K, -(D + C_n L^2/3), B_a]`` (see :func:`_rhs`); ``m`` the total mass;
    ``n_inputs`` (l) is implied by the CSR columns here and used by the C form.
    """
    arrays = tuple(as_f64(a) for a in (masses, half_lengths, inertias, ct, cn))
    ints = tuple(np.ascontiguousarray(a, dtype=np.int64) for a in (lin_ptr, lin_idx))
    n = arrays[0].shape[0]
    data = arrays + ints + (as_f64(lin_val), float(m), np.zeros((WORK_ROWS, n)))
    return rk4_run, rhs, data
