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
Amplitude measures of a gait: what an amplitude bound or check applies to.

Of the shape phasor :math:`\hat\vartheta` and the actuator displacements
:math:`\hat\phi = B^\top\hat\vartheta`:

``shape_norm``
    :math:`\|\hat\vartheta\|`;
``shape_max``
    :math:`\max_i |\hat\vartheta_i|`;
``actuator_max``
    :math:`\max_i |\hat\phi_i|`;
``actuator_norm``
    :math:`\|\hat\phi\|`.

The solver's ``max_amplitude`` (the beta blend, 3.2) and the planner's
small-oscillation check both use these definitions.
"""

import numpy as np

from .errors import InvalidArgumentError

AMPLITUDE_MEASURES = ('shape_norm', 'shape_max', 'actuator_max', 'actuator_norm')


def check_amplitude_measure(measure):
    """Return ``measure`` if it names a measure or is callable; else raise InvalidArgumentError."""
    if not callable(measure) and measure not in AMPLITUDE_MEASURES:
        raise InvalidArgumentError(
            f'amplitude_measure must be one of {", ".join(AMPLITUDE_MEASURES)} or a callable, '
            f'got {measure!r}')
    return measure


def amplitude(measure, theta_hat, B):
    """
    Amplitude of the shape phasor ``theta_hat`` under ``measure``.

    ``measure`` is one of :data:`AMPLITUDE_MEASURES` or a callable
    ``f(theta_hat) -> float``; ``B`` (n, l) is the actuator matrix.
    """
    if callable(measure):
        return float(measure(theta_hat))
    if measure == 'shape_norm':
        return float(np.linalg.norm(theta_hat))
    if measure == 'shape_max':
        return float(np.max(np.abs(theta_hat)))
    phi = B.T @ theta_hat
    if measure == 'actuator_max':
        return float(np.max(np.abs(phi)))
    return float(np.linalg.norm(phi))


def gait_amplitudes(gait):
    """Every named measure of a :class:`~rectifier_ros.core.gait.Gait`: ``{measure: value}``."""
    return {m: amplitude(m, gait.theta_hat, gait.B) for m in AMPLITUDE_MEASURES}
