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
The closed loop of the multi-process fault and load tests: its nodes, monitor and figures.

* :class:`Loop`: the node processes of one test (``rectifier_ros.testing.processes``,
  started on config/leech.yaml in a namespace of their own) plus its :class:`Monitor`;
  the ``loop`` / ``loop_factory`` fixtures of conftest.py create one and clean everything
  up, also when the test fails.
* :class:`Monitor`: a node in the test process, spun by a background thread, recording
  ``joint_commands``, ``joint_states``, ``odom`` (monotonic receive time, and header stamp
  in seconds since the monitor started), ``gait`` and ``/diagnostics`` of the loop's
  namespace.
* Stream figures (rate, largest stamp gap, largest position step relative to a velocity
  bound), computed on header stamps, i.e. on the node clock of the publisher, and the
  bounds the tests hold them to.

Every wait is bounded (:func:`wait_for`).
"""

import itertools
import json
import math
import os
from pathlib import Path
import signal
import time

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rectifier_ros.nodes.ros_util import LATCHED_QOS
from rectifier_ros.testing.harness import SpinningNode
from rectifier_ros.testing.processes import EXIT_TIMEOUT, NodeProcess

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / 'config' / 'leech.yaml'
_COUNTER = itertools.count()

#: Reliable, volatile, deep: the monitor queues bursts instead of dropping them.
RECORD_QOS = QoSProfile(depth=500, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


def wait_for(predicate, timeout, what, poll=0.02):
    """Poll ``predicate()`` until truthy; fail the test with ``what`` after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout:g} s waiting for {what}')
        time.sleep(poll)


class Stream:
    """Messages of one JointState-like topic: receive time, stamp, positions, ..."""

    def __init__(self):
        """Start empty."""
        self.rows = []

    def add(self, recv, stamp, position, velocity=(), effort=()):
        """Record one message (called from the spin thread)."""
        self.rows.append((recv, stamp, np.array(position, dtype=float),
                          np.array(velocity, dtype=float), np.array(effort, dtype=float)))

    def __len__(self):
        """Return the number of messages so far."""
        return len(self.rows)

    def since(self, recv_time):
        """Rows received at or after ``recv_time`` (monotonic s)."""
        return [r for r in list(self.rows) if r[0] >= recv_time]

    def between(self, t0, t1):
        """Rows received in ``[t0, t1)`` (monotonic s)."""
        return [r for r in list(self.rows) if t0 <= r[0] < t1]

    def last(self):
        """Return the last row, or None."""
        rows = self.rows
        return rows[-1] if rows else None


def arrays(rows):
    """Return stamps (s), positions, velocities, efforts as arrays from rows."""
    if not rows:
        return np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0))
    return (np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
            np.array([r[3] for r in rows]), np.array([r[4] for r in rows]))


def stream_figures(rows, vmax=None):
    """
    Return the rate (Hz, stamps), largest stamp gap (s) and largest step ratio.

    ``rate_hz_ticking`` is the rate over the stamps less the longest gap (the messages
    and time across it left out): a single stall of the whole machine (a VM that does not
    run the processes for ~0.33 s, docs/reliability.md), which ``max_gap`` bounds on its
    own, costs the plain rate ~6 % over a 5 s window; a second stall, or a slow tick
    rate, still shows.

    The step ratio is ``max |p_k+1 - p_k| / (vmax (t_k+1 - t_k))`` over joints and
    consecutive messages: by the mean value theorem it is at most 1 when every joint's
    speed stays below ``vmax`` between the two stamps, whatever was lost in between.
    """
    t, p, v, _ = arrays(rows)
    out = {'count': len(rows), 'rate_hz': float('nan'), 'max_gap': float('nan'),
           'step_ratio': float('nan'), 'max_step': float('nan'), 'finite': True}
    if len(rows) < 2:
        return out
    dt = np.diff(t)
    out['rate_hz'] = (len(rows) - 1) / (t[-1] - t[0]) if t[-1] > t[0] else float('nan')
    out['max_gap'] = float(dt.max())
    ticking = t[-1] - t[0] - out['max_gap']
    out['rate_hz_ticking'] = (len(rows) - 2) / ticking if ticking > 0 else float('nan')
    out['max_gap_at'] = float(t[int(np.argmax(dt))])      # stamp where the gap starts
    out['min_gap'] = float(dt.min())
    out['finite'] = bool(np.all(np.isfinite(p)) and np.all(np.isfinite(v)))
    steps = np.abs(np.diff(p, axis=0)).max(axis=1)
    out['max_step'] = float(steps.max())
    if vmax is not None:
        out['step_ratio'] = float(np.max(steps / (vmax * np.maximum(dt, 1e-9))))
    return out


