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
A sinusoidal gait (Theorem 1): phasors to sampled trajectories.

Phasor convention (section 1.4): :math:`x(t) = \Re[\hat x e^{j\omega t}]`, so
the amplitude of entry ``i`` is :math:`|\hat x_i|` and its phase
:math:`\arg \hat x_i` (a larger phase leads).  The optimal input and shape are

.. math::

    u(t) = \Re[\hat u e^{j\omega t}], \qquad
    \vartheta(t) = \Re[P(\omega)\hat u e^{j\omega t}], \qquad
    \phi(t) = B^\top(\eta + \vartheta(t)).
"""

from dataclasses import dataclass

import numpy as np

from .errors import InvalidArgumentError


def _readonly(arr, dtype):
    out = np.array(arr, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class Gait:
    r"""
    A single-harmonic periodic gait about a nominal posture.

    Attributes
    ----------
    omega : float
        Frequency in rad/s.
    u_hat : (l,) complex ndarray
        Input phasor (torque or force per actuator).
    theta_hat : (n,) complex ndarray
        Shape phasor :math:`\hat\vartheta = P(\omega)\hat u`.
    eta : (n,) ndarray
        Nominal posture.
    B : (n, l) ndarray
        Actuator matrix; actuator displacements are ``B.T @ theta``.
    cost : float
        Cycle-average cost (3.1) in SI units (nan if not computed).
    speed : float
        Predicted average speed (4.10) in m/s.
    speed_target : float
        The speed the gait was planned for (nan if none).
    beta : float
        Weight of the objective in the amplitude blend (3.2); 1 when unblended.
    objective : str
        Name of the objective minimized.
    joint_names : tuple of str
        Actuator names, in the order of ``u_hat``.

    """

    omega: float
    u_hat: np.ndarray
    theta_hat: np.ndarray
    eta: np.ndarray
    B: np.ndarray
    cost: float = float('nan')
    speed: float = float('nan')
    speed_target: float = float('nan')
    beta: float = 1.0
    objective: str = ''
    joint_names: tuple = ()

    def __post_init__(self):
        omega = float(self.omega)
        if not np.isfinite(omega) or omega <= 0:
            raise InvalidArgumentError(f'gait frequency must be positive, got {omega}')
        object.__setattr__(self, 'omega', omega)
        B = _readonly(self.B, float)
        u_hat = _readonly(self.u_hat, complex).reshape(-1)
        theta_hat = _readonly(self.theta_hat, complex).reshape(-1)
        eta = _readonly(self.eta, float).reshape(-1)
        n, ell = B.shape
        if u_hat.shape != (ell,) or theta_hat.shape != (n,) or eta.shape != (n,):
            raise InvalidArgumentError(
                f'gait shapes disagree: B {B.shape}, u_hat {u_hat.shape}, '
                f'theta_hat {theta_hat.shape}, eta {eta.shape}')
        for name, arr in (('u_hat', u_hat), ('theta_hat', theta_hat), ('eta', eta)):
            if not np.all(np.isfinite(arr)):
                raise InvalidArgumentError(f'gait {name} must be finite')
        names = tuple(self.joint_names) or tuple(f'joint_{i + 1}' for i in range(ell))
        if len(names) != ell:
            raise InvalidArgumentError(f'{len(names)} joint names for {ell} actuators')
        for attr, value in (('B', B), ('u_hat', u_hat), ('theta_hat', theta_hat),
                            ('eta', eta), ('joint_names', names)):
            object.__setattr__(self, attr, value)

    # -- derived phasors -------------------------------------------------------
    @property
    def period(self):
        """Period ``2 pi / omega`` in s."""
        return 2.0 * np.pi / self.omega

    @property
    def phi_hat(self):
        """Actuator displacement phasor ``B^T theta_hat`` (joint angles)."""
        return self.B.T @ self.theta_hat

    @property
    def phi_offset(self):
        """Actuator displacements at the nominal posture, ``B^T eta``."""
        return self.B.T @ self.eta

    @property
    def amplitudes(self):
        """Amplitude of each actuator displacement, ``|phi_hat|``."""
        return np.abs(self.phi_hat)

    @property
    def phases(self):
        """Phase of each actuator displacement (rad, unwrapped along the body)."""
        return np.unwrap(np.angle(self.phi_hat))

    @property
    def phase_lag(self):
        """Head-to-tail phase lag: unwrapped phase of the first minus the last actuator."""
        ph = self.phases
        return float(ph[0] - ph[-1])

    @property
    def shape_amplitude(self):
        """Norm of the shape phasor, ``||theta_hat||``."""
        return float(np.linalg.norm(self.theta_hat))

    # -- sampling ----------------------------------------------------------------
    def sample(self, t):
        """
        Evaluate the gait at times ``t`` (scalar or 1-D array, s).

        Returns a dict of arrays, time along the first axis when ``t`` is an
        array: ``theta``, ``theta_dot``, ``theta_ddot`` (n), ``phi``,
        ``phi_dot``, ``phi_ddot`` (l, actuator displacements with the nominal
        posture), ``u`` and ``u_dot`` (l).
        """
        t = np.asarray(t, dtype=float)
        rot = np.exp(1j * self.omega * t)[..., None]
        jw = 1j * self.omega
        th = self.theta_hat * rot
        ph = self.phi_hat * rot
        uu = self.u_hat * rot
        return {
            'theta': self.eta + th.real,
            'theta_dot': (jw * th).real,
            'theta_ddot': (jw * jw * th).real,
            'phi': self.phi_offset + ph.real,
            'phi_dot': (jw * ph).real,
            'phi_ddot': (jw * jw * ph).real,
            'u': uu.real,
            'u_dot': (jw * uu).real,
        }

    def one_period(self, samples_per_cycle=64):
        """Sample one period uniformly at ``samples_per_cycle`` points, t in [0, T)."""
        if int(samples_per_cycle) < 3:
            raise InvalidArgumentError('samples_per_cycle must be at least 3')
        t = np.arange(int(samples_per_cycle)) * self.period / int(samples_per_cycle)
        out = self.sample(t)
        out['t'] = t
        return out

    def scaled(self, amplitude_scale=1.0, frequency_scale=1.0):
        """
        Return the gait with scaled amplitude and frequency.

        The predicted speed and cost are not recomputed (they need the
        model): speed scales as ``amplitude_scale**2`` only at fixed
        frequency and small speed, so they are set to nan unless both scales
        are 1.
        """
        keep = amplitude_scale == 1.0 and frequency_scale == 1.0
        return Gait(omega=self.omega * frequency_scale,
                    u_hat=self.u_hat * amplitude_scale,
                    theta_hat=self.theta_hat * amplitude_scale,
                    eta=self.eta, B=self.B,
                    cost=self.cost if keep else float('nan'),
                    speed=self.speed if keep else float('nan'),
                    speed_target=self.speed_target, beta=self.beta,
                    objective=self.objective, joint_names=self.joint_names)

    def summary(self):
        """JSON-able dict: the fields of the design's ``--json`` output."""
        def num(x):
            x = float(x)
            return x if np.isfinite(x) else None
        return {
            'objective': self.objective,
            'frequency': self.omega,
            'period': self.period,
            'cost': num(self.cost),
            'speed_target': num(self.speed_target),
            'speed_predicted': num(self.speed),
            'beta': num(self.beta),
            'phase_lag': self.phase_lag,
            'shape_amplitude': self.shape_amplitude,
            'joints': [{'name': nm, 'amplitude': float(a), 'phase': float(p)}
                       for nm, a, p in zip(self.joint_names, self.amplitudes, self.phases)],
        }
