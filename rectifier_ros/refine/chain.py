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
The nonlinear link chain (2.3) with its actuated joints prescribed, in a body frame.

The actuated joint angles follow the gait, :math:`B_a^\top\theta = B_a^\top\eta +
\Re[\hat\phi e^{j\omega t}]`, as a position-controlled chain runs them (the
plant node's shape mode); the rest of the shape moves by the dynamics.  With
:math:`P = B_a(B_a^\top B_a)^{-1}` and :math:`Z = [e, Z_u]` spanning the null
space of :math:`B_a^\top` (:math:`e` the rigid rotation, :math:`Z_u` the
unactuated joints, orthonormal and orthogonal to :math:`e`),

.. math::

    \theta = \eta + P\tilde\phi(t) + Z q(t), \qquad
    Z^\top\tau = 0, \qquad u = P^\top\tau, \qquad
    m\dot w + N^\top\Gamma(R\dot\theta + N\dot w) = 0,

    \tau = J(\theta)\ddot\theta + C(\theta,\dot\theta)\dot\theta + BK_oB^\top\theta
    + BD_oB^\top\dot\theta + R^\top\Gamma(R\dot\theta + N\dot w)

(the first equation of (2.3) is :math:`\tau = B_a u`; its components along
:math:`Z` carry no input).  Every term is invariant under a rigid rotation
of the body and the world velocity together, so in the frame turned by the
body's mean link angle :math:`\alpha = q_1` the equations involve only
:math:`\dot\alpha, \ddot\alpha` and the body-frame velocity :math:`v_b`
(:math:`\dot w = R(\alpha)v_b`, :math:`\ddot w = R(\alpha)(\dot v_b +
\dot\alpha J_2 v_b)`, :math:`J_2 = [0, -1; 1, 0]`).

:func:`generalized_forces` evaluates :math:`\tau` and the net drag with
appendix 6.2 written for batches of points (leading dimensions broadcast)
and only analytic operations, so that complex-step derivatives are exact.
"""

import math

import numpy as np
from scipy.linalg import null_space

from ..core.errors import InvalidModelError


def _mm(a, M):
    """Return ``a @ M`` for a batch ``a`` (..., k) as one 2-D product (one BLAS call)."""
    lead = a.shape[:-1]
    return (a.reshape(math.prod(lead), a.shape[-1]) @ M).reshape(lead + (M.shape[1],))


class PrescribedJointChain:
    """
    Constants of the link chain with prescribed actuated joints (module docstring).

    Parameters
    ----------
    plant : LinkChainPlant
        The nonlinear link chain (2.3): its ``chain`` (appendix 6.2 parameters),
        ``eta`` (nominal posture) and ``B`` (actuated columns of B).

    """

    def __init__(self, plant):
        chain = getattr(plant, 'chain', None)
        if chain is None or not hasattr(chain, 'H'):
            raise InvalidModelError(
                f'{getattr(plant, "name", plant)!r} is not a link chain plant (no appendix 6.2 '
                'chain): nonlinear refinement needs the link chain dynamics')
        self.plant = plant
        self.chain = chain
        n = chain.n
        self.n = n
        self.eta = np.array(plant.eta, dtype=float)
        Ba = np.array(plant.B, dtype=float)
        self.B = Ba
        self.ell = Ba.shape[1]
        self.P = Ba @ np.linalg.inv(Ba.T @ Ba)
        e = np.ones(n)
        rest = null_space(np.vstack((Ba.T, e[None, :])))
        self.Z = np.column_stack((e, rest))
        self.r = self.Z.shape[1]
        if self.r != n - self.ell:
            raise InvalidModelError('the actuated columns of B are not independent')
        self.H = np.array(chain.H)
        self.F = np.array(chain.F)
        self.inertias = np.array(chain.inertias)
        self.ct = np.array(chain.ct)
        self.cn = np.array(chain.cn)
        self.rot = np.array(chain.rotational_drag)
        self.K = np.array(chain.K)
        self.D = np.array(chain.D_joint)
        self.m = float(chain.m)
        self.length = float(chain.length)

    def generalized_forces(self, theta, theta_dot, theta_ddot, v):
        r"""
        Return ``(tau, f)``: the joint-space force of (2.3) and the net drag :math:`N^\top\xi`.

        ``theta, theta_dot, theta_ddot`` (..., n), ``v`` (..., 2); the
        returned ``tau`` (..., n) equals :math:`B_a u` and ``f`` (..., 2)
        equals :math:`-m\ddot w` on a motion of (2.3).
        """
        c, s = np.cos(theta), np.sin(theta)
        H, F, Ft = self.H, self.F, self.F.T
        # J(theta) theta_ddot with J_ij = J_i delta_ij + H_ij cos(theta_i - theta_j).
        inertial = (self.inertias * theta_ddot + c * (_mm(c * theta_ddot, H))
                    + s * (_mm(s * theta_ddot, H)))
        sq = theta_dot * theta_dot
        coriolis = s * (_mm(c * sq, H)) - c * (_mm(s * sq, H))
        # Link-centre velocities (world), link-frame velocities, drag (3.11).
        xd = v[..., 0:1] + _mm(s * theta_dot, Ft)
        yd = v[..., 1:2] - _mm(c * theta_dot, Ft)
        ft = self.ct * (c * xd + s * yd)
        fn = self.cn * (-s * xd + c * yd)
        fx = c * ft - s * fn
        fy = s * ft + c * fn
        drag = s * _mm(fx, F) - c * _mm(fy, F) + self.rot * theta_dot
        tau = inertial + coriolis + _mm(theta, self.K) + _mm(theta_dot, self.D) + drag
        f = np.stack((np.sum(fx, axis=-1), np.sum(fy, axis=-1)), axis=-1)
        return tau, f

    def joint_signals(self, phi_re, phi_im, tau):
        r"""
        Prescribed joint motion at phases ``tau``: :math:`\tilde\phi`, and its tau-derivatives.

        :math:`\tilde\phi = \Re[\hat\phi e^{j\tau}]`; returns
        ``(phi, dphi, ddphi)`` (..., N, l) with respect to the phase tau.
        """
        cos, sin = np.cos(tau)[:, None], np.sin(tau)[:, None]
        re, im = phi_re[..., None, :], phi_im[..., None, :]
        phi = re * cos - im * sin
        dphi = -re * sin - im * cos
        return phi, dphi, -phi