def gait_of(msg):
    """Recover the gait of a ``gait`` message (TrajectoryFit: omega, offset, phi_hat, ...)."""
    from rectifier_ros.core.harmonic import fit_trajectory
    from rectifier_ros.nodes.messages import trajectory_arrays
    a = trajectory_arrays(msg)
    return fit_trajectory(a.t, a.positions, a.velocities, a.accelerations, a.efforts)


def max_velocity(fit):
    """Largest joint speed of a settled gait, ``max_i |phi_hat_i| omega``."""
    return float(np.abs(fit.phi_hat).max() * fit.omega)


def harmonic_fit(rows, omega):
    """
    Least-squares fit ``p(t) = a + Re[p_hat e^{j omega t}]`` of each joint's commands.

    Returns ``(amplitudes, max residual)``: the stream is the gait at ``omega`` when the
    amplitudes are the gait's and the residual is at rounding level.
    """
    t, p, _, _ = arrays(rows)
    t = t - t[0]
    basis = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    coef, *_ = np.linalg.lstsq(basis, p, rcond=None)
    residual = float(np.abs(basis @ coef - p).max())
    return np.hypot(coef[1], coef[2]), residual


class Monitor(SpinningNode):
    """Record the loop's topics in the test process (own Context, spin thread)."""

    def __init__(self, namespace):
        """Create the monitor node in ``namespace`` and start spinning it."""
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
        super().__init__('fault_monitor', namespace=namespace, period=0.05)
        self.namespace = namespace
        self.epoch_ns = time.time_ns()
        self.commands, self.states = Stream(), Stream()
        self.odom = []            # (recv, stamp, x, y, vx)
        self.gaits = []           # (recv, msg)
        self.diagnostics = []     # (recv, status name, level, message, values)
        self._relays = []
        n = self.node
        n.create_subscription(JointState, 'joint_commands',
                              lambda m: self._on_joint_state(self.commands, m), RECORD_QOS)
        n.create_subscription(JointState, 'joint_states',
                              lambda m: self._on_joint_state(self.states, m), RECORD_QOS)
        n.create_subscription(Odometry, 'odom', self._on_odom, RECORD_QOS)
        n.create_subscription(JointTrajectory, 'gait', self._on_gait, LATCHED_QOS)
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 50)
        self.start()

    def _stamp(self, msg):
        # Seconds since the monitor started: an epoch stamp (~1.8e9 s) as a float64 would
        # carry only ~2e-7 s of resolution, a 3e-6 rad error at these joint speeds.
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        return (ns - self.epoch_ns) * 1e-9

    def stamp_of(self, monotonic):
        """Convert a monotonic time of the test process to the monitor's stamp seconds."""
        return (time.time_ns() - self.epoch_ns) * 1e-9 - (time.monotonic() - monotonic)

    def _on_joint_state(self, stream, msg):
        stream.add(time.monotonic(), self._stamp(msg), msg.position, msg.velocity, msg.effort)

    def _on_odom(self, msg):
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        self.odom.append((time.monotonic(), self._stamp(msg), p.x, p.y, v.x))

    def _on_gait(self, msg):
        self.gaits.append((time.monotonic(), msg))

    def _on_diagnostics(self, msg):
        now = time.monotonic()
        for status in msg.status:
            if status.hardware_id.startswith(self.namespace + '/'):
                values = {kv.key: kv.value for kv in status.values}
                values['_stamp'] = self._stamp(msg)
                self.diagnostics.append((now, status.hardware_id, status.level,
                                         status.message, values))

    def last_diagnostics(self, node_name, since=-math.inf):
        """Values of the last /diagnostics status of ``node_name`` received after ``since``."""
        fq = f'{self.namespace}/{node_name}'
        for recv, hw, level, message, values in reversed(list(self.diagnostics)):
            if hw == fq and recv >= since:
                return dict(values, _level=level, _message=message, _recv=recv)
        return None

    def publishers(self, topic):
        """Return the number of publishers of ``topic`` (relative) the monitor has discovered."""
        return self.node.count_publishers(f'{self.namespace}/{topic}')

    def subscribers(self, topic):
        """Return the number of subscribers of ``topic`` (relative) discovered."""
        return self.node.count_subscribers(f'{self.namespace}/{topic}')

    def relay_gait(self, msg, topic):
        """Publish ``msg`` latched on ``topic`` (relative); keep the publisher alive."""
        from trajectory_msgs.msg import JointTrajectory
        pub = self.node.create_publisher(JointTrajectory, topic, LATCHED_QOS)
        pub.publish(msg)
        self._relays.append(pub)
        return pub

    def call(self, srv_type, name, request, timeout=20.0):
        """Call a service of the loop (relative ``name``) and return the response."""
        client = self.node.create_client(srv_type, name)
        try:
            wait_for(client.service_is_ready, timeout, f'service {name}')
            future = client.call_async(request)
            wait_for(future.done, timeout, f'an answer from {name}')
            return future.result()
        finally:
            self.node.destroy_client(client)


