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


"""The frequency of a command stream from its latest commands (core.stream_frequency)."""

import math

import numpy as np
import pytest
from rectifier_ros.core.stream_frequency import harmonic_frequency


@pytest.mark.parametrize('omega', [0.5, 6.0, 53.5, 85.0, 140.0])
def test_harmonic_frequency_is_exact_for_a_harmonic_stream(omega):
    # 17 joints, any centre, amplitude and phase, commands 10 +- 1 ms apart: the relation
    # is exact, so the estimate is to rounding and the fixed point (1e-7 relative).
    rng = np.random.default_rng(int(omega * 10))
    t = np.cumsum(0.01 + rng.uniform(-0.001, 0.001, 3))
    c, amp, ph = rng.normal(size=17), rng.uniform(0.1, 0.5, 17), rng.uniform(0, 6.3, 17)
    p = c + amp * np.cos(omega * t[:, None] + ph)
    v = -amp * omega * np.sin(omega * t[:, None] + ph)
    assert harmonic_frequency(t, p, v) == pytest.approx(omega, rel=1e-7)
    assert harmonic_frequency(t[1:], p[1:], v[1:]) == pytest.approx(omega, rel=1e-7)


def test_harmonic_frequency_of_degenerate_streams():
    # A ramp has no oscillation (0); a standing wave across its turning point determines
    # nothing from one pair (None) but does from two; beyond max_phase per interval: None.
    t = np.array([0.0, 0.01, 0.02])
    ramp = np.outer(t, [1.0, -2.0])
    assert harmonic_frequency(t, ramp, np.ones_like(ramp) * [1.0, -2.0]) == 0.0
    w, ts = 53.0, t - 0.005
    p = 0.3 * np.cos(w * ts[:, None]) * np.ones(3)
    v = -0.3 * w * np.sin(w * ts[:, None]) * np.ones(3)
    assert harmonic_frequency(ts[:2], p[:2], v[:2]) is None
    assert harmonic_frequency(ts, p, v) == pytest.approx(w, rel=1e-7)
    fast = 0.6 * math.pi / 0.01
    assert harmonic_frequency(t, np.cos(fast * t)[:, None], -fast * np.sin(fast * t)[:, None]) \
        is None


def test_harmonic_frequency_follows_a_changing_frequency():
    # A stream whose frequency falls at 30 rad/s^2 (a regulator's trim, 85 -> 72 rad/s):
    # the estimate from the last three commands is the frequency about one interval
    # back, within 0.03 * 30 = 1 rad/s of the latest (peaks over 0.5 s: 15 rad/s high).
    t = np.array([0.48, 0.49, 0.50])
    phase = 85.0 * t - 15.0 * t * t                   # omega(t) = 85 - 30 t
    p = 0.5 * np.cos(phase)[:, None] * np.ones(2)
    v = (-0.5 * (85.0 - 30.0 * t) * np.sin(phase))[:, None] * np.ones(2)
    assert abs(harmonic_frequency(t, p, v) - (85.0 - 30.0 * 0.5)) < 1.0
