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
Nodes of this package as separate processes: start, watch, measure, stop for sure.

A :class:`NodeProcess` runs ``python -m rectifier_ros.nodes.<node> [args] --ros-args
-r __ns:=<namespace> [--params-file FILE] [-p name:=value ...] [ros_args]`` (what the
console scripts run) with this process's environment.  Its stdout and stderr go to files
(an unread pipe would fill up and block the node), read back by :meth:`NodeProcess.text`.
The child is SIGKILLed when the process that started it dies (``PR_SET_PDEATHSIG``) and
runs in a session of its own, so neither a crashed test run nor a terminal's Ctrl-C leaves
a node behind or stops it half-way; :class:`ProcessGroup` stops everything it started,
also at interpreter exit.
"""

import atexit
import ctypes
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

#: Bound of a node's start-up waits (s): generous, two cores are shared with other runs.
START_TIMEOUT = 60.0
#: How long a node may take to exit after a signal before it is SIGKILLed (s).
EXIT_TIMEOUT = 20.0
_PR_SET_PDEATHSIG = 1


def ros_value(value):
    """Text of a parameter value on the command line (bools lowercase, lists bracketed)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(ros_value(v) for v in value) + ']'
    return str(value)


def param_arg(name, value):
    """``-p`` argument text ``name:=value`` of one parameter."""
    return f'{name}:={ros_value(value)}'


def node_command(node, namespace='/', params=None, params_file=None, args=(), ros_args=()):
    """Command line that runs node module ``node`` of ``rectifier_ros.nodes``."""
    cmd = [sys.executable, '-m', f'rectifier_ros.nodes.{node}', *args, '--ros-args',
           '-r', f'__ns:={namespace}']
    if params_file is not None:
        cmd += ['--params-file', str(params_file)]
    for key, value in (params or {}).items():
        cmd += ['-p', param_arg(key, value)]
    return cmd + list(ros_args)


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


