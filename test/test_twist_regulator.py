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

"""TwistRegulator on synthetic odometry: estimate, closed forms, bounds, dropouts."""

import math

import numpy as np
import pytest
from rectifier_ros.core.cpg import CPG, GaitTarget, JointLimits
from rectifier_ros.core.cpg_limits import amplitude_scale_for_limits, frequency_factor_for_limits
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.twist_regulator import curvature_bounds, RegulatorConfig, TwistRegulator

PERIOD = 0.25


class Plant:
    """A synthetic body: forward speed gain * f, yaw rate sigma * kappa * speed + drift."""

    def __init__(self, gain, sigma=-1.2, drift=0.0, wiggle=0.0):
        self.gain, self.sigma, self.drift, self.wiggle = gain, sigma, drift, wiggle
        self.t, self.x, self.y, self.yaw = 0.0, 0.0, 0.0, 0.3

    def advance(self, dt, f, kappa):
        v = self.gain * f
        w = self.sigma * kappa * v + self.drift
        # A steady arc over dt, plus an oscillation of the speed at twice the gait frequency.
        osc = self.wiggle * v * math.sin(4 * math.pi * self.t / PERIOD)
        mid = self.yaw + 0.5 * w * dt
        step = (v + osc) * dt * (np.sinc(w * dt / 2 / math.pi))
        self.x += step * math.cos(mid)
        self.y += step * math.sin(mid)
        self.yaw += w * dt
        self.t += dt


def drive(reg, plant, duration, dt=0.005, drop=None, jitter=0.0, seed=0):
    """Step the synthetic plant with the regulator's command; return the status history."""
    rng = np.random.default_rng(seed)
    history = []
    end = plant.t + duration
    while plant.t < end - 1e-12:
        step = dt * (1 + jitter * (rng.random() - 0.5))
        plant.advance(step, reg.frequency_scale, reg.curvature)
        if drop is None or not (drop[0] <= plant.t < drop[1]):
            reg.add_sample(plant.t, plant.x, plant.y, math.remainder(plant.yaw, 2 * math.pi))
        history.append((plant.t, reg.update(plant.t, PERIOD)))
    return history


def test_estimate_of_a_steady_arc_is_exact_with_irregular_spacing():
    """Constant body twist: speed and yaw rate from two interpolated poses, exact to 1e-9."""
    reg = TwistRegulator()
    plant = Plant(0.2, sigma=-1.0)
    t = 0.0
    rng = np.random.default_rng(3)
    while t < 1.0:
        dt = rng.uniform(1e-4, 0.02)
        plant.advance(dt, 1.0, 2.0)          # yaw rate -0.4 rad/s
        t = plant.t
        reg.add_sample(t, plant.x, plant.y, math.remainder(plant.yaw, 2 * math.pi))
    speed, yaw_rate, _, factor, kappa = reg.estimate(t - 0.05, PERIOD)
    # Linear interpolation at the window's ends is exact only at a sample; the pose of an
    # arc is smooth, so the ends' error is O(dt^2 w v) ~ 1e-5 of the speed at most.
    assert yaw_rate == pytest.approx(-0.4, rel=1e-9)
    assert speed == pytest.approx(0.2, rel=2e-5)
    assert (factor, kappa) == (1.0, 0.0)


@pytest.mark.parametrize('gain_k', [0.5, 0.8, 1.0])
def test_speed_converges_geometrically_on_a_proportional_plant(gain_k):
    """Plant v = G f: log f_k - log(v*/G) = (1 - k_v)^k (log f_0 - log(v*/G)) at each update."""
    reg = TwistRegulator(RegulatorConfig(speed_gain=gain_k))
    reg.set_target(0.157, 0.0, 0.0)
    plant = Plant(0.12)
    history = drive(reg, plant, 12 * PERIOD + 1e-9)
    updates = [s for _, s in history]
    f_star = 0.157 / 0.12
    seen = sorted({s.updates: s.frequency_scale for s in updates}.items())
    assert len(seen) >= 10
    for k, f in seen[1:]:
        expected = math.exp((1 - gain_k) ** k * (0.0 - math.log(f_star)) + math.log(f_star))
        assert f == pytest.approx(expected, rel=1e-9), (k, f)
    assert updates[-1].state == 'regulating' and updates[-1].saturated == ''


