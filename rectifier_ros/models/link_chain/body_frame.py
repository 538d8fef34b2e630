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
The link chain (2.3) reduced by its SE(2) symmetry: shape, heading and body velocity.

The world-frame model has the n absolute link angles :math:`\theta` as
shape; their common rotation is the heading.  Here the shape is the n - 1
joint angles :math:`\phi = B^\top\theta` and the heading is

.. math::

    \psi = w^\top(\theta - \eta), \qquad w = \frac{J(\eta)e}{e^\top J(\eta)e},

the rotation of the body frame away from its orientation at the nominal
posture :math:`\eta` (so the body axes coincide with the model's world axes
at :math:`\eta`, and the locomotion direction stays the first axis).  With
:math:`T = (I - ew^\top)B(B^\top B)^{-1}` (:math:`B^\top T = I`,
:math:`w^\top T = 0`) the link angles are

.. math::

    \theta = \eta + e\psi + T(\phi - \phi_\eta), \qquad \phi_\eta = B^\top\eta,

and :math:`T^\top J(\eta)e = 0`: at the nominal posture the heading carries
no inertia coupled to the joints.  Kinetic energy (the centre of mass
decouples: :math:`e^\top MF = 0`), drag and elastic forces are invariant under
a common rotation, so written with the body-frame link angles
:math:`\theta_b = \eta + T(\phi - \phi_\eta)` and the body-frame velocity
they depend on the shape only.  The body velocity is
:math:`\xi = (v_b, \rho\,\dot\psi)` with :math:`v_b = R(\psi)^\top\dot w`
(m/s, body axes) and :math:`\rho = \sqrt{e^\top J(\eta)e/m}` the radius of
gyration of the body locked at :math:`\eta`: scaled so, the kinetic energy of
the rigid motion is :math:`\tfrac12 m|\xi|^2` and the bilinear model (2.6)
keeps one scalar mass.  The exact equations (:class:`BodyFramePlant`):

.. math::

    \dot v_b = R(\psi)^\top\ddot w - \dot\psi\,\hat z\times v_b, \qquad
    \dot h = -e^\top(R^\top\Gamma(R\dot\theta + N v_b)), \qquad
    \dot\psi = \frac{h - e^\top J(\theta_b)T\dot\phi}{e^\top J(\theta_b)e},

