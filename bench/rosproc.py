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
Node processes for the benchmarks: start, measure (CPU, peak RSS), stop for sure.

Every node runs as ``python -m rectifier_ros.nodes.<node>`` (what the console
scripts run) in its own session, with the local-only DDS environment of
``scripts/env.sh``.  :class:`ProcessGroup` stops everything it started: SIGINT,
then SIGKILL after a timeout, also when the benchmark itself is interrupted.
"""

import atexit
import os
import signal
import subprocess
import sys
import tempfile
import time

import psutil

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The environment of scripts/env.sh (DDS never leaves the machine).
LOCAL_DDS = {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
             'ROS_STATIC_PEERS': '', 'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp',
             'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1', 'MPLBACKEND': 'Agg'}


def check_local_dds():
    """Set the local DDS variables where unset; refuse values that would leave the machine."""
    for key, value in LOCAL_DDS.items():
        os.environ.setdefault(key, value)
    if os.environ['FASTDDS_BUILTIN_TRANSPORTS'] != 'SHM' or \
            os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] != 'LOCALHOST' or \
            os.environ.get('ROS_STATIC_PEERS'):
        raise RuntimeError('refusing to run: DDS is not restricted to this machine '
                           '(source scripts/env.sh)')
    if 'ROS_DOMAIN_ID' not in os.environ:
        os.environ['ROS_DOMAIN_ID'] = str(os.getpid() % 100 + 1)


def param_arg(name, value):
    """``-p`` argument text for a parameter value (floats stay floats, bools lowercase)."""
    if isinstance(value, bool):
        text = 'true' if value else 'false'
    elif isinstance(value, float):
        text = repr(value)
    elif isinstance(value, (list, tuple)):
        text = '[' + ','.join(param_arg('x', v).split(':=', 1)[1] for v in value) + ']'
    else:
        text = str(value)
    return f'{name}:={text}'


def peak_rss_mb(pid):
    """Peak resident set size (VmHWM) of a live process in MB, or None."""
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmHWM:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


class NodeProcess:
    """One node process; see :class:`ProcessGroup`."""

    def __init__(self, node, params=None, namespace='/', args=(), env=None, root=ROOT):
        self.node = node
        cmd = [sys.executable, '-m', f'rectifier_ros.nodes.{node}', *args, '--ros-args',
               '-r', f'__ns:={namespace}']
        for key, value in (params or {}).items():
            cmd += ['-p', param_arg(key, value)]
        full_env = dict(os.environ)
        full_env['PYTHONPATH'] = os.pathsep.join(
            [root] + [p for p in full_env.get('PYTHONPATH', '').split(os.pathsep) if p])
        full_env.update(env or {})
        self.log = tempfile.TemporaryFile(mode='w+')
        self.started = time.monotonic()
        self.proc = subprocess.Popen(cmd, env=full_env, stdout=self.log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True, cwd=root)
        self.ps = psutil.Process(self.proc.pid)
        self.peak_rss = None
        self.returncode = None

    @property
    def pid(self):
        """Process id."""
        return self.proc.pid

    def alive(self):
        """Whether the process still runs."""
        return self.proc.poll() is None

    def cpu_seconds(self):
        """User + system CPU time so far (s), or None once the process has ended."""
        try:
            t = self.ps.cpu_times()
            return t.user + t.system
        except psutil.Error:
            return None

    def rss_mb(self):
        """Return the current resident set size in MB, or None."""
        try:
            return self.ps.memory_info().rss / 2 ** 20
        except psutil.Error:
            return None

    def output(self, limit=4000):
        """Return the last ``limit`` characters of the process's output."""
        self.log.flush()
        self.log.seek(0)
        return self.log.read()[-limit:]

    def stop(self, timeout=10.0):
        """SIGINT, wait up to ``timeout`` s, then SIGKILL; return the exit status."""
        if self.returncode is not None:
            return self.returncode
        if self.alive():
            self.peak_rss = peak_rss_mb(self.pid)
            try:
                self.proc.send_signal(signal.SIGINT)
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self.returncode = self.proc.returncode
        return self.returncode


class ProcessGroup:
    """Node processes started together and all stopped on exit (also on errors)."""

    def __init__(self):
        self.procs = []
        atexit.register(self.stop_all)

    def start(self, node, params=None, namespace='/', args=(), env=None, root=ROOT):
        """
        Start a node process and return its :class:`NodeProcess`.

        ``root`` is the source tree it runs from (another checkout, for a
        before/after comparison in one session).
        """
        p = NodeProcess(node, params, namespace, args, env, root)
        self.procs.append(p)
        return p

    def stop_all(self, timeout=10.0):
        """Stop every process still running (SIGINT to all, then SIGKILL the late ones)."""
        live = [p for p in self.procs if p.returncode is None and p.alive()]
        for p in live:
            p.peak_rss = peak_rss_mb(p.pid)
            try:
                p.proc.send_signal(signal.SIGINT)
            except OSError:
                pass
        deadline = time.monotonic() + timeout
        for p in live:
            try:
                p.proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.proc.kill()
                p.proc.wait(5)
        for p in self.procs:
            if p.returncode is None and p.proc.poll() is not None:
                p.returncode = p.proc.returncode
        self.procs = [p for p in self.procs if p.returncode is None]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_all()
        return False
