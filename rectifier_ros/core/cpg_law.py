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
The critically damped second-order law that every CPG state obeys.

Each state :math:`x` (frequency, amplitude, offset, phase error, input
phasor) follows its target :math:`x^*` by

.. math::

    \ddot x = a\left(\tfrac{a}{4}(x^* - x) - \dot x\right),
    \qquad \lambda = a/2,

i.e. :math:`\ddot y = -2\lambda\dot y - \lambda^2 y` for :math:`y = x - x^*`,
integrated in closed form,

.. math::

    y(t) = \bigl(y_0 + (\dot y_0 + \lambda y_0) t\bigr) e^{-\lambda t},

which is exact for any step, deterministic and vectorizes over time.  From
rest, :math:`|y(t)| \le (1 + \lambda t)e^{-\lambda t}|y_0|`; :func:`settling_rate`
picks :math:`\lambda` so that this bound equals a tolerance at a given time.
"""

import math

import numpy as np

from .errors import InvalidArgumentError
from .validation import positive_finite as positive

#: Relative settling tolerance reached at ``transition_time`` (from rest).
SETTLE_TOLERANCE = 1e-3


def settling_rate(transition_time, tolerance=SETTLE_TOLERANCE):
    r"""
    Return :math:`\lambda` with :math:`(1 + \lambda T)e^{-\lambda T} = tol` at T.

    Solves :math:`\log(1 + x) - x = \log(tol)` for :math:`x = \lambda T` by
    Newton's method (the left side is concave and decreasing for x > 0).
    """
    T = positive(transition_time, 'transition_time')
    tol = float(tolerance)
    if not 0.0 < tol < 1.0:
        raise InvalidArgumentError(f'settle_tolerance must be in (0, 1), got {tolerance!r}')
    target = math.log(tol)
    x = 1.0 - target
    for _ in range(60):
        g = math.log1p(x) - x - target
        step = g / (-x / (1.0 + x))
        x -= step
        if abs(step) < 1e-14 * x:
            break
    return x / T


def _decay(lam, dt):
    """``exp(-lam dt)`` and ``1 - exp(-lam dt)``: math for a float ``dt`` (cheaper), else numpy."""
    if isinstance(dt, float):
        return math.exp(-lam * dt), -math.expm1(-lam * dt)
    return np.exp(-lam * dt), -np.expm1(-lam * dt)


def damped_step(y, yd, lam, dt):
    r"""
    Deviation, rate and acceleration of the law after ``dt``.

    With :math:`E = e^{-\lambda\,dt}`:
    :math:`y(dt) = E((1 + \lambda dt) y + dt\,\dot y)`,
    :math:`\dot y(dt) = E((1 - \lambda dt)\dot y - \lambda^2 dt\,y)` and
    :math:`\ddot y(dt) = -2\lambda\dot y(dt) - \lambda^2 y(dt)`.

    ``y``, ``yd`` are (m,) arrays; ``dt`` a float, or a (k, 1) array for
    the states at k times (then every result is (k, m)).
    """
    ldt = lam * dt
    E = math.exp(-ldt) if isinstance(ldt, float) else np.exp(-ldt)
    y_new = (E * (1.0 + ldt)) * y
    y_new += (E * dt) * yd
    yd_new = (-E * lam * ldt) * y
    yd_new += (E * (1.0 - ldt)) * yd
    ydd_new = (-2.0 * lam) * yd_new
    ydd_new -= (lam * lam) * y_new
    return y_new, yd_new, ydd_new


def damped_integral(y, yd, lam, dt):
    r"""
    Integral of the deviation over ``[0, dt]``, :math:`\int_0^{dt} y(s)\,ds`.

    .. math::

        \int_0^{dt} y = y\frac{1 - E}{\lambda}
            + (\dot y + \lambda y)\Bigl(\frac{1 - E}{\lambda^2} - \frac{dt\,E}{\lambda}\Bigr)

    with :math:`E = e^{-\lambda\,dt}`; ``dt`` a float or an array.
    """
    E, omm = _decay(lam, dt)
    return y * omm / lam + (yd + lam * y) * (omm / (lam * lam) - dt * E / lam)
