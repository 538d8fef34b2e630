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
Build and load small C kernels with the system C compiler (ctypes, no Python headers).

The plants' fused RK4 kernels have a C form (source text in
:mod:`rectifier_ros.core.bilinear_ckernel` and
:mod:`rectifier_ros.models.link_chain_ckernel`).  :func:`load` compiles one
with ``$CC`` (or ``cc``) into a cache directory the first time -- a fraction of a
second -- and loads the shared library with :mod:`ctypes`; later processes just
load it.  The file name holds a hash of the source, the compiler, its flags and
the platform, and is written atomically, so concurrent first runs are safe.
Nothing here is needed: without a compiler :func:`load` raises
:class:`KernelUnavailable` and the plants use numba or numpy
(:func:`rectifier_ros.core.jit.backends`).

Cache directory: ``$RECTIFIER_KERNEL_CACHE``, else ``$XDG_CACHE_HOME/rectifier_ros``
(``~/.cache/rectifier_ros``), else a per-user directory under the temp dir.
"""

import ctypes
import hashlib
import os
import platform
import shutil
import string
import subprocess
import tempfile

import numpy as np

#: No -ffast-math: NaN and Inf must propagate to be detected (no finite-math
#: assumption).  Reassociation (vectorized sums), FMA contraction and no errno from
#: libm are fine: the same freedom the numba kernels get ('reassoc', 'contract').
CFLAGS = ('-O3', '-std=c99', '-fno-math-errno', '-ffp-contract=fast', '-fassociative-math',
          '-fno-signed-zeros', '-fno-trapping-math', '-fPIC', '-shared')
#: Tried first (the library is then specific to this CPU: its flags are in the cache key).
NATIVE = ('-march=native',)
_LOADED = {}


class KernelUnavailable(ImportError):
    """The C kernel cannot be built or loaded here (no compiler, or it failed)."""


def compiler():
    """Return the C compiler command (``$CC`` or ``cc``/``gcc``/``clang`` on PATH) or None."""
    cc = os.environ.get('CC', '').strip()
    if cc:
        return cc.split()
    for name in ('cc', 'gcc', 'clang'):
        path = shutil.which(name)
        if path:
            return [path]
    return None


def cache_dir():
    """Return the directory for compiled kernels (created if needed)."""
    base = os.environ.get('RECTIFIER_KERNEL_CACHE')
    if not base:
        xdg = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
        base = os.path.join(xdg, 'rectifier_ros')
    for path in (base, os.path.join(tempfile.gettempdir(), f'rectifier_ros-{os.getuid()}')):
        try:
            os.makedirs(path, mode=0o700, exist_ok=True)
            if os.access(path, os.W_OK | os.X_OK):
                return path
        except OSError:
            continue
    raise KernelUnavailable('no writable cache directory for compiled kernels')


def _cpu_flags():
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                if line.startswith(('flags', 'Features')):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def load(name, source):
    """
    Return the ``ctypes.CDLL`` of C ``source`` (compiled once per machine and version).

    Built with :data:`NATIVE` + :data:`CFLAGS` when the compiler takes them, else with
    :data:`CFLAGS`.  Raises :class:`KernelUnavailable` (an ImportError) with the reason
    when there is no compiler or the build fails.
    """
    cc = compiler()
    if cc is None:
        raise KernelUnavailable('no C compiler found (set CC)')
    directory = None
    problem = None
    for flags in (NATIVE + CFLAGS, CFLAGS):
        key = hashlib.sha256('\0'.join(
            [source, ' '.join(cc), ' '.join(flags), platform.machine(), platform.system(),
             _cpu_flags() if flags[0] in NATIVE else '']).encode()).hexdigest()[:20]
        if key in _LOADED:
            return _LOADED[key]
        directory = directory or cache_dir()
        path = os.path.join(directory, f'{name}-{key}.so')
        try:
            if not os.path.exists(path):
                _build(cc, flags, source, path, directory)
            lib = ctypes.CDLL(path)
        except KernelUnavailable as exc:
            problem = exc
            continue
        except OSError as exc:
            problem = KernelUnavailable(f'cannot load {path}: {exc}')
            continue
        _LOADED[key] = lib
        return lib
    raise problem


def _build(cc, flags, source, path, directory):
    fd, src = tempfile.mkstemp(suffix='.c', dir=directory)
    tmp = src[:-2] + '.so'
    try:
        with os.fdopen(fd, 'w') as f:
            f.write(source)
        try:
            proc = subprocess.run([*cc, *flags, '-o', tmp, src, '-lm'], capture_output=True,
                                  text=True, timeout=120)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise KernelUnavailable(f'C compiler {cc[0]} failed to run: {exc}') from None
        if proc.returncode != 0:
            raise KernelUnavailable(f'C compiler {cc[0]} failed: '
                                    + ' '.join(proc.stderr.strip().splitlines()[-3:]))
        os.replace(tmp, path)
    finally:
        for leftover in (src, tmp):
            try:
                os.remove(leftover)
            except OSError:
                pass


_RK4 = string.Template(r"""
/* Up to count RK4 steps in place (contract of the Python rk4_run); returns steps. */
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


def rk4_source(name, model_t, arg, sizes, rhs):
    """
    Return the C source of a fused RK4 driver ``name`` around ``rhs`` (classic RK4).

    ``sizes`` declares ``n``, ``l``, ``size`` (state length) and ``scratch``
    (doubles of work space for ``rhs(arg, x, u, out, work)``); the input rows
    are held (one row) or given at the stage times (2 count + 1 rows), minus
    the feedback ``G x`` when ``g_rows`` > 0.  It stops before a step whose
    result is not finite.
    """
    return _RK4.substitute(name=name, model_t=model_t, arg=arg, sizes=sizes, rhs=rhs)


class Binding:
    """
    Call a compiled kernel pair through preallocated buffers.

    The pair is ``rk4(handle, x, h, U, rows, G, g_rows, g_cols, count, u_out)`` and
    ``rhs(handle, x, u, out, scratch)``.
    Reading an array's address (``ndarray.ctypes.data``) costs about as much as a
    small kernel call, so the arrays the C code reads and writes live in buffers
    whose addresses are computed once; arguments are copied in and results out.
    :meth:`parts` gives the ``(rk4_run, rhs, constants, scratch)`` that
    :class:`~rectifier_ros.core.plant.TorqueKernel` takes.  Not thread-safe.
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
        """Return ``(rk4_run, rhs, constants, scratch)`` for TorqueKernel."""
        def rk4_run(binding, x, h, U, G, count, u_out):
            return binding.run(x, h, U, G, count, u_out)

        def rhs(binding, x, u, out):
            binding.rhs(x, u, out)
        return rk4_run, rhs, (self,), ()
