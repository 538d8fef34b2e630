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


r"""
The frequency of a command stream from its latest commands (no ROS).

For a harmonic :math:`\phi(t) = c + R\cos(\omega t + \psi)` (any centre,
amplitude and phase per joint) two samples :math:`d` apart satisfy

.. math::

    \phi_k - \phi_{k-1} = (\dot\phi_k + \dot\phi_{k-1})\,
    \frac{\tan(\omega d / 2)}{\omega}

(both sides are :math:`-2R\sin(\omega t_k + \psi - \omega d/2)` times
:math:`\sin(\omega d/2)`, resp. :math:`\omega\cos(\omega d/2)\tan(\omega d/2)/\omega`).
With :math:`x = \omega d/2` and :math:`T(x) = \tan x / x = 1 + x^2/3 + 2x^4/15 + \dots`
this reads :math:`y = S\,(T(x) - 1)`, :math:`y = 2\Delta\phi/d - S`,
:math:`S = \dot\phi_k + \dot\phi_{k-1}`: linear in :math:`\omega^2` up to the
factor :math:`c(x) = 3(T(x) - 1)/x^2` (1 at :math:`x = 0`).
:func:`harmonic_frequency` solves it in least squares over the joints and
the last pairs of commands (a pair that straddles a turning point of a
standing wave, :math:`S \approx 0`, weighs nothing; the other pair fixes
:math:`\omega`), by fixed-point iteration on :math:`c`.  It is exact for a
harmonic stream and follows a stream whose frequency changes within about
one command interval, where an estimate from the peaks over a window lags
by the window.
"""

import math

import numpy as np

#: Most fixed-point iterations on c(x) (each gains a factor ~2 x^2 / 5: 0.07 at x = 0.42).
ITERATIONS = 30


def _c(x):
    """Return 3 (tan x / x - 1) / x^2 (its series 1 + 2 x^2 / 5 near 0)."""
    if x < 1e-3:
        return 1.0 + 0.4 * x * x
    return 3.0 * (math.tan(x) / x - 1.0) / (x * x)


def harmonic_frequency(times, positions, velocities, max_phase=0.5 * math.pi):
    r"""
    Return the frequency (rad/s) of the harmonic through successive commands, or None.

    ``times`` (k,) increasing, ``positions`` and ``velocities`` (k, l), k >= 2
    (the module docstring's relation over the k - 1 pairs, in least squares
    over the joints and pairs: per pair only :math:`\langle y, S\rangle` and
    :math:`|S|^2` enter).  Returns 0.0 for a motion without oscillation
    (:math:`\omega^2 \le 0`: a ramp, or an exponential), None when the
    commands do not determine it (no velocity across any pair) or the
    frequency would exceed ``max_phase`` per command interval.
    """
    t = np.asarray(times, dtype=float)
    p = np.asarray(positions, dtype=float)
    v = np.asarray(velocities, dtype=float)
    d = np.diff(t)
    if t.size < 2 or np.any(d <= 0.0):
        return None
    s = v[1:] + v[:-1]                                 # (k-1, l)
    y = 2.0 * (p[1:] - p[:-1]) / d[:, None] - s
    ys = [float(a) for a in np.einsum('ij,ij->i', y, s)]
    ss = [float(a) for a in np.einsum('ij,ij->i', s, s)]
    b = [float(dj) ** 2 / 12.0 for dj in d]            # z_j = S_j b_j c(x_j) omega^2
    if not any(sj > 0.0 for sj in ss):
        return None
    q, x_max = 0.0, 0.5 * max_phase
    for _ in range(ITERATIONS):
        c = [_c(min(0.5 * math.sqrt(q) * float(dj), x_max)) for dj in d]
        num = sum(yj * bj * cj for yj, bj, cj in zip(ys, b, c))
        den = sum(sj * (bj * cj) ** 2 for sj, bj, cj in zip(ss, b, c))
        q, previous = num / den, q
        if q <= 0.0:
            return 0.0
        if abs(q - previous) <= 1e-12 * q:
            break
    omega = math.sqrt(q)
    return omega if omega * float(d.max()) < max_phase else None