def test_yaw_rate_converges_through_the_curvature():
    """Yaw target 0.5 rad/s: kappa -> w* / (sigma v*) in one update with the exact sigma."""
    reg = TwistRegulator(RegulatorConfig(yaw_sensitivity=-1.2, speed_gain=1.0, yaw_gain=1.0))
    reg.set_target(0.157, 0.5, 0.0)
    plant = Plant(0.12, sigma=-1.2)
    history = drive(reg, plant, 8 * PERIOD + 1e-9)
    last = history[-1][1]
    assert last.frequency_scale == pytest.approx(0.157 / 0.12, rel=1e-6)
    assert last.curvature_bias == pytest.approx(0.5 / (-1.2 * 0.157), rel=1e-6)
    assert last.yaw_rate_measured == pytest.approx(0.5, rel=1e-6)


def test_heading_hold_brings_a_drifting_heading_back():
    """A yaw drift of 0.05 rad/s: the integral cancels it and the P term returns the heading."""
    reg = TwistRegulator(RegulatorConfig(yaw_sensitivity=-1.2))
    reg.set_target(0.157, 0.0, 0.0)
    plant = Plant(0.157, sigma=-1.2, drift=0.05)
    drive(reg, plant, 40 * PERIOD)
    status = reg.status()
    assert status.curvature_bias == pytest.approx(0.05 / (1.2 * 0.157), rel=1e-3)
    assert abs(status.heading_error) < 2e-3
    assert abs(status.yaw_rate_measured) < 2e-3


def test_saturation_is_reported_and_does_not_wind_up():
    """An unreachable target holds f at its bound; when reachable, the next update leaves it."""
    cfg = RegulatorConfig(frequency_scale_max=1.2)
    reg = TwistRegulator(cfg)
    reg.set_target(0.3, 0.0, 0.0)            # needs f = 2.5 at G = 0.12
    plant = Plant(0.12)
    history = drive(reg, plant, 20 * PERIOD)
    last = history[-1][1]
    assert last.frequency_scale == 1.2
    assert last.saturated.startswith('frequency_scale at max')
    n = last.updates
    reg.set_target(0.10, 0.0, plant.t)       # reachable: f = 0.833
    history = drive(reg, plant, 3 * PERIOD + 1e-9)
    first = next(s for _, s in history if s.updates > n)
    # No windup: the first update after the change moves from the bound by the error alone.
    assert first.frequency_scale == pytest.approx(1.2 * (0.10 / (0.12 * 1.2)) ** 0.8, rel=1e-9)
    assert first.saturated == ''


def test_dropout_holds_the_command_and_says_so():
    reg = TwistRegulator(RegulatorConfig(odom_timeout=0.3))
    reg.set_target(0.157, 0.0, 0.0)
    plant = Plant(0.12)
    drive(reg, plant, 4 * PERIOD)
    held = reg.frequency_scale
    history = drive(reg, plant, 1.0, drop=(plant.t, plant.t + 1.0))
    states = [s.state for _, s in history]
    assert 'odom_dropout' in states
    assert all(s.frequency_scale == held for _, s in history)
    assert history[-1][1].odom_dropouts == 1
    # Back: waits for a full window of fresh samples, then regulates again.
    history = drive(reg, plant, 3 * PERIOD)
    assert history[-1][1].state == 'regulating'
    assert history[-1][1].odom_dropouts == 1


def test_disabled_regulator_commands_nothing():
    reg = TwistRegulator(RegulatorConfig(enabled=False))
    reg.set_target(0.157, 0.3, 0.0)
    history = drive(reg, Plant(0.12), 4 * PERIOD)
    assert {(s.frequency_scale, s.curvature_bias, s.state) for _, s in history} == {
        (1.0, 0.0, 'off')}


def test_gait_transition_holds_the_updates():
    reg = TwistRegulator()
    reg.set_target(0.157, 0.0, 0.0)
    reg.hold_until(1.0)
    history = drive(reg, Plant(0.12), 1.0 + PERIOD - 0.01)
    assert all(s.updates == 0 for _, s in history)
    assert history[-1][1].state == 'waiting'


