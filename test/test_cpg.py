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

"""CPG oscillator state machine (rectifier_ros.core.cpg); no ROS."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from rectifier_ros.core.cpg import CPG
from rectifier_ros.core.cpg_law import (damped_integral, damped_step, SETTLE_TOLERANCE,
                                        settling_rate)
from rectifier_ros.core.cpg_limits import JointLimits
from rectifier_ros.core.cpg_target import GaitTarget, wrap_angle
from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.harmonic import fit_harmonic

TOL = SETTLE_TOLERANCE


def wave_gait(n, omega, amp_head, amp_tail, lag, offset=0.0, speed=float('nan')):
    """Travelling wave head to tail (leech-like): amplitude ramp, phase lag ``lag``."""
    s = np.linspace(0.0, 1.0, n)
    return GaitTarget(omega=omega, offset=offset * np.sin(np.pi * s),
                      phi_hat=(amp_head + (amp_tail - amp_head) * s) * np.exp(-1j * lag * s),
                      u_hat=0.02 * (1 + s) * np.exp(-1j * (lag * s - 0.7)), speed=speed)


# Three synthetic leech-like gaits (17 joints): the shapes of the power-optimal
# (growing amplitude, ~one wavelength), shape-derivative-optimal (flatter, shorter
# wave, faster) and a faster-speed power gait.
LEECH_POWER = wave_gait(17, 4.0, 0.05, 0.25, 2 * np.pi, offset=0.05, speed=-0.157)
LEECH_SHAPE = wave_gait(17, 6.5, 0.15, 0.15, 1.3 * np.pi, offset=-0.02, speed=-0.157)
LEECH_FAST = wave_gait(17, 8.0, 0.08, 0.35, 2 * np.pi, offset=0.05, speed=-0.3)


def random_gait(rng, n, amp=(0.0, 1.5), omega=(0.5, 12.0), offset=0.5):
    return GaitTarget(omega=rng.uniform(*omega), offset=rng.uniform(-offset, offset, n),
                      phi_hat=rng.uniform(*amp, n) * np.exp(1j * rng.uniform(-np.pi, np.pi, n)),
                      u_hat=rng.normal(size=n) + 1j * rng.normal(size=n),
                      speed=rng.uniform(-1, 1))


def run(cpg, dts, events=None):
    """Step through ``dts``; ``events[k]`` is called before step k. Returns arrays."""
    events = events or {}
    out = {k: [] for k in ('t', 'p', 'v', 'a', 'u')}
    for k, dt in enumerate(dts):
        if k in events:
            events[k](cpg)
        s = cpg.step(dt)
        for key, val in zip(out, (s.time, s.position, s.velocity, s.acceleration, s.effort)):
            out[key].append(np.array(val, dtype=float))
    return {k: np.array(v) for k, v in out.items()}


def assert_continuous(res, dts, accel_bound):
    """
    Position and velocity have no step; the acceleration is bounded.

    For a velocity with derivative bounded by ``amax``, the trapezoid rule errs by
    at most ``amax dt^2 / 4`` and ``|dv| <= amax dt``; a jump in either would break
    these by O(1), whatever dt.  Factors 4 and 1.05 leave room for the maximum
    of |a| between samples exceeding the sampled one.
    """
    p, v, a = res['p'], res['v'], res['a']
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    amax = np.abs(a).max()
    assert amax <= accel_bound
    dt = np.asarray(dts, dtype=float)[1:, None]
    trap = np.abs(np.diff(p, axis=0) - 0.5 * (v[1:] + v[:-1]) * dt)
    assert np.all(trap <= amax * dt * dt + 1e-12)
    assert np.all(np.abs(np.diff(v, axis=0)) <= 1.05 * amax * dt + 1e-12)


def transition_accel_bound(lam, gaits):
    r"""
    Bound of |phi''| over transitions between settled gaits (from rest).

    For the critically damped law from rest, |x''| <= lam^2 |dx|, |x'| <= lam |dx| / e,
    and the phase error is at most pi.  Term by term in
    phi'' = c'' + r'' cos - 2 r' psi' sin - r psi'' sin - r psi'^2 cos:
    """
    amps = [g.amplitudes for g in gaits]
    d_c = max(np.abs(a.offset - b.offset).max() for a, b in zip(gaits, gaits[1:]))
    d_r = max(np.abs(a - b).max() for a, b in zip(amps, amps[1:]))
    d_r = max(d_r, max(a.max() for a in amps))  # fade in / out from zero
    w_max = max(g.omega for g in gaits)
    d_w = max(abs(a.omega - b.omega) for a, b in zip(gaits, gaits[1:]))
    r_max = max(a.max() for a in amps)
    psid = w_max + lam * np.pi / math.e
    return (lam ** 2 * (d_c + d_r) + 2 * lam * d_r / math.e * psid
            + r_max * (lam * d_w / math.e + lam ** 2 * np.pi) + r_max * psid ** 2)


def test_settling_rate_solves_its_equation():
    for T in (0.1, 1.0, 7.0):
        lam = settling_rate(T)
        assert (1 + lam * T) * math.exp(-lam * T) == pytest.approx(TOL, rel=1e-12)
    assert settling_rate(1.0, 0.01) < settling_rate(1.0, 1e-3)


def test_damped_law_closed_form_is_the_flow_of_its_equation():
    """
    damped_step is the flow of y'' = -2 lam y' - lam^2 y, damped_integral its integral.

    Checked without the closed form itself: the flow composes (two steps =
    one step, to round-off 1e-13), a window of times equals the scalar steps
    (1e-15), central differences of y and y' give y' and y'' (step 1e-5:
    truncation ~1e-10, round-off ~1e-11, bound 1e-8), which satisfy the
    equation, and Simpson's rule on 2000 intervals gives the integral (error
    ~1e-14, bound 1e-11).
    """
    lam = 1.7
    y = np.array([0.3, -1.2, 2.0, 0.0])
    yd = np.array([0.5, 0.1, -3.0, 1.0])
    y1, yd1, _ = damped_step(y, yd, lam, 0.3)
    y2, yd2, ydd2 = damped_step(y1, yd1, lam, 0.45)
    y3, yd3, ydd3 = damped_step(y, yd, lam, 0.75)
    for a, b in ((y2, y3), (yd2, yd3), (ydd2, ydd3)):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    window = damped_step(y, yd, lam, np.array([[0.3], [0.75]]))
    for got, want in zip(window, damped_step(y, yd, lam, 0.75)):
        np.testing.assert_allclose(got[1], want, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(window[0][0], y1, rtol=1e-15, atol=1e-15)
    h, t = 1e-5, 0.6
    yp, ydp, _ = damped_step(y, yd, lam, t + h)
    ym, ydm, _ = damped_step(y, yd, lam, t - h)
    _, yd_t, ydd_t = damped_step(y, yd, lam, t)
    np.testing.assert_allclose((yp - ym) / (2 * h), yd_t, rtol=0, atol=1e-8)
    np.testing.assert_allclose((ydp - ydm) / (2 * h), ydd_t, rtol=0, atol=1e-8)
    y_t = damped_step(y, yd, lam, t)[0]
    np.testing.assert_allclose(ydd_t, -2 * lam * yd_t - lam ** 2 * y_t, rtol=0, atol=1e-14)
    ts = np.linspace(0.0, 0.75, 2001)[:, None]
    ys = damped_step(y, yd, lam, ts)[0]
    weights = np.ones(ts.size)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    simpson = (0.75 / 2000 / 3) * (weights[:, None] * ys).sum(axis=0)
    np.testing.assert_allclose(damped_integral(y, yd, lam, 0.75), simpson, rtol=0, atol=1e-11)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), T=st.floats(0.3, 3.0), n=st.integers(1, 12))
def test_new_gait_is_reached_within_transition_time(seed, T, n):
    rng = np.random.default_rng(seed)
    gait_a, gait_b = random_gait(rng, n), random_gait(rng, n)
    cpg = CPG(n, transition_time=T)
    cpg.set_gait(gait_a)
    cpg.start()
    cpg.step(6 * T)  # settled to (1 + 6 lam T) e^{-6 lam T} ~ 1e-22 of the fade-in
    r0, c0, w0 = cpg.amplitudes, cpg.offsets, cpg.omega
    cpg.set_gait(gait_b)
    e0 = np.abs(wrap_angle(cpg.target_phases - cpg.phases))
    half = None
    steps = 200
    for k in range(steps):
        cpg.step(T / steps)
        if k == steps // 2 - 1:
            half = cpg.amplitudes
    # Settling contract: within TOL of each step at transition_time (+ round-off).
    assert abs(cpg.omega - gait_b.omega) <= TOL * abs(gait_b.omega - w0) + 1e-9
    d_r = np.abs(gait_b.amplitudes - r0)
    assert np.all(np.abs(cpg.amplitudes - gait_b.amplitudes) <= TOL * d_r + 1e-9)
    assert np.all(np.abs(cpg.offsets - gait_b.offset) <= TOL * np.abs(gait_b.offset - c0)
                  + 1e-9)
    err = np.abs(wrap_angle(cpg.target_phases - cpg.phases))
    assert np.all(err <= TOL * e0 + 1e-9)
    # Planned phase lags hold: psi_i - psi_j = arg phi_hat_i - arg phi_hat_j.
    moving = gait_b.amplitudes > 1e-3
    lags = wrap_angle(cpg.phases - np.angle(gait_b.phi_hat))[moving]
    assert np.all(np.abs(wrap_angle(lags - lags[:1])) <= 2 * TOL * np.pi + 1e-9)
    # Half-way the amplitudes are not yet settled (the test can fail): the bound
    # (1 + lam T/2) e^{-lam T/2} is ~0.046 there.
    big = d_r > 0.1
    if big.any():
        assert np.any(np.abs(half - gait_b.amplitudes)[big] > 10 * TOL * d_r[big])


def test_leech_gait_changes_are_continuous_sample_by_sample():
    T, dt = 2.0, 2e-3
    cpg = CPG(17, transition_time=T)
    cpg.set_gait(LEECH_POWER)
    cpg.start()
    second = int(round(1 / dt))
    events = {
        3 * second: lambda c: c.set_gait(LEECH_SHAPE),
        6 * second: lambda c: c.set_gait(LEECH_FAST),
        9 * second: lambda c: c.set_scales(frequency_scale=1.25),
        12 * second: lambda c: c.set_scales(amplitude_scale=0.6),
        15 * second: lambda c: c.stop(),
    }
    dts = np.full(18 * second, dt)
    res = run(cpg, dts, events)
    fast_scaled = GaitTarget(omega=LEECH_FAST.omega * 1.25, offset=LEECH_FAST.offset,
                             phi_hat=LEECH_FAST.phi_hat)
    gaits = [LEECH_POWER, LEECH_SHAPE, LEECH_FAST, fast_scaled]
    bound = transition_accel_bound(cpg.rate, gaits)
    assert_continuous(res, dts, bound)
    # Each target is reached by transition_time after its change (1 s to spare).
    for k, gait in ((3, LEECH_POWER), (6, LEECH_SHAPE), (9, LEECH_FAST)):
        idx = k * second - 1
        amp = np.hypot(res['p'][idx - 1] - gait.offset,
                       res['v'][idx - 1] / gait.omega)
        np.testing.assert_allclose(amp, gait.amplitudes, atol=2e-3 * gait.amplitudes.max())
    # The effort is continuous too: its largest slope does not grow as dt shrinks.
    slope = np.abs(np.diff(res['u'], axis=0)).max() / dt
    cpg2 = CPG(17, transition_time=T)
    cpg2.set_gait(LEECH_POWER)
    cpg2.start()
    cpg2.step(2.9)
    fine = run(cpg2, np.full(2000, dt / 10), {500: lambda c: c.set_gait(LEECH_SHAPE)})
    fine_slope = np.abs(np.diff(fine['u'], axis=0)).max() / (dt / 10)
    assert fine_slope <= 1.05 * slope
    assert cpg.state == 'stopped'


def test_frequency_changes_smoothly():
    cpg = CPG(3, transition_time=1.0)
    cpg.set_gait(GaitTarget(omega=2.0, offset=np.zeros(3), phi_hat=np.ones(3)))
    cpg.start()
    cpg.step(5.0)
    omegas = []
    for k in range(2000):
        if k == 500:
            cpg.set_scales(frequency_scale=2.0)
        cpg.step(1e-3)
        omegas.append(cpg.omega)
    w = np.array(omegas)
    # omega is a smooth state: no step in omega, and its rate has no step either
    # (|d omega| <= lam^2 * 2 rad/s * dt^2 per step change of the rate).
    lam = cpg.rate
    assert np.abs(np.diff(w)).max() <= lam * 2.0 / math.e * 1e-3 * 1.01
    assert np.abs(np.diff(w, 2)).max() <= lam ** 2 * 2.0 * 1e-6 * 1.01
    assert w[-1] == pytest.approx(4.0, abs=TOL * 2.0)


def test_time_shifted_gait_changes_nothing():
    # Only the phase *differences* of a new gait are imposed: the same gait with all
    # phasors rotated (a time shift) continues without any transient.
    cpg = CPG(17, transition_time=1.0)
    cpg.set_gait(LEECH_POWER)
    cpg.start()
    cpg.step(8.0)
    shifted = GaitTarget(omega=LEECH_POWER.omega, offset=LEECH_POWER.offset,
                         phi_hat=LEECH_POWER.phi_hat * np.exp(1.234j),
                         u_hat=LEECH_POWER.u_hat * np.exp(1.234j))
    cpg.set_gait(shifted)
    for _ in range(100):
        out = cpg.step(0.01)
        pos, vel = cpg.steady_output()
        np.testing.assert_allclose(out.position, pos, atol=1e-12)
        np.testing.assert_allclose(out.velocity, vel, atol=1e-12)


def test_stop_fades_to_nominal_and_start_fades_in():
    T = 1.5
    cpg = CPG(17, transition_time=T)
    initial = np.full(17, 0.3)
    cpg.set_gait(LEECH_POWER, initial_position=initial)
    out = cpg.step(0.0)
    np.testing.assert_array_equal(out.position, initial)  # starts where the output is
    np.testing.assert_array_equal(out.velocity, np.zeros(17))
    cpg.start()
    cpg.step(4 * T)
    assert cpg.state == 'running'
    cpg.stop()
    assert cpg.state == 'stopping'
    dts = np.full(150, T / 150)
    res = run(cpg, dts)
    r0 = LEECH_POWER.amplitudes
    # Within transition_time: |phi - phi_0| <= TOL * (r + offset step) + round-off.
    assert np.all(np.abs(res['p'][-1] - LEECH_POWER.offset) <= TOL * r0 + 1e-9)
    assert np.all(np.abs(res['p'][75] - LEECH_POWER.offset) > TOL * r0)  # not before
    assert cpg.state == 'stopped' and cpg.speed_ratio == 0.0
    cpg.start()
    res2 = run(cpg, np.full(300, T / 150))
    both = {k: np.concatenate((res[k], res2[k])) for k in res}
    assert_continuous(both, np.full(450, T / 150),
                      transition_accel_bound(cpg.rate, [LEECH_POWER, LEECH_POWER]))
    np.testing.assert_allclose(cpg.amplitudes, r0, atol=TOL * r0.max())


def test_limits_scale_the_amplitude_instead_of_clipping():
    gait = GaitTarget(omega=2.0, offset=np.array([0.0, 0.3, 0.0]),
                      phi_hat=np.array([1.0, 0.5j, 0.2]), speed=0.4)
    limits = JointLimits.from_sequences(3, position=[1.0, 1.0, 1.0], velocity=[1.0],
                                        acceleration=[])
    cpg = CPG(3, transition_time=1.0, limits=limits, limit_margin=0.1)
    cpg.set_gait(gait)
    cpg.start()
    # s = min((0.9 - 0)/1, (0.9 - 0.3)/0.5, 0.9/(1*2), 0.9/(0.5*2), ...) = 0.45
    assert cpg.limit_scale == pytest.approx(0.45)
    assert 'velocity limit of joint 0' in cpg.limit_binding
    assert cpg.speed_ratio == pytest.approx(0.45 ** 2)
    assert cpg.achievable_speed == pytest.approx(0.45 ** 2 * 0.4)
    cpg.step(8.0)
    period = 2 * np.pi / 2.0
    res = run(cpg, np.full(64, period / 64))
    assert not cpg.limiter_active
    fit = fit_harmonic(res['t'], res['p'])
    # The waveform is a scaled copy of the gait, not a clipped one.
    assert fit.is_single_harmonic
    np.testing.assert_allclose(np.abs(fit.phasor), 0.45 * gait.amplitudes, rtol=1e-9)
    assert np.abs(res['v']).max() <= 0.9 * 1.0 + 1e-9


limit_cases = st.fixed_dictionaries({
    'seed': st.integers(0, 2 ** 32 - 1),
    'n': st.integers(1, 6),
    'margin': st.sampled_from([0.0, 0.1, 0.3]),
    'T': st.floats(0.2, 2.0),
})


@settings(max_examples=30, deadline=None)
@given(limit_cases)
def test_limits_are_never_exceeded_and_output_never_jumps(case):
    rng = np.random.default_rng(case['seed'])
    n = case['n']

    def maybe(lo, hi):
        return np.where(rng.random(n) < 0.25, np.inf, rng.uniform(lo, hi, n))

    limits = JointLimits(maybe(0.05, 1.5), maybe(0.05, 8.0), maybe(0.5, 80.0))
    cpg = CPG(n, transition_time=case['T'], limits=limits, limit_margin=case['margin'])
    gaits = [random_gait(rng, n, amp=(0.0, 2.5), omega=(0.5, 20.0), offset=1.0)
             for _ in range(3)]
    cpg.set_gait(gaits[0])
    dts = rng.uniform(5e-4, 2e-2, 300)
    events = {0: lambda c: c.start(),
              50: lambda c: c.set_gait(gaits[1]),
              100: lambda c: c.set_scales(amplitude_scale=rng.uniform(0.2, 2.0),
                                          frequency_scale=rng.uniform(0.5, 2.0)),
              150: lambda c: c.stop(),
              180: lambda c: c.start(),
              210: lambda c: c.set_gait(gaits[2])}
    res = run(cpg, dts, events)
    p, v, a = res['p'], res['v'], res['a']
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    rel = 1 + 1e-9  # float round-off in the limiter's arithmetic
    assert np.all(np.abs(p) <= limits.position * rel)
    assert np.all(np.abs(v) <= limits.velocity * rel)
    assert np.all(np.abs(a) <= limits.acceleration * rel)
    # No jumps: velocity changes by at most A dt, position by at most max|v| dt.
    dt = dts[1:, None]
    dv = np.abs(np.diff(v, axis=0))
    assert np.all(dv <= limits.acceleration * dt * rel + 1e-10)
    dp = np.abs(np.diff(p, axis=0))
    vmax = np.maximum(np.abs(v[1:]), np.abs(v[:-1])) + np.abs(a).max(axis=0) * dt
    assert np.all(dp <= vmax * dt * rel + 1e-10)


def test_lowered_limit_is_reached_without_a_jump():
    cpg = CPG(1, transition_time=1.0)
    cpg.set_gait(GaitTarget(omega=1.0, offset=[0.0], phi_hat=[1.0]))
    cpg.start()
    cpg.step(5.0)
    res0 = run(cpg, np.full(100, 0.01))
    lim = JointLimits.from_sequences(1, position=[0.4], velocity=[2.0], acceleration=[3.0])
    cpg.set_limits(lim)
    res = run(cpg, np.full(600, 0.01))
    both = np.concatenate((res0['v'], res['v']))
    # The velocity never steps by more than A dt, even though the output was
    # outside the new position limit when it was set.
    assert np.abs(np.diff(both, axis=0)).max() <= 3.0 * 0.01 * (1 + 1e-9)
    assert np.all(np.abs(res['p'][300:]) <= 0.4 * (1 + 1e-9))
    assert cpg.limit_scale == pytest.approx(0.36)


def test_windows_are_phase_continuous_and_do_not_change_the_state():
    lim = JointLimits.from_sequences(17, position=[0.5], velocity=[0.9], acceleration=[8.0])
    cpg = CPG(17, transition_time=1.0, limits=lim)
    twin = CPG(17, transition_time=1.0, limits=lim)
    for c in (cpg, twin):
        c.set_gait(LEECH_POWER)
        c.start()
        c.step(0.3)
        c.set_gait(LEECH_FAST)  # mid-transition, limiter likely engaged
    grid = np.arange(100) * 0.01
    w1 = cpg.preview(grid)
    w1b = cpg.preview(grid)
    np.testing.assert_array_equal(w1.position, w1b.position)
    for _ in range(50):
        a, b = cpg.step(0.01), twin.step(0.01)
        np.testing.assert_array_equal(a.position, b.position)  # preview left no trace
    w2 = cpg.preview(grid)
    # Overlap of consecutive windows: identical samples at identical times.
    np.testing.assert_allclose(w2.time[:50], w1.time[50:], atol=1e-12)
    np.testing.assert_allclose(w2.position[:50], w1.position[50:], atol=1e-12)
    np.testing.assert_allclose(w2.velocity[:50], w1.velocity[50:], atol=1e-12)
    np.testing.assert_allclose(w2.position[0], a.position, atol=1e-12)


def test_advance_equals_repeated_steps_and_is_deterministic():
    grid = np.arange(1, 301) * 0.004
    cpgs = [CPG(17, transition_time=0.8) for _ in range(3)]
    for c in cpgs:
        c.set_gait(LEECH_SHAPE)
        c.start()
    batch = cpgs[0].advance(grid)
    steps = run(cpgs[1], np.full(300, 0.004))
    steps2 = run(cpgs[2], np.full(300, 0.004))
    np.testing.assert_array_equal(steps['p'], steps2['p'])  # bitwise deterministic
    # advance() integrates in closed form over the whole span: same up to round-off.
    np.testing.assert_allclose(batch.position, steps['p'], atol=1e-11)
    np.testing.assert_allclose(batch.velocity, steps['v'], atol=1e-10)
    np.testing.assert_allclose(batch.time, steps['t'], atol=1e-12)
    # The closed form does not depend on how an interval is split.
    a, b = CPG(17), CPG(17)
    for c in (a, b):
        c.set_gait(LEECH_POWER)
        c.start()
    a.step(0.5)
    for _ in range(50):
        b.step(0.01)
    np.testing.assert_allclose(a.last.position, b.last.position, atol=1e-12)


def test_feedback_entrains_the_rhythm_to_the_body():
    n, k, w_cpg, w_body = 4, 1.0, 3.0, 3.4
    gait = GaitTarget(omega=w_cpg, offset=np.zeros(n),
                      phi_hat=0.3 * np.exp(-1j * np.array([0.0, 0.5, 1.0, 1.5])))

    def simulate(gain):
        cpg = CPG(n, transition_time=2.0, feedback_gain=gain)
        cpg.set_gait(gait)
        cpg.start()
        cpg.step(6.0)
        dt, lead = 0.01, []
        for step in range(4000):
            t = step * dt
            # A body oscillating at its own frequency, with the planned phase lags.
            y = 0.3 * np.cos(w_body * t - np.array([0.0, 0.5, 1.0, 1.5]))
            cpg.set_feedback(y)
            cpg.step(dt)
            lead.append(wrap_angle(w_body * (t + dt) - 0.0 - cpg.phases[0]))
        return np.unwrap(np.array(lead))

    locked = simulate(k)
    # Adler: locked with sin(eps) = (w_body - w_cpg) / k; the lead stops drifting.
    tail = locked[-1500:]
    assert np.ptp(tail) < 0.15
    assert np.mean(tail) % (2 * np.pi) == pytest.approx(np.arcsin(0.4 / k), abs=0.1)
    free = simulate(0.0)
    # Without feedback the lead drifts at w_body - w_cpg = 0.4 rad/s.
    assert (free[-1] - free[-1500]) / 15.0 == pytest.approx(0.4, rel=0.02)


@pytest.mark.parametrize('build, message', [
    (lambda: CPG(0), 'n_joints'),
    (lambda: CPG(2, transition_time=0.0), 'transition_time'),
    (lambda: CPG(2, transition_time=2.0, feedback_gain=50.0), 'feedback_gain'),
    (lambda: CPG(2, limit_margin=0.95), 'limit_margin'),
    (lambda: JointLimits.from_sequences(3, position=[1.0, 2.0]), 'position_limits'),
    (lambda: JointLimits.from_sequences(2, velocity=[1.0, -1.0]), 'velocity_limits'),
    (lambda: JointLimits.from_sequences(2, acceleration=[float('nan')]),
     'acceleration_limits'),
    (lambda: GaitTarget(omega=-1.0, offset=[0.0], phi_hat=[1.0]), 'omega'),
    (lambda: GaitTarget(omega=1.0, offset=[0.0, 1.0], phi_hat=[1.0]), 'offset'),
    (lambda: GaitTarget(omega=1.0, offset=[0.0], phi_hat=[np.nan]), 'phi_hat'),
    (lambda: CPG(2).step(0.1), 'no gait'),
    (lambda: CPG(2).start(), 'no gait'),
])
def test_bad_configuration_names_the_field(build, message):
    with pytest.raises(InvalidArgumentError, match=message):
        build()


def test_bad_runtime_input_is_rejected_and_state_kept():
    cpg = CPG(2, transition_time=1.0)
    cpg.set_gait(GaitTarget(omega=1.0, offset=[0.0, 0.0], phi_hat=[1.0, 1.0]))
    cpg.start()
    before = cpg.step(0.1)
    for bad in (lambda: cpg.step(-1.0), lambda: cpg.step(float('nan')),
                lambda: cpg.set_scales(amplitude_scale=-1.0),
                lambda: cpg.set_scales(frequency_scale=0.0),
                lambda: cpg.set_gait(GaitTarget(omega=1.0, offset=[0.0], phi_hat=[1.0])),
                lambda: cpg.set_transition_time(-2.0)):
        with pytest.raises(InvalidArgumentError):
            bad()
    assert cpg.time == pytest.approx(0.1)
    np.testing.assert_array_equal(cpg.last.position, before.position)
    assert cpg.target_omega == 1.0


@pytest.fixture(scope='module')
def leech_gaits():
    """Optimal leech gaits from the solver: power, shape rate, power at twice the speed."""
    from rectifier_ros.scenarios import load_scenario
    scenario = load_scenario('leech')
    plans = [scenario.plan(objective='power'), scenario.plan(objective='shape_rate'),
             scenario.plan(objective='power', speed=-0.3)]
    assert all(p.status == 'ok' for p in plans)
    return [GaitTarget.from_gait(p.gait) for p in plans]


def test_solver_leech_gaits_change_smoothly_at_1khz(leech_gaits):
    power, shape, fast = leech_gaits
    T, dt = 1.0, 1e-3
    cpg = CPG(power.n_joints, transition_time=T)
    cpg.set_gait(power)
    cpg.start()
    events = {1500: lambda c: c.set_gait(shape), 3000: lambda c: c.set_gait(fast)}
    res = run(cpg, np.full(4500, dt), events)
    assert_continuous(res, np.full(4500, dt),
                      transition_accel_bound(cpg.rate, [power, shape, fast]))
    for idx, gait in ((1499, power), (2999, shape), (4499, fast)):
        amp = np.hypot(res['p'][idx] - gait.offset, res['v'][idx] / gait.omega)
        np.testing.assert_allclose(amp, gait.amplitudes, atol=2e-3 * gait.amplitudes.max())
    lags = wrap_angle(cpg.phases - np.angle(fast.phi_hat))
    assert np.abs(wrap_angle(lags - lags[0])).max() <= 2 * TOL * np.pi + 1e-9
    assert cpg.achievable_speed == pytest.approx(fast.speed)
