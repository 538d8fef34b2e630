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
plant_sim streamed in process on a fake clock: fast gaits, fresh starts, resets (no spinning).

The node's command path (CommandStream -> reference -> joint servo -> stepper) is driven
as the oscillator drives it: commands stamped on the node clock with the gait's position,
velocity and effort at ``rate`` Hz, delivered ``delay`` s (plus a seeded jitter) later, taken
in when the integrator next steps; the clocks are numbers the test advances, so nothing
depends on the machine.  The shipped link-chain scenarios on their nonlinear plant in shape
mode, joined at full speed (a plant started, or reset, under a running oscillator), and a
regulated stream through deschedules of the plant (:class:`DescheduledStream`).
"""

import math

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rectifier_ros.core.amplitude import gait_amplitudes
from rectifier_ros.core.cpg import CPG, GaitTarget
from rectifier_ros.core.reference import sample_reference
from rectifier_ros.nodes.plant_sim import PlantSim, TICK_BUDGET
from rectifier_ros.scenarios import available_scenarios, find_scenario, list_objectives
from rectifier_ros.scenarios import load_scenario, read_parameters
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

BASE_NS = 1_700_000_000 * 1_000_000_000
#: The oscillator's default command rate and its fewest commands per period.
RATE_HZ = 100.0
OMEGA_MAX = 2 * math.pi * RATE_HZ / 4
LINK_CHAIN = [name for name in available_scenarios()
              if read_parameters(find_scenario(name)).get('model') == 'link_chain']


class GaitStream:
    """Stream a gait into a real-time PlantSim on a fake clock (wall = node clock = stream)."""

    def __init__(self, node, names, rate=RATE_HZ, delay=0.002, jitter=0.0, seed=0):
        self.node, self.names, self.rate = node, names, rate
        self.delay, self.jitter = delay, jitter
        self.rng = np.random.default_rng(seed)
        self.wall = 0.0
        self.k = 0
        node._clock_now = lambda: (self.wall, BASE_NS + int(round(self.wall * 1e9)))
        node._anchor(wall=0.0)

    def reset(self):
        """Call ~/reset as a client would, the stream going on."""
        response = self.node._on_reset(Trigger.Request(), Trigger.Response())
        assert response.success, response.message
        self.node._anchor(wall=self.wall)

    def run(self, gait, duration, phase=0.0):
        """
        Stream ``gait`` (its time shifted by ``phase`` rad) for ``duration`` s.

        Returns ``(times, phi, want)``: the joint positions after every tick and the
        gait's at the same instants of the stream.
        """
        node = self.node
        cfg = node._cfg
        tick = cfg.steps_per_publish
        shift = phase / gait.omega
        times, phi, want = [], [], []
        end = self.wall + duration
        while self.wall < end - 1e-9:
            while True:
                t_k = self.k / self.rate
                arrival = t_k + self.delay + self.rng.uniform(0.0, self.jitter)
                if arrival > self.wall + 1e-12:
                    break
                s = gait.sample(t_k + shift)
                msg = JointState(name=self.names, position=s['phi'].tolist(),
                                 velocity=s['phi_dot'].tolist(), effort=s['u'].tolist())
                ns = BASE_NS + int(round(t_k * 1e9))
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                node._on_command(msg)
                self.k += 1
            node._advance(tick)
            self.wall += tick * cfg.dt
            x = node._stepper.x
            assert np.all(np.isfinite(x)), f'non-finite state at t = {node._stepper.t}'
            times.append(self.wall)
            phi.append(cfg.plant.B.T @ node._stepper.theta)
            want.append(gait.sample(self.wall + shift)['phi'])
        return np.array(times), np.array(phi), np.array(want)


def shape_plant(context, scenario, dynamics='nonlinear'):
    return PlantSim(context=context, parameter_overrides=[
        Parameter('scenario', value=scenario), Parameter('dynamics', value=dynamics),
        Parameter('input_mode', value='shape'), Parameter('real_time_factor', value=1.0)])


def planned(scenario, objective, speed):
    """Return the gait the planner publishes, or None (refused: status, amplitude)."""
    result = scenario.plan(objective=objective, speed=speed)
    if result.status != 'ok':
        return None
    return result.gait


@pytest.mark.parametrize('speed', [-0.4, -0.5])
def test_fresh_start_into_a_fast_leech_stream_stays_finite_and_tracks(ros_context, speed):
    """
    The new-user trial, deterministically: a fresh plant joins the 53-67 rad/s leech gait.

    The stream runs at full amplitude (0.50 rad) when the plant starts, at eight arrival
    phases over the period and with 0 or 3 ms of delivery jitter.  The nonlinear plant
    engaged it with an offset faded out beneath the moving stream, which carried the
    reference to ~1.45 rad (2.9 A) half a period in and curled the body until the
    closed-loop spectral radius (240 1/s at rest) passed 4000 1/s: RK4 at 1 ms went
    non-finite 53-140 ms after the start at every phase.  Now the plant stays finite, the
    reference within the stream, and after the engage the joints track the gait to the
    servo's error (poles at 200 1/s, 66 rad/s, feedforward: measured 0.065 rad of 0.5).
    """
    sc = load_scenario('leech')
    gait = planned(sc, 'power', speed)
    assert gait.omega == pytest.approx({-0.4: 53.49, -0.5: 66.63}[speed], rel=0.01)
    assert gait_amplitudes(gait)['actuator_max'] == pytest.approx(0.50, abs=0.01)
    node = shape_plant(ros_context, 'leech')
    try:
        names = list(node._cfg.names)
        amp = float(np.abs(gait.phi_hat).max())
        for i, phase in enumerate(np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)):
            stream = GaitStream(node, names, jitter=0.003 * (i % 2), seed=i)
            stream.reset()
            times, phi, want = stream.run(gait, 1.0, phase)
            assert np.abs(phi).max() < 1.3 * amp, (phase, np.abs(phi).max())
            after = times > 0.6
            err = np.abs(phi[after] - want[after]).max()
            assert err < 0.25 * amp, (phase, err)
        stats = node.statistics()
        assert stats['commands_recoveries'] == 0 and stats['stream_refusal'] == ''
    finally:
        node.destroy_node()


def test_reset_under_a_fast_stream_and_a_restart_at_once(ros_context):
    """
    ~/reset while the -0.5 m/s gait streams: the plant joins it again, ten times over.

    A reset puts the plant at rest in the nominal posture while the stream goes on at
    full speed (it diverged again within 0.1 s): every reset is followed by a finite
    engage and tracking within the same bound as a fresh start.
    """
    gait = planned(load_scenario('leech'), 'power', -0.5)
    node = shape_plant(ros_context, 'leech')
    try:
        stream = GaitStream(node, list(node._cfg.names), jitter=0.002, seed=7)
        amp = float(np.abs(gait.phi_hat).max())
        for k in range(10):
            times, phi, want = stream.run(gait, 0.7 + 0.013 * k)
            after = times > times[0] + 0.6
            assert np.abs(phi[after] - want[after]).max() < 0.25 * amp, k
            stream.reset()
        assert node.statistics()['commands_resets'] == 10
    finally:
        node.destroy_node()


def _gaits(name, scenario, objective):
    """
    Return the planner's gaits of ``objective`` from the scenario's speed to the fastest.

    The fastest is where the frequency reaches what the oscillator streams at 100 Hz, as
    the planner's frequency grows with the speed: in proportion for power, its shape
    nearly fixed (leech: 22.0 rad/s and 0.525 rad at -0.157 m/s, 66.6 rad/s and 0.498 rad
    at -0.5), faster for others (the leech's shape objective passes 157 rad/s at half
    the speed so estimated: those gaits, beyond the oscillator, are refused by the plant).
    The leech is planned at every speed (0.05 s a plan); the bow posture (2-5 s a plan)
    at its own speed, the faster gaits that plan's frequency scaled.
    """
    base = scenario.plan(objective=objective)
    if base.status != 'ok':
        return []
    v0 = float(scenario.solve_kwargs()['speed'])
    fastest = OMEGA_MAX / base.gait.omega
    gaits = [base.gait]
    for f in (0.25, 0.5, 0.75, 1.0):
        if name == 'leech':
            gait = planned(scenario, objective, f * fastest * v0)
        else:
            gait = base.gait.scaled(frequency_scale=f * fastest)
        if gait is not None:
            gaits.append(gait)
    return gaits


@pytest.mark.parametrize('name', LINK_CHAIN)
def test_every_accepted_link_chain_gait_streams_finite(ros_context, name):
    """
    Every shipped link-chain scenario x objective x speed the pipeline accepts stays finite.

    Speeds: the scenario's, and up to the fastest the oscillator streams at 100 Hz (four
    commands per period: 157 rad/s; see _gaits).  Objectives whose gait the planner
    publishes (status ok; amplitude within its default bound of 1 rad, or beyond it with
    allow_large_amplitude), joined at full speed after ~/reset.  The plant follows a
    stream up to half its servo bandwidth (100 rad/s) and refuses a faster one with the
    reason on /diagnostics, holding its shape: finite either way, never recovering from a
    non-finite state.  The straight leech's joints track gaits within the planner's
    amplitude bound to a quarter of their amplitude; the bow posture's nonlinear plant does
    not track its gaits behind this servo even offline with the exact reference (1.5 rad
    off at its scenario speed, converged in the step;
    4.6 rad at 78 rad/s), so there only finiteness is checked.
    """
    sc = load_scenario(name)
    node = shape_plant(ros_context, name)
    runs, refused, problems = 0, 0, []
    try:
        stream = GaitStream(node, list(node._cfg.names), jitter=0.002, seed=3)
        for objective in [o if isinstance(o, str) else o[0] for o in list_objectives()]:
            try:
                gaits = _gaits(name, sc, objective)
            except ValueError:          # the model has no such shape weight
                continue
            for gait in gaits:
                speed = gait.speed
                stream.reset()
                times, phi, want = stream.run(gait, 0.8, phase=1.0)
                runs += 1
                stats = node.statistics()
                amp = float(np.abs(gait.phi_hat).max())
                if gait.omega > stats['stream_frequency_max'] * 1.01:
                    refused += 1
                    if not stats['stream_refusal']:
                        problems.append((objective, speed, gait.omega, 'not refused'))
                elif name == 'leech' and gait_amplitudes(gait)['actuator_max'] <= 1.0:
                    err = float(np.abs(phi[-20:] - want[-20:]).max())
                    if err > 0.25 * amp:
                        problems.append((objective, speed, gait.omega, 'tracking', err))
        stats = node.statistics()
        assert stats['commands_recoveries'] == 0, stats['last_recovery']
        assert not problems, problems
        assert runs >= 10 and refused >= 1, (runs, refused)
    finally:
        node.destroy_node()


class DescheduledStream:
    """
    A CPG's stream into a real-time PlantSim on a fake clock, the plant descheduled at times.

    The oscillator ticks every 10 ms (+- 1 ms, seeded) and stamps its command then; it
    arrives 2 ms + U(0, 3 ms) later.  The plant's timer ticks every 10 ms as plant_sim's
    does (the pacing's due time, TICK_BUDGET, its stepping at ``capacity`` times real
    time), but not while descheduled (``stalls``: (wall start, length)): then the commands
    queue up and are taken in before the next tick, which catches up.  ``trims``: (wall
    time, frequency factor) passed to the CPG as the twist regulator's.
    """

    def __init__(self, node, gait, trims, stalls, seed=0, capacity=3.0):
        self.node, self.names = node, list(node._cfg.names)
        self.cpg = CPG(gait.phi_hat.size, transition_time=1.0)
        self.cpg.set_gait(GaitTarget.from_gait(gait))
        self.cpg.start()
        self.trims, self.stalls = sorted(trims), sorted(stalls)
        self.rng = np.random.default_rng(seed)
        self.capacity = capacity
        self.wall = self.sent = 0.0
        self.queue, self.commanded = [], []
        self.phi, self.speed = [], []
        node._clock_now = lambda: (self.wall, BASE_NS + int(round(self.wall * 1e9)))

    def _send(self, now):
        while self.trims and self.trims[0][0] <= now:
            self.cpg.set_regulation(self.trims.pop(0)[1])
        s = self.cpg.step(now - self.sent)
        self.sent = now
        arrival = now + 0.002 + self.rng.uniform(0.0, 0.003)
        self.queue.append((arrival, now, s.position.copy(), s.velocity.copy(), s.effort.copy()))
        self.commanded.append((now, s.position.copy(), s.velocity.copy()))

    def _deliver(self):
        while self.queue and self.queue[0][0] <= self.wall:
            _, stamp, p, v, e = self.queue.pop(0)
            msg = JointState(name=self.names, position=p.tolist(), velocity=v.tolist(),
                             effort=e.tolist())
            ns = BASE_NS + int(round(stamp * 1e9))
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            self.node._on_command(msg)

    def _tick(self):
        node, cfg, st = self.node, self.node._cfg, self.node._stepper
        start = self.wall
        target = node._pacing.keep_pace(self.wall, st.t)
        if target is None:
            target = st.t + cfg.steps_per_publish * cfg.dt
        while st.t + (cfg.steps_per_publish - 1e-6) * cfg.dt <= target:
            times = st.t + np.arange(cfg.steps_per_publish) * cfg.dt
            vel = sample_reference(node._commands.reference, times)[1]
            self.speed.append(float(np.abs(vel).max()))
            node._advance(cfg.steps_per_publish)
            self.wall += cfg.steps_per_publish * cfg.dt / self.capacity
            assert np.all(np.isfinite(st.x)), f'non-finite state at t = {st.t}'
            self.phi.append(cfg.plant.B.T @ st.theta)
            if self.wall - start > TICK_BUDGET:
                break

    def run(self, join, end):
        """Stream alone until wall time ``join``, then with the plant until ``end``."""
        step = 0.01
        while self.sent + step < join:
            self._send(self.sent + step + self.rng.uniform(-0.001, 0.001))
        self.queue.clear()
        self.wall = join
        self.node._anchor(wall=join)
        t_osc, t_tick = self.sent + step, join
        while self.wall < end:
            self.wall = max(self.wall, min(t_osc, t_tick))
            if t_osc <= self.wall:
                self._send(t_osc)
                t_osc += step + self.rng.uniform(-0.001, 0.001)
                continue
            stall = next(((a, d) for a, d in self.stalls if a <= self.wall < a + d), None)
            if stall is not None:
                while t_osc < stall[0] + stall[1]:
                    self._send(t_osc)
                    t_osc += step + self.rng.uniform(-0.001, 0.001)
                self.wall = stall[0] + stall[1]
            self._deliver()
            self._tick()
            t_tick = max(t_tick + step, self.wall)


@pytest.mark.parametrize('seed', [0, 1])
def test_regulated_fast_stream_through_deschedules_stays_within_it(ros_context, seed):
    """
    The regulated leech stream at 53-85 rad/s through deschedules of the plant: no overshoot.

    The -0.4 m/s gait (53.5 rad/s, 0.50 rad) is trimmed as the twist regulator trims it
    when the plant joins: to 1.6x (85 rad/s) and back to 1.3x (70 rad/s), the CPG following
    in its transition.  The plant stands still for 150, 50 and 220 ms (a busy core) during
    the rise, the fall and after it; the commands of the stall then come in together, all
    valid ahead of the integrator, which then catches up on them.  Moved to the
    integrator's time (at most 30 ms ahead) and blended in over one interval, each of them
    would shift the stream by its lead, the reference running at 3.1-3.5 times the
    stream's speed and the joints reaching 3.3-6.4 times its amplitude here; extrapolated
    at the frequency of the peaks over 0.5 s (85 rad/s while the stream runs at 72), the
    reference would be 0.05 rad off the stream between commands.  Bounds: the reference
    runs at most 1.15 times the stream's top speed (its commands at their own times,
    joined by Hermite segments: measured 1.00) and the joints stay within 1.15 times the
    stream's range (the servo's own gain at 85 rad/s is 1.10, poles at 200 1/s; measured
    1.05-1.07).
    """
    gait = planned(load_scenario('leech'), 'power', -0.4)
    node = shape_plant(ros_context, 'leech')
    try:
        stream = DescheduledStream(node, gait, trims=[(1.5, 1.6), (2.2, 1.3)],
                                   stalls=[(2.0, 0.15), (2.45, 0.05), (2.8, 0.22)], seed=seed)
        stream.run(1.5, 3.3)
        commanded = [c for c in stream.commanded if c[0] >= 1.4]
        amp = max(float(np.abs(c[1]).max()) for c in commanded)
        top = max(float(np.abs(c[2]).max()) for c in commanded)
        assert max(stream.speed) < 1.15 * top, (max(stream.speed), top)
        reach = float(np.abs(np.array(stream.phi)).max())
        assert reach < 1.15 * amp, (reach, amp)
        stats = node.statistics()
        assert stats['commands_recoveries'] == 0 and stats['stream_refusal'] == ''
        assert stats['commands_overruns'] == 0
    finally:
        node.destroy_node()