#: Parameters of the closed loop of the fault tests (on top of config/leech.yaml).
PLANNER_PARAMS = {}
#: The twist regulator is off: these tests check that the stream *is* the latched gait
#: (to 1e-6); the regulator's trims under dropouts are test_node_regulator's, and
#: test_plant_fast_gait_process runs it as users do.
OSCILLATOR_PARAMS = {'rate_hz': 100.0, 'transition_time': 1.0, 'regulator.enabled': False}
PLANT_PARAMS = {'scenario': str(SCENARIO), 'dynamics': 'bilinear', 'input_mode': 'shape',
                'publish_clock': False, 'real_time_factor': 1.0, 'publish_rate': 100.0}

RATE_HZ = OSCILLATOR_PARAMS['rate_hz']
#: The benchmark's bound on the command rate: 95 % of nominal.
MIN_RATE_HZ = 0.95 * RATE_HZ
#: Largest stamp gap tolerated (s): below the plant's command_timeout (0.5 s), so a gap never
#: makes the plant drop the stream, and above the single stalls of a few tenths of a second
#: that two cores shared with other test runs cause (docs/reliability.md).
GAP_BOUND = 0.4
TRANSITION = OSCILLATOR_PARAMS['transition_time']


def report(test, **figures):
    """Print the measured figures of a test on one line (collected for docs/reliability.md)."""
    def clean(x):
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (float, np.floating)):
            return float(f'{float(x):.6g}')
        return x
    print(f'reliability figures {test}: {json.dumps(clean(figures), sort_keys=True)}')


class Loop:
    """Processes of one test in their own namespace, and the monitor recording them."""

    DEFAULTS = {'gait_planner': PLANNER_PARAMS, 'cpg_oscillator': OSCILLATOR_PARAMS,
                'plant_sim': PLANT_PARAMS}

    def __init__(self, params_file=SCENARIO):
        """Create the monitor in a fresh namespace; start nothing yet."""
        self.namespace = f'/faults_{os.getpid()}_{next(_COUNTER)}'
        self.params_file = Path(params_file)
        self.monitor = Monitor(self.namespace)
        self.procs = []
        self.running = {}

    def start(self, name, args=(), ros_args=(), nice=0, **params):
        """
        Start node ``name`` with the loop's defaults updated by ``params``.

        ``args`` follow the module name, ``ros_args`` the parameters (e.g. remappings);
        ``nice`` lowers the process priority (a background solver).
        """
        values = dict(self.DEFAULTS[name])
        if name == 'plant_sim':
            values['scenario'] = str(self.params_file)
        values.update(params)
        proc = NodeProcess(name, values, self.namespace, args=args, root=ROOT,
                           params_file=self.params_file, ros_args=ros_args, nice=nice)
        self.procs.append(proc)
        self.running[name] = proc
        return proc

    def check_alive(self):
        """Fail the test, with its output, if a started node exited unexpectedly."""
        for name, proc in self.running.items():
            if not proc.alive:
                pytest.fail(f'{name} exited with {proc.proc.returncode}:\n'
                            f'{proc.text()[-3000:]}')

    def wait(self, predicate, timeout, what):
        """:func:`wait_for` that also fails at once if a node died."""
        def check():
            self.check_alive()
            return predicate()
        return wait_for(check, timeout, what)

    def settle(self, seconds):
        """Let the loop run for ``seconds`` (wall), checking that every node lives."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.check_alive()
            time.sleep(min(0.05, max(end - time.monotonic(), 0.0)))

    def kill(self, name):
        """SIGKILL node ``name``; return the monotonic time of the kill."""
        proc = self.running.pop(name)
        t = time.monotonic()
        proc.kill()
        return t

    def stop(self, name, sig):
        """Stop node ``name`` with ``sig``; assert exit status 0 and no traceback."""
        proc = self.running.pop(name)
        rc = proc.stop(sig, EXIT_TIMEOUT)
        text = proc.text()
        assert not proc.timed_out, (f'{name} did not exit within {EXIT_TIMEOUT} s of '
                                    f'{signal.Signals(sig).name}:\n{text[-3000:]}')
        assert rc == 0, f'{name} exited with {rc} on {signal.Signals(sig).name}:\n{text[-3000:]}'
        assert 'Traceback' not in text, text[-3000:]
        return rc

    def close(self):
        """Kill whatever still runs and shut the monitor down."""
        try:
            for proc in self.procs:
                proc.close()
        finally:
            self.monitor.close()
