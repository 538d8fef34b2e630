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
The bilinear rectifier's (2.6) right-hand side and fused RK4 steps in C, loaded with ctypes.

Line for line the numba form :mod:`.bilinear_numba` (see its docstring for the
equations), with the RK4 driver of :mod:`.rk4`, built by :mod:`.cbuild`.
:func:`make_kernel` raises ImportError when no C compiler is available.
"""

import ctypes

from .arrays import as_f64
from .cbinding import Binding
from .cbuild import load
from .rk4 import c_driver

SOURCE = r"""
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct {
    int64_t n, l, p;
    const double *Jinv, *B, *D, *K, *Lam, *A0, *Q0, *Q1, *Q2, *eta;
    double m;
} bil_t;

/* dx/dt of (2.6); scratch S holds L (p x n), r (n), Q (p x p), th (n). */
void bl_rhs(const bil_t *b, const double *x, const double *u, double *out, double *S)
{
    const int64_t n = b->n, p = b->p, l = b->l, v0 = 2 * n + p;
    double *L = S, *r = S + p * n, *Q = r + n, *th = Q + p * p;
    for (int64_t j = 0; j < n; ++j)
        th[j] = x[j] - b->eta[j];
    for (int64_t k = 0; k < p; ++k)
        for (int64_t i = 0; i < n; ++i) {
            const double *row = b->Lam + (k * n + i) * n;
            double e = 0.0;
            for (int64_t j = 0; j < n; ++j)
                e += row[j] * th[j];
            L[k * n + i] = e;
        }
    for (int64_t i = 0; i < n; ++i) {
        double e = 0.0;
        for (int64_t j = 0; j < l; ++j)
            e += b->B[i * l + j] * u[j];
        for (int64_t j = 0; j < n; ++j)
            e -= b->D[i * n + j] * x[n + j] + b->K[i * n + j] * th[j];
        for (int64_t k = 0; k < p; ++k)
            e -= L[k * n + i] * x[v0 + k];
        r[i] = e;
    }
    for (int64_t i = 0; i < n; ++i) {
        double e = 0.0;
        for (int64_t j = 0; j < n; ++j)
            e += b->Jinv[i * n + j] * r[j];
        out[n + i] = e;
        out[i] = x[n + i];
    }
    for (int64_t a = 0; a < p; ++a)
        for (int64_t c = 0; c < p; ++c) {
            double e = b->Q0[a * p + c];
            const double *q1 = b->Q1 + (a * p + c) * n, *q2 = b->Q2 + (a * p + c) * n * n;
            for (int64_t i = 0; i < n; ++i) {
                double f = q1[i];
                for (int64_t j = 0; j < n; ++j)
                    f += q2[i * n + j] * th[j];
                e += f * th[i];
            }
            Q[a * p + c] = e;
        }
    for (int64_t a = 0; a < p; ++a) {
        double e = 0.0;
        for (int64_t i = 0; i < n; ++i)
            e += (b->A0[i * p + a] + L[a * n + i]) * x[n + i];
        for (int64_t c = 0; c < p; ++c)
            e += Q[a * p + c] * x[v0 + c];
        out[2 * n + a] = x[v0 + a];
        out[v0 + a] = -e / b->m;
    }
}
""" + c_driver(
    'bl_rk4', 'bil_t', 'b',
    'const int64_t n = b->n, p = b->p, l = b->l, size = 2 * n + 2 * p;\n'
    '    const int64_t scratch = p * n + n + p * p + n;',
    'bl_rhs')

_FIELDS = ('Jinv', 'B', 'D', 'K', 'Lam', 'A0', 'Q0', 'Q1', 'Q2', 'eta')


class _Bilinear(ctypes.Structure):
    _fields_ = ([(k, ctypes.c_int64) for k in ('n', 'l', 'p')]
                + [(k, ctypes.c_void_p) for k in _FIELDS] + [('m', ctypes.c_double)])


def _library():
    lib = load('bilinear_kernel', SOURCE)
    ptr, i64, dbl = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double
    lib.bl_rhs.argtypes = [ptr, ptr, ptr, ptr, ptr]
    lib.bl_rhs.restype = None
    lib.bl_rk4.argtypes = [ptr, ptr, dbl, ptr, i64, ptr, i64, i64, i64, ptr]
    lib.bl_rk4.restype = i64
    return lib


def make_kernel(Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta, m):
    """
    Return ``(rk4_run, rhs, data)`` for ``TorqueKernel``.

    Arguments as in :func:`.bilinear_numba.make_kernel`.
    """
    lib = _library()
    keep = [as_f64(a) for a in (Jinv, B, D, K, Lam, A0, Q0, Q1, Q2, eta)]
    n, ell, p = keep[0].shape[0], keep[1].shape[1], keep[6].shape[0]
    st = _Bilinear(n, ell, p, *[a.ctypes.data for a in keep], float(m))
    handle = ctypes.pointer(st)
    binding = Binding(lib.bl_rk4, lib.bl_rhs, handle, (st, keep), 2 * n + 2 * p, ell,
                      p * n + n + p * p + n, 'bilinear kernel')
    return binding.parts()