def _child_setup(nice):
    """Return a preexec function: SIGKILL the child when its parent dies; renice it."""
    def setup():
        try:
            ctypes.CDLL('libc.so.6', use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except OSError:
            pass
        if nice:
            os.nice(nice)
    return setup


def _log_file(log_dir, name):
    # Append mode (O_APPEND): the child writes at the end whatever offset a read left behind.
    if log_dir is None:
        return tempfile.TemporaryFile(mode='a+b')
    return open(Path(log_dir) / name, 'a+b')


class NodeProcess:
    """
    One node as a separate process.

    ``root`` is the source tree the node runs from (prepended to ``PYTHONPATH`` and used as
    the working directory; ``None``: the installed package and this working directory).
    ``env`` updates the inherited environment, ``nice`` lowers the child's priority and
    ``log_dir`` keeps its output as ``<node>.out`` / ``<node>.err`` there (temporary files
    otherwise).
    """

    def __init__(self, node, params=None, namespace='/', args=(), env=None, root=None,
                 params_file=None, ros_args=(), nice=0, log_dir=None):
        """Start the node; see the class docstring for the arguments."""
        self.node = node
        self.namespace = namespace
        self.cmd = node_command(node, namespace, params, params_file, args, ros_args)
        full_env = dict(os.environ)
        if root is not None:
            full_env['PYTHONPATH'] = os.pathsep.join(
                [str(root)] + [p for p in full_env.get('PYTHONPATH', '').split(os.pathsep)
                               if p])
        full_env.update(PYTHONUNBUFFERED='1', RCUTILS_LOGGING_BUFFERED_STREAM='0')
        full_env.update(env or {})
        self._out = _log_file(log_dir, f'{node}.out')
        self._err = _log_file(log_dir, f'{node}.err')
        self.log_dir = None if log_dir is None else Path(log_dir)
        self.started = time.monotonic()
        self.proc = subprocess.Popen(self.cmd, env=full_env, stdout=self._out, stderr=self._err,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     cwd=None if root is None else str(root),
                                     preexec_fn=_child_setup(nice))
        self._ps = None
        self.peak_rss = None
        self.returncode = None

    @property
    def pid(self):
        """Process id."""
        return self.proc.pid

    @property
    def alive(self):
        """Whether the process still runs."""
        return self.proc.poll() is None

    @staticmethod
    def _read(f):
        f.flush()
        f.seek(0)
        return f.read().decode(errors='replace')

    def stdout(self):
        """Everything the process wrote to stdout so far."""
        return self._read(self._out)

    def stderr(self):
        """Everything the process wrote to stderr so far (rclpy logs there)."""
        return self._read(self._err)

    def text(self, limit=None):
        """Stderr then stdout so far; only the last ``limit`` characters if given."""
        text = self.stderr() + self.stdout()
        return text if limit is None else text[-limit:]

    def wait_for_line(self, text, timeout, poll=0.02):
        """Wait until the output contains ``text``; False on timeout or exit."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if text in self.text():
                return True
            if not self.alive:
                return text in self.text()
            time.sleep(poll)
        return False

    def _psutil(self):
        if self._ps is None:
            import psutil
            self._ps = psutil.Process(self.pid)
        return self._ps

    def cpu_seconds(self):
        """User + system CPU time so far (s), or None once the process has ended."""
        import psutil
        try:
            t = self._psutil().cpu_times()
            return t.user + t.system
        except psutil.Error:
            return None

    def rss_mb(self):
        """Return the current resident set size in MB, or None."""
        import psutil
        try:
            return self._psutil().memory_info().rss / 2 ** 20
        except psutil.Error:
            return None

    def wait(self, timeout):
        """Wait for the process to exit by itself; return its status (TimeoutExpired)."""
        self.returncode = self.proc.wait(timeout)
        return self.returncode

    def send_signal(self, sig):
        """Send ``sig`` if the process still runs (recording its peak RSS first)."""
        if self.alive:
            self.peak_rss = peak_rss_mb(self.pid)
            try:
                self.proc.send_signal(sig)
            except OSError:
                pass

    def stop(self, sig=signal.SIGINT, timeout=EXIT_TIMEOUT):
        """
        Send ``sig``, wait up to ``timeout`` s, then SIGKILL; return the exit status.

        A process SIGKILLed because it outlived ``timeout`` returns ``-SIGKILL``, and
        :attr:`timed_out` says so.
        """
        if self.returncode is not None:
            return self.returncode
        self.send_signal(sig)
        self.timed_out = False
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.timed_out = True
            self.proc.kill()
            self.proc.wait(5)
        self.returncode = self.proc.returncode
        return self.returncode

    timed_out = False

    def kill(self):
        """SIGKILL the process (no cleanup runs in the node) and reap it."""
        if self.alive:
            self.proc.send_signal(signal.SIGKILL)
        self.returncode = self.proc.wait(timeout=EXIT_TIMEOUT)
        return self.returncode

    def close(self):
        """Kill the process if it still runs and reap it."""
        if self.alive:
            self.proc.kill()
        try:
            self.returncode = self.proc.wait(timeout=EXIT_TIMEOUT)
        except subprocess.TimeoutExpired:
            pass


class ProcessGroup:
    """Node processes started together and all stopped on exit (also on errors)."""

    def __init__(self, **defaults):
        """Start empty; ``defaults`` (e.g. ``root=``) apply to every :meth:`start`."""
        self.defaults = defaults
        self.procs = []
        atexit.register(self.stop_all)

    def start(self, node, params=None, namespace='/', **kwargs):
        """Start a node process (arguments of :class:`NodeProcess`) and return it."""
        p = NodeProcess(node, params, namespace, **dict(self.defaults, **kwargs))
        self.procs.append(p)
        return p

    def stop_all(self, timeout=10.0, sig=signal.SIGINT):
        """Stop every process still running (``sig`` to all, then SIGKILL the late ones)."""
        live = [p for p in self.procs if p.returncode is None and p.alive]
        for p in live:
            p.send_signal(sig)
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

    def kill_all(self):
        """SIGKILL and reap every process (cleanup of a test); forget the group at exit."""
        for p in self.procs:
            p.close()
        self.procs = []
        atexit.unregister(self.stop_all)

    def __enter__(self):
        """Return the group."""
        return self

    def __exit__(self, *exc):
        """Stop everything still running."""
        self.stop_all()
        return False
