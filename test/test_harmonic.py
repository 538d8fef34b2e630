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

"""Exact single-harmonic fit (rectifier_ros.core.harmonic); no ROS."""

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from rectifier_ros.core.errors import InvalidArgumentError
from rectifier_ros.core.harmonic import fit_harmonic, fit_trajectory


def sampled(omega, offset, phasor, n, t0=0.0, endpoint=False, quantize=False):
    """Sample x0 + Re[x_hat e^{j w t}] at n uniform points over one period."""
    period = 2 * np.pi / omega
    count = n - 1 if endpoint else n
    t = t0 + np.arange(n) * period / count
    if quantize:  # builtin_interfaces/Duration resolution
        t = np.round(t * 1e9) / 1e9
    x = offset + (phasor * np.exp(1j * omega * t)[:, None]).real
    return t, x


harmonics = st.fixed_dictionaries({
    'n': st.integers(3, 200),
    'm': st.integers(1, 6),
    'omega': st.floats(0.05, 200.0),
    't0': st.floats(-10.0, 10.0),
    'endpoint': st.booleans(),
    'seed': st.integers(0, 2 ** 32 - 1),
})


@settings(max_examples=150, deadline=None)
@given(harmonics)
def test_fit_is_exact_for_any_single_harmonic(case):
    n, m = case['n'], case['m']
    endpoint = case['endpoint'] and n >= 4
    rng = np.random.default_rng(case['seed'])
    offset = rng.uniform(-2, 2, m)
    phasor = rng.uniform(0.01, 3, m) * np.exp(1j * rng.uniform(-np.pi, np.pi, m))
    t, x = sampled(case['omega'], offset, phasor, n, case['t0'], endpoint)
    fit = fit_harmonic(t, x)
    # Exactness up to double round-off: relative 1e-9 leaves ~6 digits of room
    # above the ~1e-15 error of evaluating cos at |omega t| <= 2000 rad.
    assert fit.is_single_harmonic
    assert fit.endpoint == endpoint
    assert fit.omega == pytest.approx(case['omega'], rel=1e-9)
    np.testing.assert_allclose(fit.offset, offset, rtol=0, atol=1e-9 * 5)
    np.testing.assert_allclose(fit.phasor, phasor, rtol=0, atol=1e-9 * 5)
    assert fit.residual <= 1e-10 * 5


def test_three_samples_suffice_and_two_do_not():
    t, x = sampled(2.0, np.array([0.3]), np.array([0.5 - 0.2j]), 3)
    fit = fit_harmonic(t, x)
    assert fit.phasor[0] == pytest.approx(0.5 - 0.2j, abs=1e-14)
    with pytest.raises(InvalidArgumentError, match='at least 3 samples'):
        fit_harmonic(t[:2], x[:2])


def test_quantized_duration_times_are_accepted():
    # time_from_start has 1 ns resolution; the fit must still be exact to ~omega * 1 ns.
    t, x = sampled(7.3, np.array([0.1, -0.4]), np.array([0.3j, 0.2 + 0.1j]), 64, 0.0,
                   quantize=True)
    fit = fit_trajectory(t, x)
    assert fit.omega == pytest.approx(7.3, rel=1e-7)
    np.testing.assert_allclose(fit.phi_hat, [0.3j, 0.2 + 0.1j], atol=1e-7)


def test_second_harmonic_is_rejected():
    t, x = sampled(3.0, np.array([0.0, 0.2]), np.array([1.0, 0.5j]), 32)
    # 1e-4 relative distortion is 100x the default rtol = 1e-6.
    x[:, 1] += 1e-4 * np.cos(2 * 3.0 * t)
    fit = fit_harmonic(t, x)
    assert not fit.is_single_harmonic
    assert fit.residual > fit.tolerance
    with pytest.raises(InvalidArgumentError, match=r'positions are not a single harmonic.*'
                                                   r'column 1'):
        fit_trajectory(t, x)


def test_tiny_oscillation_on_large_offset_keeps_its_period():
    # The tolerance scales with the oscillation, not the offset, so the period of a
    # small motion about a large posture is still identified.
    t, x = sampled(1.0, np.array([50.0]), np.array([1e-6]), 9, endpoint=True)
    fit = fit_harmonic(t, x)
    assert fit.endpoint and fit.omega == pytest.approx(1.0, rel=1e-9)


def test_velocities_and_accelerations_are_checked_against_positions():
    omega = 2.5
    phi_hat = np.array([0.4, 0.3 * np.exp(-1j)])
    t, x = sampled(omega, np.array([0.1, 0.0]), phi_hat, 24)
    v = (1j * omega * phi_hat * np.exp(1j * omega * t)[:, None]).real
    a = (-omega ** 2 * phi_hat * np.exp(1j * omega * t)[:, None]).real
    u_hat = np.array([2.0 + 1j, -1j])
    _, u = sampled(omega, np.zeros(2), u_hat, 24)
    fit = fit_trajectory(t, x, v, a, u)
    np.testing.assert_allclose(fit.u_hat, u_hat, atol=1e-12)
    np.testing.assert_allclose(fit.u_offset, 0.0, atol=1e-12)
    assert set(fit.residuals) == {'positions', 'efforts', 'velocities', 'accelerations'}
    with pytest.raises(InvalidArgumentError, match='velocities disagree'):
        fit_trajectory(t, x, -v)
    with pytest.raises(InvalidArgumentError, match='accelerations disagree'):
        fit_trajectory(t, x, v, 0.5 * a)
    with pytest.raises(InvalidArgumentError, match='efforts has 1 columns'):
        fit_trajectory(t, x, efforts=u[:, :1])


def _base():
    return sampled(1.0, np.zeros(2), np.ones(2), 8)


@pytest.mark.parametrize('mutate, message', [
    (lambda t, x: (t[::-1], x), 'strictly increasing'),
    (lambda t, x: (np.r_[t[:3], t[2], t[4:]], x), 'strictly increasing'),
    (lambda t, x: (t * np.r_[1.0, 1.0, 1.0, 1.01, 1.0, 1.0, 1.0, 1.0], x), 'uniformly'),
    (lambda t, x: (np.r_[t[:4], np.nan, t[5:]], x), 'times must be finite'),
    (lambda t, x: (t, np.where(np.arange(8)[:, None] == 2, np.inf, x)), 'finite'),
    (lambda t, x: (t, x[:-1]), '7 samples for 8 times'),
    (lambda t, x: (t.reshape(2, 4), x), 'times must be 1-D'),
    (lambda t, x: (t, np.zeros((8, 0))), 'channels'),
    (lambda t, x: (t, [['a'] * 2] * 8), 'real numbers'),
])
def test_bad_input_names_the_reason(mutate, message):
    t, x = mutate(*_base())
    with pytest.raises(InvalidArgumentError, match=message):
        fit_harmonic(t, x)
