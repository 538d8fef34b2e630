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
The link chain's O(n) right-hand side and fused RK4 steps (2.3) in C, loaded with ctypes.

The same algorithm, line for line, as the numba form :mod:`.link_chain_numba`
(see its docstring for the equations: sweeps along the chain for :math:`Fq`,
:math:`F^\top g` and :math:`H = F^\top MF`, and the Woodbury /
block-tridiagonal solve of :math:`J(\theta)\ddot\theta = r`), with the RK4
driver of :mod:`.rk4`, built by :mod:`.cbuild`.
:func:`make_kernel` raises ImportError when no C compiler is available.
"""

import ctypes

import numpy as np

from .arrays import as_f64
from .cbinding import Binding
from .cbuild import load
from .rk4 import c_driver

SOURCE = r"""
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct {
    int64_t n, l;
    const double *mass, *ell, *jo, *ct, *cn;
    const int64_t *lin_ptr, *lin_idx;
    const double *lin_val;
    double m;
} chain_t;

enum { C_, S_, QR, QI, FR, FI, CR, CI, TR, TI, AR, AI, R_, RHO,
       D11, D12, D22, G1, G2, Y1, Y2, E11, E12, E22, WORK_ROWS };

/* out = F q: Y_0 = 0, Y_{k+1} = Y_k + l_k q_k + l_{k+1} q_{k+1}, F q = mean_m(Y) - Y. */
static void f_apply(const chain_t *c, const double *qr, const double *qi,
                    double *outr, double *outi)
{
    const int64_t n = c->n;
    double yr = 0.0, yi = 0.0, sr = 0.0, si = 0.0;
    outr[0] = 0.0;
    outi[0] = 0.0;
    for (int64_t k = 0; k < n - 1; ++k) {
        yr += c->ell[k] * qr[k] + c->ell[k + 1] * qr[k + 1];
        yi += c->ell[k] * qi[k] + c->ell[k + 1] * qi[k + 1];
        outr[k + 1] = yr;
        outi[k + 1] = yi;
    }
    for (int64_t k = 0; k < n; ++k) {
        sr += c->mass[k] * outr[k];
        si += c->mass[k] * outi[k];
    }
    sr /= c->m;
    si /= c->m;
    for (int64_t k = 0; k < n; ++k) {
        outr[k] = sr - outr[k];
        outi[k] = si - outi[k];
    }
}

/* out = F^T g = -L A S^T (g - mass e^T g / m) (suffix sums). */
static void ft_apply(const chain_t *c, const double *gr, const double *gi,
                     double *outr, double *outi)
{
    const int64_t n = c->n;
    double sr = 0.0, si = 0.0, pr = 0.0, pi = 0.0;
    for (int64_t k = 0; k < n; ++k) {
        sr += gr[k];
        si += gi[k];
    }
    sr /= c->m;
    si /= c->m;
    for (int64_t i = n - 1; i >= 0; --i) {
        const double hr = gr[i] - c->mass[i] * sr;
        const double hi = gi[i] - c->mass[i] * si;
        const double left_r = i > 0 ? hr + pr : 0.0;
        const double left_i = i > 0 ? hi + pi : 0.0;
        outr[i] = -c->ell[i] * (left_r + pr);
        outi[i] = -c->ell[i] * (left_i + pi);
        pr += hr;
        pi += hi;
    }
}

