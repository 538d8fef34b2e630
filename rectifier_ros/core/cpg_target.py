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
The gait a CPG converges to, in actuator space (Theorem 1 per actuator).

:math:`\phi_i(t) = \phi_{0,i} + \Re[\hat\phi_i e^{j\omega t}]` and the input
:math:`u_i(t) = u_{0,i} + \Re[\hat u_i e^{j\omega t}]`, built from a planned
:class:`~rectifier_ros.core.gait.Gait` or from a fitted trajectory
(:class:`~rectifier_ros.core.harmonic.TrajectoryFit`).
"""

from dataclasses import dataclass

import numpy as np

from .cpg_law import positive
from .errors import InvalidArgumentError

TWO_PI = 2.0 * np.pi


def vector(value, n, name, dtype=float, default=0.0):
    """Return ``value`` as a finite (n,) array (``default`` everywhere when None)."""
    if value is None:
        return np.full(n, default, dtype=dtype)
    try:
        arr = np.array(value, dtype=dtype).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f'{name} must be numeric ({exc})') from None
    if arr.size != n:
        raise InvalidArgumentError(f'{name} has {arr.size} entries; expected {n}')
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError(f'{name} must be finite (found NaN or Inf)')
    return arr


def wrap_angle(x):
    """Wrap angles to ``[-pi, pi)``."""
    return (np.asarray(x) + np.pi) % TWO_PI - np.pi


@dataclass(frozen=True, eq=False)
class GaitTarget:
    """
    The gait the CPG converges to (actuator space).

    Attributes
    ----------
    omega : float
        Frequency (rad/s), > 0.
    offset : (l,) ndarray
        Nominal actuator displacements ``phi_0`` (e.g. ``B^T eta``).
    phi_hat : (l,) complex ndarray
        Displacement phasors.
    u_hat, u_offset : (l,) ndarray, optional
        Input phasor and mean (zeros by default).
    names : tuple of str
        Joint names (may be empty).
    speed : float
        Predicted average speed of the gait (m/s), nan when unknown.

    """

    omega: float
    offset: np.ndarray
    phi_hat: np.ndarray
    u_hat: np.ndarray = None
    u_offset: np.ndarray = None
    names: tuple = ()
    speed: float = float('nan')

    def __post_init__(self):
        omega = positive(self.omega, 'gait omega')
        phi_hat = np.array(self.phi_hat, dtype=complex).reshape(-1)
        n = phi_hat.size
        if n == 0:
            raise InvalidArgumentError('gait phi_hat must have at least one actuator')
        if not np.all(np.isfinite(phi_hat)):
            raise InvalidArgumentError('gait phi_hat must be finite (found NaN or Inf)')
        offset = vector(self.offset, n, 'gait offset')
        u_hat = vector(self.u_hat, n, 'gait u_hat', complex)
        u_offset = vector(self.u_offset, n, 'gait u_offset')
        names = tuple(str(x) for x in self.names)
        if names and len(names) != n:
            raise InvalidArgumentError(f'gait names has {len(names)} entries; expected {n}')
        for attr, value in (('omega', omega), ('phi_hat', phi_hat), ('offset', offset),
                            ('u_hat', u_hat), ('u_offset', u_offset), ('names', names),
                            ('speed', float(self.speed))):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, attr, value)

    @property
    def n_joints(self):
        """Count of actuators."""
        return self.phi_hat.size

    @property
    def amplitudes(self):
        """``|phi_hat|`` per actuator."""
        return np.abs(self.phi_hat)

    @classmethod
    def from_gait(cls, gait):
        """Build the target of a :class:`rectifier_ros.core.gait.Gait`."""
        return cls(omega=gait.omega, offset=gait.phi_offset, phi_hat=gait.phi_hat,
                   u_hat=gait.u_hat, names=gait.joint_names, speed=gait.speed)

    @classmethod
    def from_fit(cls, fit, names=(), speed=float('nan')):
        """Build the target of a :class:`rectifier_ros.core.harmonic.TrajectoryFit`."""
        return cls(omega=fit.omega, offset=fit.offset, phi_hat=fit.phi_hat,
                   u_hat=fit.u_hat, u_offset=fit.u_offset, names=names, speed=speed)
