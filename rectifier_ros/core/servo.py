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


"""
The joint servo of the plant node: PD gains from a pole placement and the state feedback.

:func:`servo_gains` places the closed-loop poles of the nominal plant in
actuator coordinates; :class:`JointServo` is the feedback ``u(t, x)`` that
:class:`~rectifier_ros.core.stepper.PlantStepper` evaluates at every RK4
stage (or, through :meth:`JointServo.affine`, inside a compiled kernel).
"""

import math

import numpy as np

from .errors import InvalidArgumentError
from .reference import sample_feedforward, sample_reference
from .stepper import _check_step


def servo_gains(J, B, D, bandwidth, damping=1.0):
    r"""
    PD gains of a joint servo with closed-loop poles at ``-bandwidth``.

    In actuator coordinates :math:`\phi = B^\top\theta` the nominal plant
    :math:`J\ddot\theta + D\dot\theta = Bu` has the inertia
    :math:`M = (B^\top J^{-1} B)^{-1}` and damping
    :math:`D_\phi = M B^\top J^{-1} D J^{-1} B M`.  With

    .. math::

        K_p = \omega_n^2 M + \omega_n D_\phi, \qquad K_d = 2\zeta\omega_n M

    each mode obeys :math:`s^2 + (d + 2\zeta\omega_n)s + \omega_n^2 + \omega_n d
    = 0`; for :math:`\zeta = 1` its roots are :math:`-\omega_n` and
    :math:`-(\omega_n + d)` whatever the damping-to-inertia ratio ``d``
    (damping-dominated swimmers included).  Returns ``(Kp, Kd)``, (l, l).
    """
    wn = _check_step(bandwidth, 'bandwidth')
    zeta = float(damping)
    if not math.isfinite(zeta) or zeta < 0:
        raise InvalidArgumentError(f'`damping` must be >= 0, got {damping!r}')
    J, B, D = (np.asarray(a, dtype=float) for a in (J, B, D))
    try:
        jib = np.linalg.solve(J, B)
        M = np.linalg.inv(B.T @ jib)
    except np.linalg.LinAlgError:
        raise InvalidArgumentError('the joint servo needs a nonsingular inertia J') from None
    M = 0.5 * (M + M.T)
    Dphi = M @ jib.T @ D @ jib @ M
    Dphi = 0.5 * (Dphi + Dphi.T)
    return wn ** 2 * M + wn * Dphi, 2 * zeta * wn * M


class JointServo:
    """
    State feedback ``u = Kp (phi_r - B^T theta) + Kd (phi_dot_r - B^T theta_dot) + u_ff``.

    Callable as ``control(t, x)`` for :meth:`PlantStepper.step`; the
    reference is any of :mod:`~rectifier_ros.core.reference` (set
    :attr:`reference`), ``u_ff`` its feedforward at the time
    (:func:`~rectifier_ros.core.reference.sample_feedforward`).
    """

    def __init__(self, B, kp, kd, n, reference):
        self.Bt = np.ascontiguousarray(np.asarray(B, dtype=float).T)
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        self._n = int(n)
        self.reference = reference

    def affine(self, times, size):
        """
        Write the servo as affine state feedback at ``times``: ``u = U[i] - G @ x``.

        Returns ``U`` (T, l) ``= Kp phi_r + Kd phi_dot_r + u_ff`` and ``G`` (l, size)
        ``= [Kp B^T, Kd B^T, 0]``, what compiled RK4 steps take
        (:meth:`PlantStepper.step` with ``control=`` a servo).
        """
        ref = self.reference
        pos, vel = sample_reference(ref, times)
        U = pos @ self.kp.T
        U += vel @ self.kd.T
        u_ff = sample_feedforward(ref, times)
        if u_ff is not None:
            U += u_ff
        key = (self.kp, self.kd, self.Bt, size)
        cached = getattr(self, '_gain', None)
        if cached is None or any(a is not b for a, b in zip(cached[0], key)):
            n = self._n
            G = np.zeros((self.kp.shape[0], size))
            G[:, :n] = self.kp @ self.Bt
            G[:, n:2 * n] = self.kd @ self.Bt
            G.setflags(write=False)
            self._gain = cached = (key, G)
        return U, cached[1]

    def __call__(self, t, x):
        """Return the servo input at time ``t`` and state ``x``."""
        ref, n, bt = self.reference, self._n, self.Bt
        u = (self.kp @ (ref.position(t) - bt @ x[:n])
             + self.kd @ (ref.velocity(t) - bt @ x[n:2 * n]))
        u_ff = sample_feedforward(ref, np.array([t]))
        return u if u_ff is None else u + np.reshape(u_ff, (-1, u.size))[-1]
