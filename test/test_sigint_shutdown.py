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
SIGINT of a node run by ``ros_util.run_node(..., sigint_shutdown=True)`` always ends it.

Each case runs in a child process (signal handlers are process-wide; a hang is a timeout
there, not in pytest).  The first case is deterministic: SIGINT arrives while the main
thread holds the rclpy context's lock, which it does for a few bytecodes of every spin
iteration (``Context.ok()``); a Python-level handler that shut the context down there
(``rclpy.try_shutdown()``, waiting for the same non-reentrant lock) never returned.
"""

import os
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Bound of a child's run (s): it needs ~1 s; generous for two shared cores.
CHILD_TIMEOUT = 20.0


def run_child(code):
    """Run ``code`` in a fresh interpreter from this checkout; return the CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    return subprocess.run([sys.executable, '-c', textwrap.dedent(code)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=CHILD_TIMEOUT)


def test_sigint_while_the_context_lock_is_held_shuts_the_context_down():
    out = run_child("""
        import os, signal, time
        import rclpy
        from rectifier_ros.nodes.ros_util import ignore_sigint_in_python
        ignore_sigint_in_python()
        rclpy.init()
        context = rclpy.get_default_context()
        # Context.ok() holds this lock while it runs; Python runs signal handlers between
        # bytecodes, so a handler can run there.  time.sleep returns to the interpreter
        # (handlers run) while the lock is still held.
        with context._lock:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
        deadline = time.monotonic() + 10.0
        while context.ok() and time.monotonic() < deadline:
            time.sleep(0.01)
        print('context ok after SIGINT:', context.ok())
        rclpy.try_shutdown()
    """)
    assert out.returncode == 0, out.stderr
    assert 'context ok after SIGINT: False' in out.stdout, out.stdout + out.stderr
    assert 'Traceback' not in out.stderr, out.stderr


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_run_node_exits_cleanly_on_sigint_under_a_fast_timer(executor):
    out = run_child(f"""
        import os, signal
        from rclpy.node import Node
        from rectifier_ros.nodes.ros_util import executor_factory, run_node

        class Busy(Node):
            def __init__(self):
                super().__init__('sigint_busy')
                self.ticks = 0
                self.create_timer(0.001, self.tick)

            def tick(self):
                self.ticks += 1
                if self.ticks == 200:
                    os.kill(os.getpid(), signal.SIGINT)

        status = run_node(Busy, executor_factory=executor_factory('{executor}'),
                          sigint_shutdown=True)
        print('exit status', status, flush=True)
    """)
    assert out.returncode == 0, out.stderr
    assert 'exit status 0' in out.stdout, out.stdout + out.stderr
    assert 'Traceback' not in out.stderr, out.stderr