with :math:`h` the angular momentum about the centre of mass (its rate is the
drag torque: joint torques and springs are internal) and :math:`\ddot\phi =
B^\top\ddot\theta` from (2.3) evaluated at :math:`(\theta_b, v_b)`.  The
third velocity state is :math:`h/(m\rho)` (equal to :math:`\rho\dot\psi` at
the nominal posture), so a prescribed shape needs no shape acceleration; the
position state :math:`s` integrates :math:`(v_b, \rho\dot\psi)`, hence
:math:`s_3 = \rho\psi` and period averages of :math:`\dot s` are the average
body velocity.  :func:`world_path` turns a sampled body motion into the
world-frame path.
"""

import numpy as np

from .model import LinkChain
from .plant import actuated_columns, LinkChainPlant
from ...core.errors import InvalidModelError
from ...core.plant import Plant


class BodyFrame:
    r"""
    The body frame of a link chain at nominal posture ``eta``: :math:`w`, :math:`T`, :math:`\rho`.

    Attributes
    ----------
    chain : LinkChain
    eta : (n,) ndarray
        Nominal link angles.
    heading_weights : (n,) ndarray
        :math:`w = J(\eta)e/(e^\top J(\eta)e)`.
    T : (n, n-1) ndarray
        Link angles per joint angle at fixed heading.
    phi_eta : (n-1,) ndarray
        Joint angles at the nominal posture.
    yaw_inertia, yaw_radius : float
        :math:`e^\top J(\eta)e` (kg m^2) and :math:`\rho` (m).

    """

    def __init__(self, chain, eta=None):
        if not isinstance(chain, LinkChain):
            raise InvalidModelError(f'chain must be a LinkChain, got {type(chain).__name__}')
        n = chain.n
        eta = np.zeros(n) if eta is None else np.array(eta, dtype=float).reshape(-1)
        if eta.shape != (n,) or not np.all(np.isfinite(eta)):
            raise InvalidModelError(f'eta must hold {n} finite link angles, got shape '
                                    f'{eta.shape}')
        self.chain, self.eta, self.n = chain, eta, n
        e = np.ones(n)
        Je = chain.inertia_matrix(eta) @ e
        self.yaw_inertia = float(e @ Je)
        self.heading_weights = Je / self.yaw_inertia
        B = chain.B
        self.T = (np.eye(n) - np.outer(e, self.heading_weights)) @ B @ np.linalg.inv(B.T @ B)
        self.phi_eta = B.T @ eta
        self.yaw_radius = float(np.sqrt(self.yaw_inertia / chain.m))
        for arr in (self.eta, self.heading_weights, self.T, self.phi_eta):
            arr.setflags(write=False)

    def link_angles(self, phi, psi=0.0):
        r"""Link angles :math:`\eta + e\psi + T(\phi - \phi_\eta)` (leading axes broadcast)."""
        phi = np.asarray(phi, dtype=float)
        return (self.eta + (phi - self.phi_eta) @ self.T.T
                + np.asarray(psi, dtype=float)[..., None])

    def heading(self, theta):
        r"""Heading :math:`\psi = w^\top(\theta - \eta)` of world link angles (..., n)."""
        return (np.asarray(theta, dtype=float) - self.eta) @ self.heading_weights

    def angular_momentum(self, theta, theta_dot):
        r"""Angular momentum about the centre of mass :math:`e^\top J(\theta)\dot\theta`."""
        return float(np.sum(self.chain.inertia_matrix(theta) @ theta_dot))

    def from_world(self, theta, theta_dot, v):
        r"""
        Body-frame state parts of a world-frame state: ``phi, phi_dot, psi, xi``.

        ``xi = (R(psi)^T v, h / (m rho))`` (the velocity state of :class:`BodyFramePlant`).
        """
        theta = np.asarray(theta, dtype=float)
        psi = float(self.heading(theta))
        c, s = np.cos(psi), np.sin(psi)
        vb = np.array((c * v[0] + s * v[1], -s * v[0] + c * v[1]))
        h = self.angular_momentum(theta, theta_dot)
        xi = np.array((vb[0], vb[1], h / (self.chain.m * self.yaw_radius)))
        return self.chain.B.T @ theta, self.chain.B.T @ theta_dot, psi, xi


def world_path(s, v_body, t, yaw_radius):
    r"""
    World-frame pose along a sampled body motion: ``x, y, psi`` (each (N,)).

    ``s`` (N, 3) is the position state of a body-frame plant (``s_3 = rho psi``)
    and ``v_body`` (N, 2) the body velocity :math:`v_b`; the path integrates
    :math:`\dot w = R(\psi)v_b` by the trapezoidal rule from the origin.
    """
    s, v_body, t = np.asarray(s, float), np.asarray(v_body, float), np.asarray(t, float)
    psi = s[:, 2] / yaw_radius
    vw = (v_body[:, 0] + 1j * v_body[:, 1]) * np.exp(1j * psi)
    dz = 0.5 * (vw[1:] + vw[:-1]) * np.diff(t)
    z = np.concatenate(([0.0], np.cumsum(dz)))
    return z.real, z.imag, psi


class BodyFramePlant(Plant):
    r"""
    The nonlinear link chain (2.3) in the body frame (``dynamics = 'nonlinear'``).

    State ``[phi (n-1), phi_dot (n-1), s (3), xi (3)]`` as in the module
    docstring; ``p = 3``.  The actuators are the joints (``B`` selects
    them), ``eta`` is the joint posture :math:`\phi_\eta`.
    """

    dynamics = 'nonlinear'

    def __init__(self, chain, eta=None, actuated_joints=None, actuator_names=None):
        self.frame = BodyFrame(chain, eta)
        self.world = LinkChainPlant(chain, self.frame.eta, actuated_joints, actuator_names)
        self.chain = chain
        self.n, self.p = chain.n - 1, 3
        cols = actuated_columns(chain.n, actuated_joints)
        self.B = np.eye(self.n)[:, cols]
        self.n_actuators = self.B.shape[1]
        self.actuator_names = self.world.actuator_names
        self.actuated = self.world.actuated
        self.eta = np.array(self.frame.phi_eta)
        self.name = f'{chain.name} (body frame)'
        self._F = chain.F
        self._ctn = (chain.ct, chain.cn)
        self._rot = chain.rotational_drag
        self._mrho = chain.m * self.frame.yaw_radius

    def _unpack(self, phi, phi_dot, xi):
        """Body link angles, yaw rate and link rates from ``phi, phi_dot`` and the momentum."""
        fr = self.frame
        theta = fr.eta + fr.T @ (np.asarray(phi, dtype=float) - fr.phi_eta)
        Tphid = fr.T @ phi_dot
        J = self.chain.inertia_matrix(theta)
        Je = np.sum(J, axis=0)
        psi_dot = (xi[2] * self._mrho - Je @ Tphid) / np.sum(Je)
        return theta, psi_dot, Tphid + psi_dot

    def _yaw_torque(self, theta, theta_dot, vb):
        r"""Drag torque about the centre of mass, :math:`e^\top R^\top\Gamma(R\dot\theta+Nv)`."""
        z = np.exp(1j * theta)
        V = -1j * (self._F @ (z * theta_dot)) + complex(vb[0], vb[1])
        b = np.conj(z) * V
        f = z * (self._ctn[0] * b.real + 1j * self._ctn[1] * b.imag)
        return float(np.sum((1j * np.conj(z) * (self._F.T @ f)).real)
                     + self._rot @ theta_dot)

    def _velocity_parts(self, theta, theta_dot, psi_dot, vb, vdot_world):
        """Rates of ``s`` and ``xi`` from the body-frame CoM acceleration."""
        ds = np.array((vb[0], vb[1], self.frame.yaw_radius * psi_dot))
        dxi = np.array((vdot_world[0] + psi_dot * vb[1], vdot_world[1] - psi_dot * vb[0],
                        -self._yaw_torque(theta, theta_dot, vb) / self._mrho))
        return ds, dxi

    def accelerations(self, theta, theta_dot, v, u):
        """Return ``(phi_ddot, xi_dot)`` under joint torques ``u``."""
        th, psi_dot, thd = self._unpack(theta, theta_dot, v)
        th_ddot, vdot = self.world.accelerations(th, thd, v[:2], u)
        _, dxi = self._velocity_parts(th, thd, psi_dot, v[:2], vdot)
        return self.chain.B.T @ th_ddot, dxi

    def velocity_rate(self, theta, theta_dot, v):
        """Return ``xi_dot`` for a prescribed joint motion."""
        th, psi_dot, thd = self._unpack(theta, theta_dot, v)
        vdot = self.world.velocity_rate(th, thd, v[:2])
        return self._velocity_parts(th, thd, psi_dot, v[:2], vdot)[1]

    def rhs_torque(self, t, x, u):
        """Time derivative of ``[phi, phi_dot, s, xi]`` under joint torques ``u``."""
        n = self.n
        phi, phi_dot, xi = x[:n], x[n:2 * n], x[2 * n + 3:]
        th, psi_dot, thd = self._unpack(phi, phi_dot, xi)
        th_ddot, vdot = self.world.accelerations(th, thd, xi[:2], u)
        ds, dxi = self._velocity_parts(th, thd, psi_dot, xi[:2], vdot)
        return np.concatenate((phi_dot, self.chain.B.T @ th_ddot, ds, dxi))

    def rhs_shape(self, t, y, theta, theta_dot):
        """Time derivative of ``[s, xi]`` for a prescribed joint motion ``phi(t)``."""
        xi = y[3:]
        th, psi_dot, thd = self._unpack(theta, theta_dot, xi)
        vdot = self.world.velocity_rate(th, thd, xi[:2])
        ds, dxi = self._velocity_parts(th, thd, psi_dot, xi[:2], vdot)
        return np.concatenate((ds, dxi))

    def initial_state(self, theta=None, theta_dot=None, w=None, v=None):
        """Return ``[phi, phi_dot, s, xi]`` (default: the nominal posture at rest)."""
        return super().initial_state(theta, theta_dot, w, v)

    def link_positions(self, theta, w=(0.0, 0.0)):
        """Joint and end points (n + 1, 2) of joint angles ``theta`` at heading 0, CoM ``w``."""
        return self.chain.link_positions(self.frame.link_angles(theta), w)
