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
Odometry of base_link from a plant's state: its pose in ``odom``, its twist in its own axes.

``odom`` is the pose base_link has at the nominal posture, at rest, at the model's
origin (where every plant starts and returns to on reset): its axes are the model's
axes turned by :math:`\alpha` (:mod:`.base_link`), so base_link starts at the origin
with yaw 0 and a body swimming forward (``linear.x > 0``) moves along +x in odom.
REP 103 throughout: yaw counter-clockwise about +z.

* **link chain, world frame** (2.3) / (2.6), state :math:`(\theta, w)`: the heading is
  :math:`\psi = w_h^\top(\theta - \eta)`, :math:`w_h = J(\eta)e/e^\top J(\eta)e`
  (:class:`.link_chain.body_frame.BodyFrame`, the body frame's heading), its rate
  :math:`w_h^\top\dot\theta`; the position is the centre of mass :math:`c` turned into
  odom, :math:`R(-\alpha)c`; the twist is :math:`R(-\alpha-\psi)\dot c`.
* **link chain, body frame** (``frame: body``), state :math:`(\phi, s, \xi)`:
  :math:`\psi = s_3/\rho`, :math:`\dot s = (v_b, \rho\dot\psi)` from the plant's own
  right-hand side; the twist is :math:`R(-\alpha)v_b`.  The plant does not carry the
  world position: it is integrated here over the samples, each interval by the SE(2)
  exponential of the mean body velocity and the heading change (exact for a constant
  twist, second order otherwise).
* **batoid**: the translation along its velocity axes (no rotation); a body vector
  :math:`(b_x, b_y, b_z)` is :math:`(b_y, -b_x, b_z)` in base_link (and odom) axes.
* **disk-mass rectifier**: yaw = :math:`-w` (the disk angle), yaw rate :math:`-\varpi`,
  no translation.
* other models: position and twist are the model's ``w`` and ``v`` (padded to 3), yaw 0.
"""

import cmath
import math
from typing import NamedTuple

import numpy as np

from .base_link import base_link_axes
from .link_chain.body_frame import BodyFrame
from ..core.plant import Plant

#: Step (in units of theta_dot) of the central difference of the centre-of-mass offset.
COM_EPS = 1e-6
#: Body axis (x, y, z) index of the batoid velocity axis names (``bundle.info['axes']``).
BATOID_AXIS = {'x': 0, 'y': 1, 'z': 2}


class BaseLinkState(NamedTuple):
    """The pose of base_link in odom and its twist in base_link axes (SI units, rad)."""

    position: np.ndarray      # (3,) in odom
    yaw: float                # of base_link in odom, not wrapped
    linear: np.ndarray        # (3,) in base_link axes
    yaw_rate: float           # angular.z


def rotate(x, y, angle):
    """Return ``R(angle) (x, y)`` as a pair."""
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


def _padded(values):
    out = np.zeros(3)
    values = np.asarray(values, dtype=float).reshape(-1)[:3]
    out[:len(values)] = values
    return out


class BaseLinkOdometry:
    """
    Odometry of base_link for ``plant`` (the bundle's nonlinear plant or a bilinear one).

    :meth:`update` takes each sampled state in time order; :meth:`reset` (or time going
    back) restarts at the origin.  :meth:`link_angles` gives a link chain's absolute link
    angles in odom axes (for drawing it: rotating all link angles turns the chain about
    its centre of mass).
    """

    def __init__(self, bundle, plant):
        self.axes = base_link_axes(bundle)
        self.alpha = self.axes.alpha
        self._plant = plant
        chain = bundle.extras.get('chain')
        self._frame = None
        if chain is not None and int(plant.p) == 3:
            self.kind = 'chain_body'
            self._frame = getattr(plant, 'frame', None) or bundle.extras['body_frame']
            self._rho = float(self._frame.yaw_radius)
        elif chain is not None and int(plant.p) == 2 and int(plant.n) == chain.n:
            self.kind = 'chain_world'
            self._eta = np.array(plant.eta, dtype=float)
            self._weights = BodyFrame(chain, self._eta).heading_weights
        elif self.axes.kind in ('batoid', 'disk'):
            self.kind = self.axes.kind
            self._batoid_axes = [BATOID_AXIS[a] for a in bundle.info.get('axes', ())]
        else:
            self.kind = 'generic'
        self.reset()

    def _to_base(self, x, y):
        """Return model-axis components (x, y) in base_link (odom) axes: R(-alpha) rounded."""
        m = self.axes.matrix
        return m[0, 0] * x + m[0, 1] * y, m[1, 0] * x + m[1, 1] * y

    def reset(self):
        """Restart the integrated world position (body-frame chains) at the origin."""
        self._last = None          # (t, psi, body velocity complex) of the previous sample
        self._z = 0j               # world position of the centre of mass, model axes

    def _com(self, theta, theta_dot, w, v):
        plant = self._plant
        if type(plant).com_offset is Plant.com_offset:     # w is the centre of mass
            return np.asarray(w, dtype=float), np.asarray(v, dtype=float)
        theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
        pos = np.asarray(w, dtype=float) + plant.com_offset(theta)
        vel = np.asarray(v, dtype=float) + (
            plant.com_offset(theta + COM_EPS * theta_dot)
            - plant.com_offset(theta - COM_EPS * theta_dot)) / (2 * COM_EPS)
        return pos, vel

    def update(self, t, theta, theta_dot, w, v):
        """Return the :class:`BaseLinkState` of the state at time ``t``."""
        if self.kind == 'chain_body':
            return self._body(t, theta, theta_dot, w, v)
        pos, vel = self._com(theta, theta_dot, w, v)
        if self.kind == 'chain_world':
            theta = np.asarray(theta, dtype=float)
            psi = float((theta - self._eta) @ self._weights)
            rate = float(np.asarray(theta_dot, dtype=float) @ self._weights)
            x, y = self._to_base(pos[0], pos[1])
            vx, vy = self._to_base(*rotate(vel[0], vel[1], -psi))
            return BaseLinkState(np.array((x, y, 0.0)), psi, np.array((vx, vy, 0.0)), rate)
        if self.kind == 'disk':
            return BaseLinkState(np.zeros(3), -float(pos[0]), np.zeros(3), -float(vel[0]))
        if self.kind == 'batoid':
            return BaseLinkState(self._batoid(pos), 0.0, self._batoid(vel), 0.0)
        return BaseLinkState(_padded(pos), 0.0, _padded(vel), 0.0)

    def _batoid(self, values):
        body = np.zeros(3)
        for axis, value in zip(self._batoid_axes, np.asarray(values, dtype=float)):
            body[axis] = value
        return np.array((body[1], -body[0], body[2]))

    def _body(self, t, theta, theta_dot, w, v):
        y = np.concatenate((np.asarray(w, dtype=float), np.asarray(v, dtype=float)))
        ds = self._plant.rhs_shape(t, y, np.asarray(theta, dtype=float),
                                   np.asarray(theta_dot, dtype=float))[:3]
        psi, rate = float(w[2]) / self._rho, float(ds[2]) / self._rho
        vb = complex(ds[0], ds[1])
        if self._last is not None and t < self._last[0]:
            self.reset()
        if self._last is not None and t > self._last[0]:
            t0, psi0, vb0 = self._last
            dt = t - t0
            turn = psi - psi0
            # exp of the twist (mean body velocity, constant yaw rate) over dt
            factor = dt if abs(turn) < 1e-9 else dt * (cmath.exp(1j * turn) - 1) / (1j * turn)
            self._z += cmath.exp(1j * psi0) * 0.5 * (vb0 + vb) * factor
        self._last = (t, psi, vb)
        x, y_ = self._to_base(self._z.real, self._z.imag)
        vx, vy = self._to_base(vb.real, vb.imag)
        return BaseLinkState(np.array((x, y_, 0.0)), psi, np.array((vx, vy, 0.0)), rate)

    def link_angles(self, theta, w):
        """Return a link chain's absolute link angles (n,) in odom axes; None for others."""
        if self.kind == 'chain_world':
            return np.asarray(theta, dtype=float) - self.alpha
        if self.kind == 'chain_body':
            psi = float(w[2]) / self._rho
            return self._frame.link_angles(theta, psi) - self.alpha
        return None
