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
"""

import numpy as np

from ...core.model import BilinearRectifier
from ...core.validation import as_positive_scalar

#: S of (3.9).
ROTATION = np.array([[0.0, 1.0], [-1.0, 0.0]])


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
