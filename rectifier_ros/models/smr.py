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
The simple mechanical rectifier (disk-mass system, section 3.2.1).

Equation (3.9), with the misprinted second line corrected to the form used
by (3.10) (``rho^T S rho`` is identically zero; the rectifying term is
:math:`c\dot\rho^\top S\rho`):

.. math::

    m\ddot\rho + (c + d)\dot\rho + c\varpi S\rho &= u,\\
    J\dot\varpi + (a + c\rho^\top\rho)\varpi + c\dot\rho^\top S\rho &= 0,
    \qquad S = \begin{bmatrix}0 & 1\\-1 & 0\end{bmatrix}.

As a bilinear rectifier (2.6): :math:`\vartheta = \rho`, :math:`v = \varpi`,
``J -> m I``, ``D = (c + d) I``, ``K = 0``, ``B = I``, :math:`\Lambda_1 = cS`,
:math:`a_1 = a`, :math:`Q_1 = cI` and the "mass" of the second equation is
the disk inertia J.

Closed forms (Lemma 4, derived again in :func:`closed_form`): the optimal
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

from .registry import ModelBundle, ParameterSpec
from ..core.errors import InvalidArgumentError
from ..core.model import BilinearRectifier
from ..core.plant import BilinearPlant
from ..core.validation import as_positive_scalar

ROTATION = np.array([[0.0, 1.0], [-1.0, 0.0]])

PARAMETERS = (
    ParameterSpec('mass', 0.1, 'point mass m (kg)', min=1e-12),
    ParameterSpec('friction', 1.0, 'mass-disk friction coefficient c (N s/m)', min=1e-12),
    ParameterSpec('actuator_loss', 0.5, 'actuation loss d of the mass motion (N s/m)', min=0.0),
    ParameterSpec('bearing_friction', 0.2, 'disk bearing friction a (N m s)', min=1e-12),
    ParameterSpec('disk_inertia', 1.0, 'disk moment of inertia J (kg m^2)', min=1e-12),
)


def smr_model(mass=0.1, friction=1.0, actuator_loss=0.5, bearing_friction=0.2,
              disk_inertia=1.0):
    """Return the disk-mass rectifier (3.9) as a :class:`BilinearRectifier`."""
    m = as_positive_scalar(mass, 'mass')
    c = as_positive_scalar(friction, 'friction')
    d = as_positive_scalar(actuator_loss, 'actuator_loss', allow_zero=True)
    a = as_positive_scalar(bearing_friction, 'bearing_friction')
    jd = as_positive_scalar(disk_inertia, 'disk_inertia')
    eye = np.eye(2)
    return BilinearRectifier(
        J=m * eye, D=(c + d) * eye, K=np.zeros((2, 2)), B=eye,
        Lambda=(c * ROTATION)[None], Q0=[[a]], Q2=(c * eye)[None, None], m=jd,
        shape_names=('rho_1', 'rho_2'), actuator_names=('rho_1', 'rho_2'),
        name='disk-mass rectifier')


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


def build(params):
    """Build the SMR model bundle from resolved :data:`PARAMETERS`."""
    model = smr_model(params['mass'], params['friction'], params['actuator_loss'],
                      params['bearing_friction'], params['disk_inertia'])
    plant = BilinearPlant(model)
    plant.dynamics = 'nonlinear'   # (3.9) is exactly bilinear: both dynamics coincide
    return ModelBundle(bilinear=model, nonlinear=plant,
                       info={'family': 'smr', 'actuator_unit': 'm',
                             'note': 'the SMR equations (3.9) are exactly bilinear'})
