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
The fused classic RK4 driver of every kernel: one C template and one numba factory.

Both back ends run the same loop around a plant's right-hand side
``rhs(data, x, u, out)``: up to ``count`` steps of size ``h``,

.. math::

    k_1 = f(x, u_1),\quad k_2 = f(x + \tfrac h2 k_1, u_2),\quad
    k_3 = f(x + \tfrac h2 k_2, u_2),\quad k_4 = f(x + h k_3, u_3),\quad
    x \leftarrow x + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4),

with the stage inputs ``u = U[row] - G @ x_stage[:G.shape[1]]``: row 0 at
every stage when ``U`` has one row (held), else rows ``2k, 2k+1, 2k+1, 2k+2``
for step ``k`` (times t, t + h/2, t + h/2, t + h); ``G`` with no rows means
no feedback (else affine state feedback, e.g. a joint PD servo).  ``u_out``
gets the input of the last stage of the last step taken.  The driver returns
the number of steps taken: fewer than ``count`` when the next state was not
finite (``x`` then keeps the last finite state).

:func:`c_driver` writes the C function around a C right-hand side;
:func:`numba_driver` compiles the loop around a numba one.
"""

import hashlib
import inspect
import math
import string

import numpy as np

from .jit import kernel

_C_DRIVER = string.Template(r"""
/* Up to count RK4 steps in place (see rectifier_ros.kernels.rk4); returns steps taken. */
int64_t ${name}(const ${model_t} *${arg}, double *x, double h, const double *U, int64_t rows,
               const double *G, int64_t g_rows, int64_t g_cols, int64_t count, double *u_out)
{
    ${sizes}
    const int held = rows == 1, feedback = g_rows > 0;
    double *buf = malloc(sizeof(double) * (scratch + 5 * size + l));
    if (!buf)
        return -1;
    double *W = buf, *K = buf + scratch, *xs = K + 4 * size, *us = xs + size;
    int64_t done = count;
    for (int64_t step = 0; step < count; ++step) {
        for (int stage = 0; stage < 4; ++stage) {
            if (stage == 0) {
                for (int64_t i = 0; i < size; ++i)
                    xs[i] = x[i];
            } else {
                const double a = stage == 3 ? h : 0.5 * h;
                const double *k = K + (stage - 1) * size;
                for (int64_t i = 0; i < size; ++i)
                    xs[i] = x[i] + a * k[i];
            }
            const int64_t row = held ? 0 : 2 * step + (stage == 0 ? 0 : (stage == 3 ? 2 : 1));
            for (int64_t j = 0; j < l; ++j) {
                double e = U[row * l + j];
                if (feedback)
                    for (int64_t i = 0; i < g_cols; ++i)
                        e -= G[j * g_cols + i] * xs[i];
                us[j] = e;
            }
            ${rhs}(${arg}, xs, us, K + stage * size, W);
        }
        int finite = 1;
        for (int64_t i = 0; i < size; ++i) {
            xs[i] = x[i] + (h / 6.0) * (K[i] + 2.0 * (K[size + i] + K[2 * size + i])
                                        + K[3 * size + i]);
            if (!isfinite(xs[i]))
                finite = 0;
        }
        if (!finite) {
            done = step;
            break;
        }
        for (int64_t i = 0; i < size; ++i)
            x[i] = xs[i];
        for (int64_t j = 0; j < l; ++j)
            u_out[j] = us[j];
    }
    free(buf);
    return done;
}
""")


def c_driver(name, model_t, arg, sizes, rhs):
    """
    Return the C source of the RK4 driver ``name`` around the C function ``rhs``.

    ``rhs(const model_t *arg, x, u, out, work)``; ``sizes`` is C code that
    declares ``l`` (inputs), ``size`` (state length) and ``scratch`` (doubles
    of work space ``rhs`` needs) from ``arg``.  The driver's arguments are
    ``(arg, x, h, U, rows, G, g_rows, g_cols, count, u_out)`` (row-major
    arrays, ``G`` with ``g_cols`` columns); it returns -1 when out of memory.
    """
    return _C_DRIVER.substitute(name=name, model_t=model_t, arg=arg, sizes=sizes, rhs=rhs)


def _source_hash(function):
    """Return a hash of the source file that defines ``function``."""
    with open(inspect.getsourcefile(function), 'rb') as f:
        return hashlib.sha256(f.read()).hexdigest()


def numba_driver(rhs):
    """
    Return the numba-compiled RK4 driver ``rk4_run(data, x, h, U, G, count, u_out)``.

    ``rhs(data, x, u, out)`` is a function registered with
    :func:`~.jit.inline` (a plain Python function: numba compiles it into the
    driver).  numba caches the driver on disk under this module's name and keys
    each entry on the closure's variables, pickled: ``rhs`` pickles by name and
    ``revision`` is the hash of the source file of ``rhs``, so an edited
    right-hand side is recompiled, not loaded stale.  Raises ImportError without
    numba.
    """
    revision = _source_hash(rhs)

    @kernel
    def rk4_run(data, x, h, U, G, count, u_out):
        if len(revision) == 0:       # never: it keeps ``revision`` in the closure
            return 0
        size = x.shape[0]
        ell_u = U.shape[1]
        held = U.shape[0] == 1
        feedback = G.shape[0] > 0
        K = np.empty((4, size))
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
                        xs[i] = x[i] + a * K[stage - 1, i]
                row = 0
                if not held:
                    row = 2 * step + (0 if stage == 0 else (2 if stage == 3 else 1))
                for j in range(ell_u):
                    e = U[row, j]
                    if feedback:
                        for i in range(G.shape[1]):
                            e -= G[j, i] * xs[i]
                    us[j] = e
                rhs(data, xs, us, K[stage])
            finite = True
            for i in range(size):
                xs[i] = x[i] + (h / 6.0) * (K[0, i] + 2.0 * (K[1, i] + K[2, i]) + K[3, i])
                if not math.isfinite(xs[i]):
                    finite = False
            if not finite:
                return step
            for i in range(size):
                x[i] = xs[i]
            for j in range(ell_u):
                u_out[j] = us[j]
        return count

    return rk4_run
