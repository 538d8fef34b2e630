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
The optimal gaits of the simple mechanical rectifier in closed form (Lemma 4).

Lemma 4, derived again in :func:`closed_form`: the optimal
orbit is the circle :math:`\rho = \alpha(\cos\omega t, \sin\omega t)`
(counterclockwise for :math:`\varpi_o > 0`) with

* shape derivative :math:`\langle\|\dot\rho\|^2\rangle`: :math:`\omega = 2|\varpi_o|`,
  :math:`\alpha = \sqrt{a_c}`, cycle-average cost :math:`4 a_c\varpi_o^2`;
* input power :math:`\langle\dot\rho^\top u\rangle`:
  :math:`\omega = (1 + s)|\varpi_o|`, :math:`s = \sqrt{d_c/(1 + d_c)}`,
  :math:`\alpha = \sqrt{a_c}\,(1 + 1/d_c)^{1/4}`, cycle-average cost
  :math:`a\,d_c(1 + \sqrt{1 + 1/d_c})^2\varpi_o^2`,

with :math:`a_c = a/c`, :math:`d_c = d/c`.  Table 3.2 prints the costs as
:math:`\hat\rho^* X_\omega\hat\rho` -- twice the cycle average of (3.1) -- and
the power-optimal amplitude as :math:`\sqrt{a_c}\sqrt{1 + 1/d_c}`, which does
not follow from the proof: with :math:`\alpha^2 = a_c\varpi_o/(\omega -
\varpi_o)` and :math:`\omega - \varpi_o = s\varpi_o` one gets
:math:`\alpha^2 = a_c/s = a_c\sqrt{1 + 1/d_c}`.
"""

import numpy as np

from ...core.errors import InvalidArgumentError
from ...core.validation import as_positive_scalar


def closed_form(objective, speed, friction, actuator_loss, bearing_friction):
    """
    Lemma 4 re-derived: optimal ``omega``, ``alpha`` and cycle-average cost.

    ``objective`` is ``'power'`` or ``'shape_rate'`` (``||rho_dot||^2``);
    ``speed`` is the disk speed (either sign).  Returns a dict with
    ``omega`` (> 0), ``alpha``, ``cost`` (cycle average, the convention of
    (3.1)) and ``cost_table_3_2`` (``rho_hat^* X rho_hat``, twice the
    average, as printed).  ``rho(t) = alpha (cos wt, sign(speed) sin wt)``.
    """
    c = as_positive_scalar(friction, 'friction')
    a = as_positive_scalar(bearing_friction, 'bearing_friction')
    d = as_positive_scalar(actuator_loss, 'actuator_loss', allow_zero=True)
    w0 = abs(float(speed))
    if w0 == 0:
        raise InvalidArgumentError('speed must be nonzero')
    ac = a / c
    if objective == 'shape_rate':
        omega, alpha2, cost = 2 * w0, ac, 4 * ac * w0 ** 2
    elif objective == 'power':
        if d == 0:
            raise InvalidArgumentError('the power-optimal SMR gait needs actuator_loss > 0 '
                                       '(with d = 0 the optimum is at omega -> speed)')
        dc = d / c
        s = np.sqrt(dc / (1 + dc))
        omega = (1 + s) * w0
        alpha2 = ac / s
        cost = a * dc * (1 + np.sqrt(1 + 1 / dc)) ** 2 * w0 ** 2
    else:
        raise InvalidArgumentError(f"closed form known for 'power' and 'shape_rate', not "
                                   f'{objective!r}')
    return {'omega': float(omega), 'alpha': float(np.sqrt(alpha2)), 'cost': float(cost),
            'cost_table_3_2': float(2 * cost)}
