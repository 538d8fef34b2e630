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
Turning gaits of the link chain: a curved nominal posture found by a root find.

The body-frame bilinear rectifier (:mod:`.body_bilinear`, p = 3) about a
posture bent to a uniform curvature :math:`\kappa` (joint angles
:math:`\phi_i = \phi_{\eta,i} - \kappa(\ell_i + \ell_{i+1})`, the arc of the
snake robots' steering bias) is planned with Theorem 1 along its first axis.
The period average of its velocity equation (2.6) for :math:`\vartheta =
\Re[\hat\vartheta e^{j\omega t}]` is the 3 x 3 system (3.3) for every axis

.. math::

    \bar Q\bar\xi = -\bar\tau, \qquad
    \bar Q_{ik} = Q^{(0)}_{ik} + \tfrac12\hat\vartheta^*Q^{(2)}_{ik}\hat\vartheta,\quad
    \bar\tau_i = \tfrac12\Re[(j\omega\hat\vartheta)^*\Lambda_i\hat\vartheta]

(:func:`average_velocity`, which also keeps the first harmonic of the
velocity in the average); on a curved posture :math:`Q^{(0)}` couples the
forward speed and the yaw rate, so the body turns.  :func:`plan_turn` finds
:math:`\kappa` by Brent's method so that :math:`\bar\xi_3/\rho` is the
commanded yaw rate, and at each :math:`\kappa` rescales the planning speed
(a secant step on :math:`\nu`) until :math:`\bar\xi_1` is the commanded
forward speed.  Signs are the model's: the yaw rate is
:math:`\dot\psi` (counter-clockwise positive in the model's x-y axes) and
the forward speed is along the model's +x body axis.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .body_bilinear import body_bilinearize
from .body_frame import BodyFrame
from ...core.errors import InvalidArgumentError
from ...core.solver import solve_optimal_gait


def curved_posture(chain, eta, kappa):
    r"""Link angles of ``eta`` bent by curvature ``kappa`` (1/m) at its heading (module doc)."""
    frame = BodyFrame(chain, eta)
    ell = chain.half_lengths
    dphi = -float(kappa) * (ell[:-1] + ell[1:])
    return frame.eta + frame.T @ dphi


def average_velocity(model, theta_hat, omega):
    r"""
    Period-average velocity (p,) of (2.6) under the shape :math:`\Re[\hat\vartheta e^{j\omega t}]`.

    :math:`\bar Q\bar\xi = -\bar\tau` of the module docstring, with the
    first harmonic of the velocity kept in the average of
    :math:`Q(\vartheta)\xi`: :math:`\hat\xi = -(j\omega m + Q^{(0)})^{-1}(j\omega
    A_0^\top\hat\vartheta + C\bar\xi)`, :math:`C_{ik} = q_{ik}^\top\hat\vartheta`,
    adds :math:`\tfrac12\Re[\bar C\hat\xi]` (second order, as the thrust).
    """
    th = np.asarray(theta_hat, dtype=complex)
    p = model.p
    Qbar = model.Q0 + 0.5 * np.real(np.einsum('i,abij,j->ab', th.conj(), model.Q2, th))
    tau = 0.5 * np.real(np.einsum('i,aij,j->a', (1j * omega * th).conj(), model.Lambda, th))
    C = model.Q1 @ th
    M = 1j * omega * model.m * np.eye(p) + model.Q0
    a = -np.linalg.solve(M, 1j * omega * (model.A0.T @ th))
    Bm = -np.linalg.solve(M, C)
    lhs = Qbar + 0.5 * np.real(C.conj() @ Bm)
    rhs = -tau - 0.5 * np.real(C.conj() @ a)
    return np.linalg.solve(lhs, rhs)


@dataclass(frozen=True)
class TurnPlan:
    r"""
    A turning gait and what the bilinear model predicts for it.

    Attributes
    ----------
    result : GaitResult
        Theorem 1 at the curved posture (planning speed ``plan_speed``).
    model : BilinearRectifier
        The body-frame bilinear rectifier at the curved posture.
    curvature : float
        Bias curvature (1/m).
    eta : (n,) ndarray
        Link angles of the curved posture (heading 0).
    velocity : (3,) ndarray
        Predicted average body velocity :math:`\bar\xi`.
    yaw_radius : float
        :math:`\rho` of the curved posture (m).
    yaw_rate_target, speed_target, plan_speed : float

    """

    result: object
    model: object
    curvature: float
    eta: np.ndarray
    velocity: np.ndarray
    yaw_radius: float
    yaw_rate_target: float
    speed_target: float
    plan_speed: float

    @property
    def yaw_rate_predicted(self):
        """Predicted average yaw rate (rad/s)."""
        return float(self.velocity[2] / self.yaw_radius)

    @property
    def speed_predicted(self):
        """Predicted average forward speed (m/s)."""
        return float(self.velocity[0])

    def summary(self):
        """JSON-able fields added to a plan: targets, predictions, curvature."""
        return {'yaw_rate_target': float(self.yaw_rate_target),
                'yaw_rate_predicted': self.yaw_rate_predicted,
                'curvature': float(self.curvature),
                'turn_speed_predicted': self.speed_predicted,
                'turn_plan_speed': float(self.plan_speed),
                'lateral_speed_predicted': float(self.velocity[1])}


def plan_turn(chain, eta, speed, yaw_rate, solve_kwargs, actuated_joints=None,
              actuator_names=None, xtol=1e-9, speed_rtol=1e-4, max_speed_steps=8):
    """
    Plan the optimal gait with average forward ``speed`` and average ``yaw_rate``.

    ``solve_kwargs`` are the :func:`solve_optimal_gait` arguments other than
    the model and the speed.  Returns a :class:`TurnPlan`; raises
    :class:`InvalidArgumentError` when no curvature up to one turn over the
    body length reaches the yaw rate.
    """
    speed, yaw_rate = float(speed), float(yaw_rate)
    if not np.isfinite(yaw_rate) or not np.isfinite(speed) or speed == 0:
        raise InvalidArgumentError('speed must be finite and nonzero and yaw_rate finite')
    kwargs = {k: v for k, v in dict(solve_kwargs).items() if k != 'speed'}
    cache = {}

    def at(kappa):
        if kappa in cache:
            return cache[kappa]
        eta_k = curved_posture(chain, eta, kappa)
        model = body_bilinearize(chain, eta_k, actuated_joints, actuator_names)
        rho = BodyFrame(chain, eta_k).yaw_radius
        nu = speed
        for _ in range(max_speed_steps):
            res = solve_optimal_gait(model, speed=nu, **kwargs)
            if res.gait is None:
                raise InvalidArgumentError(f'no gait at curvature {kappa:g}: {res.message}')
            xi = average_velocity(model, res.gait.theta_hat, res.gait.omega)
            if abs(xi[0] - speed) <= speed_rtol * abs(speed):
                break
            nu *= speed / xi[0]
        out = TurnPlan(res, model, float(kappa), eta_k, xi, rho, yaw_rate, speed, nu)
        cache[kappa] = out
        return out

    def gap(kappa):
        return at(kappa).yaw_rate_predicted - yaw_rate

    g0 = gap(0.0)
    if g0 == 0:
        return at(0.0)
    limit = 2 * np.pi / chain.length
    step = 0.02 * limit
    # The yaw rate is odd in kappa for a symmetric chain: march the way it moves towards
    # the target until the gap changes sign, then Brent's method on the last step.
    sign = 1.0 if (gap(step) - g0) * g0 < 0 else -1.0
    k_prev, k = 0.0, sign * step
    while abs(k) <= limit:
        try:
            crossed = np.sign(gap(k)) != np.sign(g0)
        except InvalidArgumentError as exc:
            raise InvalidArgumentError(
                f'yaw rate {yaw_rate:g} rad/s is not reached at speed {speed:g} m/s: the '
                f'largest yaw rate found is {at(k_prev).yaw_rate_predicted:.4g} rad/s at '
                f'curvature {k_prev:.4g} 1/m, beyond it {exc}') from None
        if crossed:
            lo, hi = sorted((k_prev, k))
            return at(brentq(gap, lo, hi, xtol=xtol))
        k_prev, k = k, k + sign * step
    raise InvalidArgumentError(
        f'yaw rate {yaw_rate:g} rad/s is not reached by curvatures up to {limit:.3g} 1/m '
        f'(one turn per body length) at speed {speed:g} m/s')