def test_bad_config_rejected():
    with pytest.raises(InvalidArgumentError):
        RegulatorConfig(frequency_scale_max=0.9)
    with pytest.raises(InvalidArgumentError):
        RegulatorConfig(speed_gain=1.5)
    with pytest.raises(InvalidArgumentError):
        RegulatorConfig(yaw_sensitivity=0.0)


def test_frequency_factor_for_limits_is_where_the_amplitude_scale_starts_to_bind():
    amps = np.array([0.3, 0.5, 0.2])
    limits = JointLimits(np.full(3, np.inf), np.array([20.0, 12.0, 20.0]),
                         np.array([np.inf, 400.0, np.inf]))
    f = frequency_factor_for_limits(amps, 20.0, limits, 0.1)
    assert f == pytest.approx(min(0.9 * 12 / (0.5 * 20), math.sqrt(0.9 * 400 / (0.5 * 400))))
    assert amplitude_scale_for_limits(amps, np.zeros(3), 20.0 * f, limits, 0.1)[0] == \
        pytest.approx(1.0)
    assert amplitude_scale_for_limits(amps, np.zeros(3), 20.0 * f * 1.01, limits, 0.1)[0] < 1


def test_curvature_bounds_keep_the_stroke_within_the_position_limits():
    g = -np.array([0.01, 0.01, 0.01])
    lo, hi = curvature_bounds([0.1, 0.0, -0.1], [0.5, 0.5, 0.5], g, [1.0, 1.0, 1.0], 0.1)
    for kappa in (lo, hi):
        assert np.max(np.abs(np.array([0.1, 0.0, -0.1]) + kappa * g) + 0.5) == \
            pytest.approx(0.9)
    assert curvature_bounds([0.0] * 3, [0.5] * 3, g, [np.inf] * 3, 0.1) == (-math.inf, math.inf)


def test_cpg_regulation_trims_are_smooth_and_do_not_restart_settled():
    cpg = CPG(2, transition_time=0.5)
    cpg.set_gait(GaitTarget(omega=10.0, offset=[0.0, 0.0], phi_hat=[0.5, 0.5j]))
    cpg.start()
    cpg.step(1.0)
    assert cpg.settled
    before = cpg.step(0.001)
    cpg.set_regulation(1.3, [0.1, -0.1])
    after = cpg.step(0.001)
    assert cpg.settled
    assert np.max(np.abs(after.position - before.position)) < 0.01
    cpg.step(1.0)
    assert cpg.omega == pytest.approx(13.0, rel=1e-3)
    assert cpg.offsets == pytest.approx([0.1, -0.1], abs=1e-3)
    cpg.stop()
    cpg.step(1.0)
    assert cpg.offsets == pytest.approx([0.0, 0.0], abs=1e-3)


def test_cpg_velocity_limit_bounds_the_factor_and_is_reported():
    """Joint velocity limits: f stops where the CPG's stroke would start to shrink."""
    from rectifier_ros.core.cpg_regulation import CPGRegulation
    amps = np.array([0.5, 0.5])
    limits = JointLimits(np.full(2, np.inf), np.full(2, 6.0), np.full(2, np.inf))
    cpg = CPG(2, transition_time=0.2, limits=limits)
    cpg.set_gait(GaitTarget(omega=10.0, offset=[0.0, 0.0], phi_hat=amps * [1, 1j]))
    cpg.start()
    reg = CPGRegulation(TwistRegulator(RegulatorConfig(transition_hold=0.0)))
    reg.on_gait(cpg, 0.0, (0.3, 0.0))
    f_limit = 0.9 * 6.0 / (0.5 * 10.0)                     # 1.08
    t, x = 0.0, 0.0
    while t < 5.0:
        out = reg.update(cpg, t)
        if out is not None:
            cpg.set_regulation(*out)
        cpg.step(0.005)
        t += 0.005
        x += 0.1 * (cpg.omega / 10.0) * 0.005             # speed 0.1 at f = 1: needs f = 3
        reg.on_odometry(cpg, t, x, 0.0, 0.0)
    status = reg.status()
    assert status.frequency_scale == pytest.approx(f_limit, rel=1e-9)
    assert status.saturated == f'frequency_scale at max {f_limit:.4g}'
    assert cpg.limit_scale == pytest.approx(1.0)
