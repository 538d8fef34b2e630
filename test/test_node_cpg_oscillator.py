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
The cpg_oscillator node in-process (own rclpy Context per test, style.md 1.7).

Most tests drive the node with simulated time: the test publishes ``/clock`` on
a 10 ms grid and waits for each tick, so stamps and values are deterministic and
no assertion depends on wall-clock timing.  DDS stays local (conftest.py).
"""

from array import array
import math
import os
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rectifier_ros.core.cpg import CPG
from rectifier_ros.core.cpg_target import GaitTarget
from rectifier_ros.core.gait import Gait
from rectifier_ros.core.harmonic import fit_harmonic, fit_trajectory
from rectifier_ros.nodes.cpg_oscillator import CpgOscillator
from rectifier_ros.nodes.messages import duration_msg, gait_to_trajectory, time_msg
from rectifier_ros.nodes.messages import trajectory_arrays
from rectifier_ros.nodes.ros_util import CLOCK_QOS, executor_factory, LATCHED_QOS
from rectifier_ros.testing.harness import NodeHarness
from rectifier_ros.testing.processes import NodeProcess
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

N = 6
TICK = 10_000_000  # ns, rate_hz = 100
NS = 1_000_000_000


def wave(period, amp_head, amp_tail, lag, offset=0.05, n=N, effort=True):
    """Leech-like travelling wave as a core Gait (B = I, eta = offset)."""
    s = np.linspace(0, 1, n)
    theta_hat = (amp_head + (amp_tail - amp_head) * s) * np.exp(-1j * lag * s)
    u_hat = (0.02 if effort else 0.0) * np.exp(-1j * (lag * s - 0.5))
    return Gait(omega=2 * np.pi / period, u_hat=u_hat * np.ones(n), theta_hat=theta_hat,
                eta=offset * np.sin(np.pi * s), B=np.eye(n),
                joint_names=tuple(f'seg{k}' for k in range(n)))


# Periods on the 10 ms tick grid (128, 80, 64 ticks) so that one period of
# published samples is exactly one uniformly sampled period.
POWER = wave(1.28, 0.05, 0.25, 2 * np.pi)
SHAPE = wave(0.80, 0.15, 0.15, 1.3 * np.pi, offset=-0.02)
FAST = wave(0.64, 0.08, 0.30, 2 * np.pi)


class Rig(NodeHarness):
    """The oscillator plus a helper node (planner stand-in, probe, /clock) on one executor."""

    def __init__(self, ctx, params=(), sim=True, namespace=None, cli_args=None,
                 executor='single', tick=TICK):
        super().__init__(ctx, probe_name='cpg_test_rig', probe_namespace=namespace,
                         executor=executor_factory(executor), period=0.005)
        self.ctx, self.sim, self.tick = ctx, sim, tick
        self.aux = self.probe
        self.gait_pub = self.aux.create_publisher(JointTrajectory, 'gait', LATCHED_QOS)
        self.clock_pub = self.aux.create_publisher(Clock, '/clock', CLOCK_QOS)
        self.js, self.arrays, self.windows, self.diag = [], [], [], []
        topic = 'joint_commands'
        self.aux.create_subscription(JointState, topic, self._on_js, 200)
        self.aux.create_subscription(Float64MultiArray, 'commands',
                                     lambda m: self.arrays.append(np.array(m.data)), 200)
        self.aux.create_subscription(JointTrajectory, 'joint_trajectory',
                                     self.windows.append, 50)
        self.aux.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 10)
        self.params = list(params) + ([Parameter('use_sim_time', value=True)] if sim else [])
        self.namespace, self.cli_args = namespace, cli_args
        self.osc = None
        self.now = NS  # simulated time starts at 1 s (0 means "uninitialized")

    def _on_js(self, msg):
        stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        self.js.append((stamp, np.array(msg.position), np.array(msg.velocity),
                        np.array(msg.effort), list(msg.name)))

    def start_oscillator(self):
        kwargs = {'context': self.ctx, 'parameter_overrides': self.params}
        if self.namespace:
            kwargs['namespace'] = self.namespace
        if self.cli_args:
            kwargs['cli_args'] = self.cli_args
        self.osc = self.add(CpgOscillator(**kwargs))
        if self.sim:
            self.clock_pub.publish(Clock(clock=time_msg(self.now)))
            assert self.spin_until(lambda: self.osc.get_clock().now().nanoseconds >= self.now)
        return self.osc

    def spin_until(self, predicate, timeout=3.0):
        return super().spin_until(predicate, timeout)

    def publish_gait(self, msg, accept=True):
        before = self.osc.counters['gaits_received'] if self.osc else 0
        self.gait_pub.publish(msg)
        if self.osc is not None:
            assert self.spin_until(lambda: self.osc.counters['gaits_received'] > before, 10.0)

    def advance(self, seconds, expect=True):
        """Step simulated time on the tick grid, waiting for each published command."""
        for _ in range(int(round(seconds * NS / self.tick))):
            self.now += self.tick
            self.clock_pub.publish(Clock(clock=time_msg(self.now)))
            assert self.spin_until(lambda: self.osc.get_clock().now().nanoseconds >= self.now)
            if expect:
                assert self.spin_until(lambda: self.js and self.js[-1][0] >= self.now, 2.0)

    def call(self, service):
        client = self.aux.create_client(Trigger, service)
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(Trigger.Request())
        assert self.spin_until(future.done, 5.0)
        self.aux.destroy_client(client)
        return future.result()

    def stream(self, since=0):
        """(stamps [s], positions, velocities) of the JointStates received."""
        rows = self.js[since:]
        return (np.array([r[0] for r in rows]) / NS, np.array([r[1] for r in rows]),
                np.array([r[2] for r in rows]))


@pytest.fixture
def rig_factory(ros_context):
    rigs = []

    def make(**kwargs):
        rigs.append(Rig(ros_context, **kwargs))
        return rigs[-1]

    yield make
    for rig in rigs:
        rig.close()


def P(name, value):
    return Parameter(name, value=value)


def accel_bound(transition_time, gaits):
    """Bound of |phi''| across settled-to-settled transitions (see test_cpg.py)."""
    from rectifier_ros.core.cpg_law import settling_rate
    lam = settling_rate(transition_time)
    amps = [np.abs(g.phi_hat) for g in gaits]
    offs = [g.phi_offset for g in gaits]
    d_c = max(np.abs(a - b).max() for a, b in zip(offs, offs[1:]))
    d_r = max(max(a.max() for a in amps), max(np.abs(a - b).max() for a, b in zip(amps,
                                                                                  amps[1:])))
    w_max = max(g.omega for g in gaits)
    d_w = max(abs(a.omega - b.omega) for a, b in zip(gaits, gaits[1:]))
    r_max = max(a.max() for a in amps)
    psid = w_max + lam * np.pi / math.e
    return (lam ** 2 * (d_c + d_r) + 2 * lam * d_r / math.e * psid
            + r_max * (lam * d_w / math.e + lam ** 2 * np.pi) + r_max * psid ** 2)


def assert_continuous(t, p, v, amax):
    """No step in position or velocity between consecutive commands (see test_cpg.py)."""
    dt = np.diff(t)[:, None]
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v))
    assert np.all(np.abs(np.diff(p, axis=0) - 0.5 * (v[1:] + v[:-1]) * dt)
                  <= amax * dt * dt + 1e-12)
    assert np.all(np.abs(np.diff(v, axis=0)) <= 1.05 * amax * dt + 1e-12)


def test_late_joiner_gets_the_latched_gait_and_stamps_hold_exactly(rig_factory):
    rig = rig_factory(params=[P('transition_time', 1.0)])
    msg = gait_to_trajectory(POWER, 64)
    rig.gait_pub.publish(msg)  # published before the oscillator exists
    rig.spin_until(lambda: False, 0.2)
    osc = rig.start_oscillator()
    assert rig.spin_until(lambda: osc.counters['gaits_accepted'] == 1)
    rig.advance(2.0)
    t, p, v = rig.stream()
    assert rig.js[-1][4] == list(POWER.joint_names)
    stamps = np.array([r[0] for r in rig.js])
    assert np.all(np.diff(stamps) == TICK)  # one command per tick, stamped on the grid
    # Replay the core CPG at the published stamps: the stream is exactly the CPG
    # evaluated at each stamp, i.e. every message holds at its stamp.
    arrays = trajectory_arrays(msg)
    fit = fit_trajectory(arrays.t, arrays.positions, arrays.velocities,
                         arrays.accelerations, arrays.efforts)
    cpg = CPG(N, transition_time=1.0)
    cpg.set_gait(GaitTarget.from_fit(fit))
    cpg.start()
    ref = [cpg.step(0.0).position] + [cpg.step(d).position for d in np.diff(t)]
    np.testing.assert_allclose(p, np.array(ref), rtol=0, atol=1e-12)
    np.testing.assert_allclose(rig.js[-1][3], cpg.last.effort, atol=1e-12)


def test_rate_and_stamps_on_the_wall_clock(rig_factory):
    rig = rig_factory(params=[P('rate_hz', 200.0)], sim=False)
    rig.gait_pub.publish(gait_to_trajectory(FAST, 32))
    rig.start_oscillator()
    rig.spin_until(lambda: False, 1.5)
    stamps = np.array([r[0] for r in rig.js])
    # Liveness, not timing: 1.5 s at 200 Hz is 300 commands; a loaded 2-core
    # machine must still deliver a third of them.  Stamps strictly increase.
    assert len(stamps) >= 100
    assert np.all(np.diff(stamps) > 0)
    assert np.all(np.isfinite(np.array([r[1] for r in rig.js])))
    level, message, values = rig.osc.diagnostics()
    assert values['ticks'] >= len(stamps) and values['rate_hz'] > 0


def test_gait_changes_mid_stream_are_smooth_and_lock_the_new_phase_lags(rig_factory):
    T = 1.0
    rig = rig_factory(params=[P('transition_time', T)])
    rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(2.56)
    rig.publish_gait(gait_to_trajectory(SHAPE, 40))
    rig.advance(2.4)
    rig.publish_gait(gait_to_trajectory(FAST, 16))
    rig.advance(2.56)
    assert rig.osc.counters['gaits_accepted'] == 3
    t, p, v = rig.stream()
    assert_continuous(t, p, v, accel_bound(T, [POWER, SHAPE, FAST]))
    # After each transition_time the last period of commands is the new gait: one
    # harmonic with its amplitudes, offsets and phase differences (0.1 % settling
    # plus the tail of the transient).
    for end, gait in ((256, POWER), (496, SHAPE), (752, FAST)):
        ticks = int(round(gait.period * NS / TICK))
        fit = fit_harmonic(t[end - ticks:end], p[end - ticks:end], rtol=5e-3)
        assert fit.omega == pytest.approx(gait.omega, rel=1e-9)
        np.testing.assert_allclose(np.abs(fit.phasor), np.abs(gait.phi_hat), atol=5e-4)
        np.testing.assert_allclose(fit.offset, gait.phi_offset, atol=5e-4)
        lags = np.angle(fit.phasor * np.conj(fit.phasor[0]))
        want = np.angle(gait.phi_hat * np.conj(gait.phi_hat[0]))
        np.testing.assert_allclose(np.angle(np.exp(1j * (lags - want))), 0, atol=5e-3)


@pytest.fixture(scope='module')
def leech_plans():
    """Solver gaits of the leech: power, shape derivative, power at a higher speed."""
    from rectifier_ros.scenarios import load_scenario
    scenario = load_scenario('leech')
    plans = [scenario.plan(objective='power'), scenario.plan(objective='shape_rate'),
             scenario.plan(objective='power', speed=-0.3)]
    assert all(p.status == 'ok' for p in plans)
    return [p.gait for p in plans]


def test_leech_power_shape_speed_changes_are_smooth_at_500hz(rig_factory, leech_plans):
    T = 0.4
    rig = rig_factory(params=[P('transition_time', T), P('rate_hz', 500.0)], tick=2_000_000)
    rig.start_oscillator()
    for gait in leech_plans:
        rig.publish_gait(gait_to_trajectory(gait, 64))
        rig.advance(0.6)
    assert rig.osc.counters['gaits_accepted'] == 3
    t, p, v = rig.stream()
    assert len(t) == 900 and np.all(np.diff(t) == pytest.approx(0.002, abs=1e-12))
    assert_continuous(t, p, v, accel_bound(T, leech_plans))
    fast = leech_plans[-1]
    amp = np.hypot(p[-1] - fast.phi_offset, v[-1] / fast.omega)
    np.testing.assert_allclose(amp, np.abs(fast.phi_hat), atol=2e-3 * np.abs(fast.phi_hat).max())


def test_stop_and_start_services_fade_out_and_in(rig_factory):
    T = 0.5
    rig = rig_factory(params=[P('transition_time', T)])
    osc = rig.start_oscillator()
    reply = rig.call('cpg_oscillator/start')
    assert not reply.success and 'no gait' in reply.message
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(1.0)
    reply = rig.call('cpg_oscillator/stop')
    assert reply.success and 'stopping' in reply.message
    n0 = len(rig.js)
    rig.advance(T)
    amp = np.abs(POWER.phi_hat)
    # transition_time after stop: within 0.1 % of the amplitude of the nominal posture.
    assert np.all(np.abs(rig.js[-1][1] - POWER.phi_offset) <= 1e-3 * amp + 1e-9)
    assert np.any(np.abs(rig.js[n0 + 10][1] - POWER.phi_offset) > 1e-3 * amp)
    rig.advance(0.3)
    assert osc.cpg.state == 'stopped'
    reply = rig.call('cpg_oscillator/start')
    assert reply.success and 'fading in' in reply.message
    rig.advance(1.0)
    np.testing.assert_allclose(osc.cpg.amplitudes, amp, atol=1e-3 * amp.max())
    t, p, v = rig.stream()
    assert_continuous(t, p, v, accel_bound(T, [POWER, POWER]))


def _points(msg):
    return list(msg.points)


def malformed_gaits():
    """(label, message) pairs that must be rejected."""
    out = []

    def variant(label, mutate, gait=POWER, samples=32):
        msg = gait_to_trajectory(gait, samples)
        mutate(msg)
        out.append((label, msg))

    variant('mismatched arrays',
            lambda m: setattr(m.points[3], 'positions', array('d', [0.0] * (N - 1))))
    variant('partial velocities', lambda m: setattr(m.points[5], 'velocities', array('d')))
    variant('non-uniform times',
            lambda m: setattr(m.points[7], 'time_from_start', duration_msg(0.2805)))
    variant('non-increasing times', lambda m: setattr(m, 'points', _points(m)[::-1]))
    variant('too few samples', lambda m: setattr(m, 'points', _points(m)[:2]))
    variant('nan', lambda m: m.points[4].positions.__setitem__(2, float('nan')))
    variant('inf', lambda m: m.points[4].effort.__setitem__(0, float('inf')))
    variant('unknown joints', lambda m: setattr(m, 'joint_names',
                                                [f'x{k}' for k in range(N)]))
    variant('duplicate names', lambda m: setattr(m, 'joint_names',
                                                 ['seg0'] * 2 + list(m.joint_names[2:])))
    variant('other joint count', lambda m: None, gait=wave(1.28, 0.1, 0.1, 1.0, n=N + 2))
    variant('not one harmonic',
            lambda m: m.points[4].positions.__setitem__(0, m.points[4].positions[0] + 0.01))
    variant('absurd amplitude', lambda m: None, gait=wave(1.28, 1e7, 1e7, 1.0))
    variant('above 4 commands per period', lambda m: None, gait=wave(0.03, 0.1, 0.1, 1.0))
    variant('10^6 entries', lambda m: setattr(m.points[0], 'positions',
                                              array('d', bytes(8 * 10 ** 6))))
    huge = array('d', bytes(8 * 10 ** 6))
    variant('oversize message',
            lambda m: [setattr(p, 'positions', huge) for p in _points(m)[:3]])
    return out


def test_malformed_gaits_are_rejected_and_counted_while_streaming(rig_factory):
    rig = rig_factory(params=[P('transition_time', 0.5)])
    osc = rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(0.6)
    bad = malformed_gaits()
    reasons = []
    for label, msg in bad:
        rig.publish_gait(msg)
        reasons.append((label, osc.last_rejection))
        rig.advance(0.03)
    counters = osc.counters
    assert counters['gaits_received'] == 1 + len(bad)
    assert counters['gaits_accepted'] == 1
    assert counters['gaits_rejected'] == len(bad), reasons
    assert 'bytes' in reasons[-1][1] and 'points[0].positions' in reasons[-2][1]
    assert osc.cpg.target_omega == pytest.approx(POWER.omega, rel=1e-8)
    t, p, v = rig.stream()
    assert np.all(np.diff(t) > 0) and len(t) == 60 + 3 * len(bad)  # no tick missed
    assert_continuous(t, p, v, accel_bound(0.5, [POWER, POWER]))
    level, message, values = osc.diagnostics()
    assert values['gaits_rejected'] == len(bad) and values['last_rejection']


def test_limits_are_respected_and_the_reduced_speed_reported(rig_factory):
    rig = rig_factory(params=[P('transition_time', 0.5), P('position_limits', [0.2]),
                              P('velocity_limits', [0.3]), P('acceleration_limits', [3.0]),
                              P('planned_speed', -0.157)])
    osc = rig.start_oscillator()
    big = wave(1.28, 0.2, 0.3, 2 * np.pi, offset=0.0)
    rig.publish_gait(gait_to_trajectory(big, 64))
    rig.advance(2.56)
    t, p, v = rig.stream()
    assert np.abs(p).max() <= 0.2 * (1 + 1e-9)
    assert np.abs(v).max() <= 0.3 * (1 + 1e-9)
    assert (np.abs(np.diff(v, axis=0)) / np.diff(t)[:, None]).max() <= 3.0 * (1 + 1e-9)
    # s = min(0.9*0.2/0.3, 0.9*0.3/(0.3 w), 0.9*3/(0.3 w^2)) with w = 2 pi / 1.28.
    w = 2 * np.pi / 1.28
    s = min(0.9 * 0.2 / 0.3, 0.9 * 0.3 / (0.3 * w), 0.9 * 3.0 / (0.3 * w * w))
    assert osc.cpg.limit_scale == pytest.approx(s)
    # Scaled, not clipped: the last period is one harmonic of s times the plan.
    fit = fit_harmonic(t[-128:], p[-128:], rtol=1e-6)
    assert fit.is_single_harmonic
    np.testing.assert_allclose(np.abs(fit.phasor), s * np.abs(big.phi_hat), rtol=1e-6)
    assert rig.spin_until(lambda: rig.diag, 3.0)
    values = {kv.key: kv.value for kv in rig.diag[-1].status[0].values}
    assert float(values['amplitude_scale_applied']) == pytest.approx(s)
    assert float(values['speed_ratio']) == pytest.approx(s * s)
    assert float(values['achievable_speed']) == pytest.approx(s * s * -0.157)
    assert 'velocity limit' in values['limit_binding']


def test_rejected_parameters_keep_their_old_values(rig_factory):
    rig = rig_factory(params=[P('output', 'joint_state,float64_multi_array')])
    osc = rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(0.1)
    cases = [
        ([P('feedback_gain', 50.0)], 'feedback_gain'),
        ([P('transition_time', 30.0), P('feedback_gain', 1.0)], 'feedback_gain'),
        ([P('position_limits', [1.0, 2.0, 3.0])], 'position_limits has 3 entries'),
        ([P('velocity_limits', [0.5, -1.0, 1.0, 1.0, 1.0, 1.0])], 'velocity_limits'),
        ([P('output', 'bogus')], 'bogus'),
        ([P('output', ['joint_state', 'joint_state'])], 'twice'),
        ([P('rate_hz', 5000.0)], ''),
        ([P('joint_names', ['a'])], 'fixed at start-up'),
        ([P('rate_hz', 2.0)], 'commands per period'),
    ]
    for params, reason in cases:
        before = {p.name: osc.get_parameter(p.name).value for p in params}
        result = osc.set_parameters_atomically(params)
        assert not result.successful, params
        assert reason in result.reason
        for name, value in before.items():
            assert osc.get_parameter(name).value == value
    # A valid change is applied, through the parameter service as well.
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(rig.aux, 'cpg_oscillator')
    assert client.wait_for_services(timeout_sec=5.0)
    future = client.set_parameters([P('amplitude_scale', 0.5), P('rate_hz', 50.0)])
    assert rig.spin_until(future.done, 5.0)
    assert all(r.successful for r in future.result().results)
    np.testing.assert_allclose(osc.cpg.target_amplitudes, 0.5 * np.abs(POWER.phi_hat))
    n0 = len(rig.js)
    rig.advance(0.2, expect=False)
    stamps = np.array([r[0] for r in rig.js[n0:]])
    assert len(stamps) >= 8 and np.all(np.diff(stamps) == 2 * TICK)  # 50 Hz now
    assert len(rig.arrays) > 0


def test_every_output_type_and_phase_continuous_windows(rig_factory):
    rig = rig_factory(params=[P('output', ['joint_state', 'float64_multi_array',
                                           'joint_trajectory']),
                              P('window_duration', 0.5), P('transition_time', 0.5)])
    rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(SHAPE, 40))
    rig.advance(1.2)
    rig.spin_until(lambda: len(rig.arrays) >= len(rig.js), 1.0)
    pos = np.array([r[1] for r in rig.js])
    np.testing.assert_array_equal(np.array(rig.arrays[-50:]), pos[-50:])
    assert len(rig.js[-1][3]) == N  # effort published (the gait carries it)
    stamps = {r[0]: r[1] for r in rig.js}
    windows = rig.windows
    assert 4 <= len(windows) <= 6  # one every window_duration / 2
    for a, b in zip(windows, windows[1:]):
        sa = a.header.stamp.sec * NS + a.header.stamp.nanosec
        sb = b.header.stamp.sec * NS + b.header.stamp.nanosec
        assert sb - sa == NS // 4 and len(a.points) == 51
        np.testing.assert_allclose(np.array(a.points[0].positions), stamps[sa], atol=1e-12)
        # Points of consecutive windows at the same absolute times agree.
        shift = (sb - sa) // TICK
        for k in range(0, 51 - shift, 5):
            np.testing.assert_allclose(np.array(b.points[k].positions),
                                       np.array(a.points[k + shift].positions), atol=1e-12)
            np.testing.assert_allclose(np.array(b.points[k].velocities),
                                       np.array(a.points[k + shift].velocities), atol=1e-12)


def test_namespacing_and_remapping(rig_factory):
    rig = rig_factory(sim=False, namespace='robot1',
                      cli_args=['--ros-args', '-r', 'joint_commands:=cmd'])
    got = []
    rig.aux.create_subscription(JointState, '/robot1/cmd', got.append, 10)
    rig.gait_pub.publish(gait_to_trajectory(POWER, 32))
    osc = rig.start_oscillator()
    assert osc.get_fully_qualified_name() == '/robot1/cpg_oscillator'
    assert rig.spin_until(lambda: len(got) >= 5, 5.0)
    services = dict(osc.get_service_names_and_types())
    assert '/robot1/cpg_oscillator/start' in services
    assert '/robot1/cpg_oscillator/stop' in services

    def topics():
        return {name for name, _ in osc.get_publisher_names_and_types_by_node(
            'cpg_oscillator', '/robot1')}

    assert rig.spin_until(lambda: '/robot1/cmd' in topics(), 3.0)
    assert '/robot1/joint_commands' not in topics()
    assert osc.resolve_topic_name('gait') == '/robot1/gait'


def test_watchdog_fades_on_gait_timeout_and_on_a_stalled_clock(rig_factory):
    rig = rig_factory(params=[P('transition_time', 0.3), P('gait_timeout', 0.5),
                              P('clock_timeout', 0.3)])
    osc = rig.start_oscillator()
    msg = gait_to_trajectory(POWER, 64)
    rig.publish_gait(msg)
    rig.advance(0.4)
    assert osc.watchdog == ''
    rig.advance(0.5)
    assert osc.watchdog.startswith('no valid gait')
    amp = np.abs(POWER.phi_hat)
    rig.advance(0.4)
    assert np.all(np.abs(rig.js[-1][1] - POWER.phi_offset) <= 1e-3 * amp + 1e-9)
    level, message, values = osc.diagnostics()
    assert 'watchdog' in message
    rig.publish_gait(msg)  # a valid gait clears it
    rig.advance(0.05)
    assert osc.watchdog == '' and osc.cpg.running
    rig.advance(0.3)
    # /clock stops: the watchdog fades out on the wall clock, stamps keep increasing.
    last_sim = rig.js[-1][0]
    assert rig.spin_until(lambda: osc.watchdog.startswith('node clock stalled'), 3.0)
    assert rig.spin_until(lambda: len(rig.js) > 0 and rig.js[-1][0] > last_sim + NS // 2, 3.0)
    assert not osc.cpg.running
    tail = [r for r in rig.js if r[0] > last_sim]
    assert np.all(np.diff([r[0] for r in tail]) > 0)
    rig.advance(0.02, expect=False)  # /clock resumes: the hold clears
    assert rig.spin_until(lambda: osc.watchdog == '', 2.0)


def test_feedback_from_joint_states(rig_factory):
    rig = rig_factory(params=[P('feedback_gain', 2.0), P('transition_time', 1.0)])
    osc = rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(0.5)
    pub = rig.aux.create_publisher(JointState, 'joint_states', 10)
    names = list(POWER.joint_names)
    # A body lagging the commands by pi/2: sin(eps) = -1, and the 2 omega ripple of
    # the estimate is at most 1, so the correction is negative: the rhythm slows.
    psi = osc.cpg.phases
    y = POWER.phi_offset + np.abs(POWER.phi_hat) * np.cos(psi - np.pi / 2)
    pub.publish(JointState(name=names, position=list(y)))
    assert rig.spin_until(lambda: osc.cpg.feedback != 0.0, 3.0)
    assert osc.cpg.feedback < 0
    pub.publish(JointState(name=names, position=[0.0]))
    assert rig.spin_until(lambda: osc.counters['feedback_rejected'] == 1, 3.0)


def test_limits_load_from_a_scenario_style_params_file(rig_factory, tmp_path):
    path = tmp_path / 'scenario.yaml'
    # No model named: the family block is not the oscillator's, the gait's joints are driven.
    path.write_text('/**:\n  ros__parameters:\n'
                    '    objective: power\n    link_chain:\n      n_links: 18\n'
                    '    position_limits: [0.4]\n    velocity_limits: [1.5, 1.5, 1.5, 1.5, 1.5, '
                    '1.5]\n    rate_hz: 250.0\n')
    rig = rig_factory(cli_args=['--ros-args', '--params-file', str(path)])
    osc = rig.start_oscillator()
    assert osc.get_parameter('rate_hz').value == 250.0
    assert list(osc.get_parameter('position_limits').value) == [0.4]
    assert osc.get_parameter('model').value == ''
    assert not osc.has_parameter('objective') and not osc.has_parameter('link_chain.n_links')
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    assert list(osc.cpg.limits.velocity) == [1.5] * N


def test_events_executor_streams_too(rig_factory):
    rig = rig_factory(sim=False, executor='events')
    rig.gait_pub.publish(gait_to_trajectory(POWER, 32))
    rig.start_oscillator()
    assert rig.spin_until(lambda: len(rig.js) >= 20, 5.0)
    assert rig.osc.counters['gaits_accepted'] == 1


def test_console_entry_point_exits_cleanly_on_sigint_and_sigterm(ros_context):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    planner = rclpy.create_node('fake_planner', namespace='/entry_point_test',
                                context=ros_context)
    got = []
    planner.create_subscription(JointState, 'joint_commands', got.append, 10)
    planner.create_publisher(JointTrajectory, 'gait', LATCHED_QOS).publish(
        gait_to_trajectory(POWER, 32))
    executor = executor_factory('single')(context=ros_context)
    executor.add_node(planner)
    # SIGINT with the default (events) executor, SIGTERM with the single-threaded one,
    # each while streaming commands.
    try:
        for sig, extra in ((signal.SIGINT, []), (signal.SIGTERM, ['--executor=single'])):
            got.clear()
            proc = NodeProcess('cpg_oscillator', namespace='/entry_point_test', args=extra,
                               root=root)
            try:
                deadline = time.monotonic() + 10.0
                while len(got) < 20 and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=0.02)
                assert len(got) >= 20
                rc = proc.stop(sig, timeout=10)
            finally:
                proc.close()
            err = proc.stderr()
            assert not proc.timed_out, err
            assert rc == 0, err
            assert 'Traceback' not in err and 'FATAL' not in err, err
    finally:
        executor.shutdown()
        planner.destroy_node()


def test_configured_joint_names_reorder_and_filter_gaits(rig_factory):
    order = list(reversed(POWER.joint_names))
    rig = rig_factory(params=[P('joint_names', order)])
    osc = rig.start_oscillator()
    rig.publish_gait(gait_to_trajectory(POWER, 64))
    rig.advance(0.05)
    assert rig.js[-1][4] == order
    np.testing.assert_allclose(osc.cpg.target.offset, POWER.phi_offset[::-1], atol=1e-8)
    rig.publish_gait(gait_to_trajectory(wave(1.28, 0.1, 0.1, 1.0, n=N - 1), 64))
    assert osc.counters['gaits_rejected'] == 1 and 'missing' in osc.last_rejection


def _mutated_gait(data):
    """Draw a gait message with a random mix of defects (or none)."""
    from hypothesis import strategies as st
    msg = gait_to_trajectory(POWER, data.draw(st.integers(3, 40), label='samples'))
    points = list(msg.points)
    for _ in range(data.draw(st.integers(0, 3), label='defects')):
        kind = data.draw(st.sampled_from(
            ['length', 'value', 'time', 'names', 'points', 'clear', 'stamp', 'scale']),
            label='kind')
        k = data.draw(st.integers(0, len(points) - 1)) if points else 0
        field = data.draw(st.sampled_from(['positions', 'velocities', 'accelerations',
                                           'effort']))
        if kind == 'length' and points:
            size = data.draw(st.integers(0, 2 * N))
            setattr(points[k], field, array('d', [0.1] * size))
        elif kind == 'value' and points and len(getattr(points[k], field)):
            value = data.draw(st.sampled_from([float('nan'), float('inf'), -float('inf'),
                                               1e300, -1e-300, 0.0]))
            getattr(points[k], field)[0] = value
        elif kind == 'time' and points:
            sec = data.draw(st.integers(-2, 3))
            nsec = data.draw(st.integers(0, NS - 1))
            points[k].time_from_start.sec, points[k].time_from_start.nanosec = sec, nsec
        elif kind == 'names':
            msg.joint_names = data.draw(st.lists(st.sampled_from(
                ['seg0', 'seg1', 'seg2', 'seg3', 'seg4', 'seg5', 'x', '']), max_size=8))
        elif kind == 'points':
            points = data.draw(st.permutations(points))[:data.draw(st.integers(0, len(points)))]
        elif kind == 'clear' and points:
            for p in points:
                setattr(p, field, array('d'))
        elif kind == 'stamp':
            msg.header.stamp.sec = data.draw(st.integers(0, 2 ** 31 - 1))
        elif kind == 'scale':  # a consistent gait of absurd size
            factor = data.draw(st.sampled_from([1e5, 1e12, 1e300]))
            for p in points:
                for name in ('positions', 'velocities', 'accelerations', 'effort'):
                    setattr(p, name, array('d', [x * factor for x in getattr(p, name)]))
    msg.points = points
    return msg


def test_feedback_gain_and_transition_time_change_together_in_either_direction(ros_context):
    # Each CPG setter checks the gain against the rate in force: a higher gain with a
    # shorter transition, and a lower gain with a longer one, both reach the CPG.
    from rclpy.serialization import serialize_message
    from rectifier_ros.core.cpg_law import settling_rate
    osc = CpgOscillator(context=ros_context, parameter_overrides=[P('transition_time', 2.0)])
    try:
        osc._on_gait(serialize_message(gait_to_trajectory(POWER, 32)))
        cpg = osc.cpg
        cpg.step(1.0)  # amplitudes faded in: the phase correction has weights
        for T, gain in ((0.5, 10.0), (2.0, 1.0)):
            result = osc.set_parameters_atomically([P('transition_time', T),
                                                    P('feedback_gain', gain)])
            assert result.successful
            assert cpg.transition_time == T
            assert cpg.rate == pytest.approx(settling_rate(T))
            # the body leads by 0.3 rad: the correction is within the gain and not zero
            fb = cpg.set_feedback(cpg.offsets + cpg.amplitudes * np.cos(cpg.phases + 0.3))
            assert 0.0 < abs(fb) <= gain
    finally:
        osc.destroy_node()


def test_fuzzed_gait_messages_are_accepted_or_counted_never_crash(ros_context):
    from hypothesis import given, HealthCheck, settings, strategies as st
    from rclpy.serialization import serialize_message
    osc = CpgOscillator(context=ros_context)
    try:
        osc._on_gait(serialize_message(gait_to_trajectory(POWER, 32)))
        assert osc.counters['gaits_accepted'] == 1

        @settings(max_examples=150, deadline=None,
                  suppress_health_check=[HealthCheck.function_scoped_fixture])
        @given(st.data())
        def fuzz(data):
            before = osc.counters
            osc._on_gait(serialize_message(_mutated_gait(data)))
            after = osc.counters
            assert after['gaits_received'] == before['gaits_received'] + 1
            assert (after['gaits_accepted'] + after['gaits_rejected']
                    == before['gaits_accepted'] + before['gaits_rejected'] + 1)
            if after['gaits_rejected'] > before['gaits_rejected']:
                assert osc.last_rejection
            out = osc.cpg.step(0.01)
            for arr in (out.position, out.velocity, out.acceleration, out.effort):
                assert np.all(np.isfinite(arr))
            assert np.isfinite(osc.cpg.target_omega) and osc.cpg.target_omega > 0

        fuzz()
    finally:
        osc.destroy_node()
