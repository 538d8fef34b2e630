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

The plants' fused RK4 kernels have a C form (:mod:`.bilinear_c`,
:mod:`.link_chain_c`).  :func:`load` compiles one with ``$CC`` (or ``cc``)
into the private cache directory (:mod:`.cache`) the first time -- a fraction
of a second -- and loads the shared library with :mod:`ctypes`; later processes
just load it.  The file name holds a hash of the source, the compiler, its
flags and the platform; the library is built under a temporary name and moved
into place atomically, so concurrent first runs are safe, and a file that is
not the user's own (:func:`~.cache.untrusted_file`) is rebuilt, never loaded.
Nothing here is needed: without a compiler :func:`load` raises
:class:`~.errors.KernelUnavailable` and the plants use numba or numpy
(:mod:`.backends`).
"""

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile

from .cache import cache_dir, report_once, untrusted_file
from .errors import KernelUnavailable

#: No -ffast-math: NaN and Inf must propagate to be detected (no finite-math
#: assumption).  Reassociation (vectorized sums), FMA contraction and no errno from
#: libm are fine: the same freedom the numba kernels get ('reassoc', 'contract').
CFLAGS = ('-O3', '-std=c99', '-fno-math-errno', '-ffp-contract=fast', '-fassociative-math',
          '-fno-signed-zeros', '-fno-trapping-math', '-fPIC', '-shared')
#: Tried first (the library is then specific to this CPU: its flags are in the cache key).
NATIVE = ('-march=native',)
_LOADED = {}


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
    :data:`CFLAGS`.  Raises :class:`~.errors.KernelUnavailable` (an ImportError) with
    the reason when there is no compiler, no private cache directory, or the build fails.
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
            if os.path.lexists(path):
                distrust = untrusted_file(path)
                if distrust:
                    report_once(f'compiled kernels: rebuilding {path}, not loading it: '
                                f'{distrust}')
                    _build(cc, flags, source, path, directory)
            else:
                _build(cc, flags, source, path, directory)
            distrust = untrusted_file(path)
            if distrust:
                raise KernelUnavailable(f'{path} cannot be trusted: {distrust}')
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
    """Compile ``source`` to a temporary file in ``directory``, then move it to ``path``."""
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
        os.chmod(tmp, 0o755)
        os.replace(tmp, path)
    finally:
        for leftover in (src, tmp):
            try:
                os.remove(leftover)
            except OSError:
                pass
