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
mode, joined at full speed (a plant started, or reset, under a running oscillator).
"""

import math

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rectifier_ros.core.amplitude import gait_amplitudes
from rectifier_ros.nodes.plant_sim import PlantSim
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