/* J(theta) out = r by Woodbury + block-tridiagonal elimination; 0 if not SPD. */
static int solve_inertia(const chain_t *c, const double *cs, const double *sn,
                         const double *r, double *out, double *W)
{
    const int64_t n = c->n, nb = n - 1;
    double *rho = W + RHO * n, *d11 = W + D11 * n, *d12 = W + D12 * n, *d22 = W + D22 * n;
    double *g1 = W + G1 * n, *g2 = W + G2 * n, *y1 = W + Y1 * n, *y2 = W + Y2 * n;
    double *e11 = W + E11 * n, *e12 = W + E12 * n, *e22 = W + E22 * n;
    const double *mass = c->mass, *ell = c->ell, *jo = c->jo;
    for (int64_t i = 0; i < n; ++i)
        rho[i] = r[i] / jo[i];
    for (int64_t k = 0; k < nb; ++k) {
        double a11 = 1.0 / mass[k] + 1.0 / mass[k + 1];
        double a22 = a11, a12 = 0.0, b1 = 0.0, b2 = 0.0;
        for (int64_t i = k; i < k + 2; ++i) {
            const double w = ell[i] * ell[i] / jo[i];
            a11 += w * cs[i] * cs[i];
            a12 += w * cs[i] * sn[i];
            a22 += w * sn[i] * sn[i];
            b1 += ell[i] * cs[i] * rho[i];
            b2 += ell[i] * sn[i] * rho[i];
        }
        if (k < nb - 1) {
            const double w = ell[k + 1] * ell[k + 1] / jo[k + 1];
            const double po = -1.0 / mass[k + 1];
            e11[k] = po + w * cs[k + 1] * cs[k + 1];
            e12[k] = w * cs[k + 1] * sn[k + 1];
            e22[k] = po + w * sn[k + 1] * sn[k + 1];
        }
        if (k > 0) {
            const double p = d11[k - 1], q = d12[k - 1], t = d22[k - 1];
            const double f11 = e11[k - 1], f12 = e12[k - 1], f22 = e22[k - 1];
            const double l11 = f11 * p + f12 * q, l12 = f11 * q + f12 * t;
            const double l21 = f12 * p + f22 * q, l22 = f12 * q + f22 * t;
            a11 -= l11 * f11 + l12 * f12;
            a12 -= l11 * f12 + l12 * f22;
            a22 -= l21 * f12 + l22 * f22;
            b1 -= l11 * g1[k - 1] + l12 * g2[k - 1];
            b2 -= l21 * g1[k - 1] + l22 * g2[k - 1];
        }
        const double det = a11 * a22 - a12 * a12;
        if (!(a11 > 0.0 && det > 0.0))
            return 0;
        d11[k] = a22 / det;
        d12[k] = -a12 / det;
        d22[k] = a11 / det;
        g1[k] = b1;
        g2[k] = b2;
    }
    for (int64_t k = nb - 1; k >= 0; --k) {
        double h1 = g1[k], h2 = g2[k];
        if (k < nb - 1) {
            h1 -= e11[k] * y1[k + 1] + e12[k] * y2[k + 1];
            h2 -= e12[k] * y1[k + 1] + e22[k] * y2[k + 1];
        }
        y1[k] = d11[k] * h1 + d12[k] * h2;
        y2[k] = d12[k] * h1 + d22[k] * h2;
    }
    for (int64_t i = 0; i < n; ++i) {
        double u1 = 0.0, u2 = 0.0;
        if (i > 0) {
            u1 += y1[i - 1];
            u2 += y2[i - 1];
        }
        if (i < nb) {
            u1 += y1[i];
            u2 += y2[i];
        }
        out[i] = rho[i] - ell[i] * (cs[i] * u1 + sn[i] * u2) / jo[i];
    }
    return 1;
}

int64_t lc_work_rows(void) { return WORK_ROWS; }

