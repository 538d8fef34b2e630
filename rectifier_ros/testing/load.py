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
Background load for tests and ``scripts/stress``: a CPU hog on one core, disk and pip-like work.

Each load is a child process that ends by itself after ``seconds`` (and when the process
that started it dies, ``PR_SET_PDEATHSIG``), so a crashed run leaves nothing behind;
:class:`Load` stops it earlier on exit and removes its files.
"""

import ctypes
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile

_PR_SET_PDEATHSIG = 1

#: A busy loop pinned to one core.
_HOG = """
import os, sys, time
os.sched_setaffinity(0, {int(sys.argv[1])})
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    sum(range(1000))
"""

#: Disk and pip-like work: write, fsync, read back and delete files of 1-8 MB, and
#: compress / unpack small archives of many files (what pip does while installing).
_DISK = """
import os, sys, tarfile, time, zlib
root, end = sys.argv[1], time.monotonic() + float(sys.argv[2])
data = os.urandom(1 << 20)
n = 0
while time.monotonic() < end:
    n += 1
    path = os.path.join(root, f'blob{n % 4}')
    with open(path, 'wb') as f:
        for _ in range(1 + n % 8):
            f.write(data)
        f.flush()
        os.fsync(f.fileno())
    with open(path, 'rb') as f:
        zlib.compress(f.read(), 1)
    pkg = os.path.join(root, f'pkg{n % 2}')
    os.makedirs(pkg, exist_ok=True)
    for i in range(50):
        with open(os.path.join(pkg, f'm{i}.py'), 'w') as f:
            f.write('x = 1\\n' * 200)
    archive = os.path.join(root, 'pkg.tar.gz')
    with tarfile.open(archive, 'w:gz') as tar:
        tar.add(pkg, arcname='pkg')
    with tarfile.open(archive) as tar:
        tar.extractall(os.path.join(root, 'unpacked'), filter='data')
"""


def _child_setup():
    def setup():
        try:
            ctypes.CDLL('libc.so.6', use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except OSError:
            pass
    return setup


class Load:
    """
    Background load started on entry and stopped on exit (context manager).

    ``cpu_core``: index of the core a busy loop is pinned to (None: no hog);
    ``disk``: also run the disk / pip-like worker; ``seconds``: each child stops
    by itself after this long.
    """

    def __init__(self, cpu_core=0, disk=False, seconds=600.0):
        """Configure the load (nothing starts before :meth:`start`)."""
        self.cpu_core, self.disk, self.seconds = cpu_core, bool(disk), float(seconds)
        self.procs = []
        self.root = None

    def _spawn(self, code, *args):
        self.procs.append(subprocess.Popen(
            [sys.executable, '-c', code, *map(str, args)], stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            preexec_fn=_child_setup()))

    def start(self):
        """Start the children; return self."""
        if self.cpu_core is not None:
            core = sorted(os.sched_getaffinity(0))[self.cpu_core % len(os.sched_getaffinity(0))]
            self._spawn(_HOG, core, self.seconds)
        if self.disk:
            self.root = Path(tempfile.mkdtemp(prefix='rectifier_load_'))
            self._spawn(_DISK, self.root, self.seconds)
        return self

    @property
    def alive(self):
        """Whether every child still runs."""
        return bool(self.procs) and all(p.poll() is None for p in self.procs)

    def stop(self):
        """Stop the children (SIGKILL: they hold no state) and remove the files."""
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            p.wait(10)
        self.procs = []
        if self.root is not None:
            shutil.rmtree(self.root, ignore_errors=True)
            self.root = None

    def __enter__(self):
        """Start the load."""
        return self.start()

    def __exit__(self, *exc):
        """Stop the load."""
        self.stop()
        return False