/* dx/dt of (2.3) into out; W: WORK_ROWS x n scratch.  0 (out all NaN) if J is not SPD. */
int lc_rhs(const chain_t *c, const double *x, const double *u, double *out, double *W)
{
    const int64_t n = c->n;
    const double vx = x[2 * n + 2], vy = x[2 * n + 3];
    double *cs = W + C_ * n, *sn = W + S_ * n, *qr = W + QR * n, *qi = W + QI * n;
    double *fr = W + FR * n, *fi = W + FI * n, *cr = W + CR * n, *ci = W + CI * n;
    double *tr = W + TR * n, *ti = W + TI * n, *ar = W + AR * n, *ai = W + AI * n;
    double *r = W + R_ * n;
    double fx = 0.0, fy = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        const double td = x[n + i];
        cs[i] = cos(x[i]);
        sn[i] = sin(x[i]);
        qr[i] = cs[i] * td;
        qi[i] = sn[i] * td;
        cr[i] = qr[i] * td;
        ci[i] = qi[i] * td;
    }
    f_apply(c, qr, qi, tr, ti);
    for (int64_t i = 0; i < n; ++i) {
        const double zr = ti[i] + vx, zi = vy - tr[i];
        const double br = c->ct[i] * (cs[i] * zr + sn[i] * zi);
        const double bn = c->cn[i] * (cs[i] * zi - sn[i] * zr);
        fr[i] = cs[i] * br - sn[i] * bn;
        fi[i] = sn[i] * br + cs[i] * bn;
        fx += fr[i];
        fy += fi[i];
    }
    f_apply(c, cr, ci, tr, ti);
    for (int64_t i = 0; i < n; ++i) {
        tr[i] = fr[i] + c->mass[i] * tr[i];
        ti[i] = fi[i] + c->mass[i] * ti[i];
    }
    ft_apply(c, tr, ti, ar, ai);
    for (int64_t i = 0; i < n; ++i) {
        double acc = 0.0;
        for (int64_t k = c->lin_ptr[i]; k < c->lin_ptr[i + 1]; ++k) {
            const int64_t j = c->lin_idx[k];
            acc += c->lin_val[k] * (j < 2 * n ? x[j] : u[j - 2 * n]);
        }
        r[i] = acc - (sn[i] * ar[i] - cs[i] * ai[i]);
    }
    if (!solve_inertia(c, cs, sn, r, out + n, W)) {
        for (int64_t i = 0; i < 2 * n + 4; ++i)
            out[i] = NAN;
        return 0;
    }
    for (int64_t i = 0; i < n; ++i)
        out[i] = x[n + i];
    out[2 * n] = vx;
    out[2 * n + 1] = vy;
    out[2 * n + 2] = -fx / c->m;
    out[2 * n + 3] = -fy / c->m;
    return 1;
}
""" + c_driver(
    'lc_rk4', 'chain_t', 'c',
    'const int64_t n = c->n, size = 2 * n + 4, l = c->l;\n'
    '    const int64_t scratch = WORK_ROWS * n;',
    'lc_rhs')


class _Chain(ctypes.Structure):
    _fields_ = [('n', ctypes.c_int64), ('l', ctypes.c_int64)] + [
        (name, ctypes.c_void_p) for name in ('mass', 'ell', 'jo', 'ct', 'cn', 'lin_ptr',
                                             'lin_idx', 'lin_val')] + [('m', ctypes.c_double)]


def _library():
    lib = load('link_chain_kernel', SOURCE)
    ptr, i64, dbl = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.lc_rhs.argtypes = [ptr, ptr, ptr, ptr, ptr]
    lib.lc_rhs.restype = ctypes.c_int
    lib.lc_rk4.argtypes = [ptr, ptr, dbl, ptr, i64, ptr, i64, i64, i64, ptr]
    lib.lc_rk4.restype = i64
    lib.lc_work_rows.restype = i64
    return lib


def make_kernel(masses, half_lengths, inertias, ct, cn, lin_ptr, lin_idx, lin_val, m,
                n_inputs):
    """
    Return ``(rk4_run, rhs, data)`` for ``TorqueKernel``.

    Arguments as in :func:`.link_chain_numba.make_kernel`; the returned data (the
    :class:`~.cbinding.Binding`) keeps the arrays alive.
    """
    lib = _library()
    arrays = [as_f64(a) for a in (masses, half_lengths, inertias, ct, cn)]
    ints = [np.ascontiguousarray(a, dtype=np.int64) for a in (lin_ptr, lin_idx)]
    val = as_f64(lin_val)
    keep = arrays + ints + [val]
    st = _Chain(len(arrays[0]), int(n_inputs), *[a.ctypes.data for a in keep], float(m))
    handle = ctypes.pointer(st)
    n = len(arrays[0])
    binding = Binding(lib.lc_rk4, lib.lc_rhs, handle, (st, keep), 2 * n + 4, n_inputs,
                      int(lib.lc_work_rows()) * n, 'link chain kernel')
    return binding.parts()
